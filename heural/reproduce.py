"""`python -m heural.reproduce RUN [--out DIR]` (`make reproduce RUN=...`): train a run again from its own
record and say whether it came out the same, bit for bit.

The config is the run's `.hydra/config.yaml`, every value as recorded: the run's command-line
overrides (`.hydra/overrides.yaml`) compose the same options, and the recorded values are merged
over them, so that a default changed since (25 test lists instead of 5) does not change the
run. The thread counts are the ones `provenance.json` recorded (heural.provenance); a run folder
older than provenance has none, and this process's are used. The training goes into DIR, by
default a fresh temporary folder, never into the run itself; nothing is evaluated, since only
the training is compared.

What is compared: train.csv, every column but the clocks (`TIMING`), cell by cell as written,
and every checkpoint of the run's `checkpoints/`, every tensor to the byte and every other
entry exactly (last.pt's rows without their clocks, and its config without `resume`, which a
resumed run records as true). The first difference is printed, or what matched. Exit codes: 0
the same, 1 a difference, 2 bad input (one line). A commit other than the recorded one is said
first: the figures rebuild from their own commit, so check it out to rebuild them.
"""

import csv
import json
import logging
import sys
import tempfile
from pathlib import Path

import numba
import torch
from omegaconf import OmegaConf, open_dict
from omegaconf.errors import OmegaConfBaseException

from heural.errors import ConfigError, OneLineParser, exit_code
from heural.provenance import FILE, code_commit

# train.csv's columns that are clocks, not results: PPO's (heural.agent.train) and DAgger's (heural.agent.dagger).
TIMING = ("wall_s", "cpu_s", "label_cpu_s", "steps_per_s")
# Entries of last.pt's composed config that may differ between a run and its reproduction: how it was started.
STARTED = ("config.resume",)


def recorded_config(run: Path):
    """The run's composed config, every value as .hydra/config.yaml records it; resume off."""
    from heural.cli import compose_run

    hydra = run / ".hydra"
    if not (hydra / "config.yaml").is_file():
        raise ConfigError(f"{run}: no .hydra/config.yaml, so no recorded config to train from")
    recorded = OmegaConf.load(hydra / "config.yaml")
    overrides = OmegaConf.load(hydra / "overrides.yaml") if (hydra / "overrides.yaml").is_file() else []
    chosen = [o for o in overrides if not o.lstrip("+~").startswith(("hydra.", "resume="))]
    cfg = compose_run(chosen)
    try:
        cfg = OmegaConf.merge(cfg, recorded)
    except OmegaConfBaseException as err:
        raise ConfigError(f"{run}: its recorded config does not fit this code's schema ({str(err).splitlines()[0]}): "
                          "check out the commit it was made at") from None
    with open_dict(cfg):
        cfg.resume = False
    if OmegaConf.select(cfg, "policy.checkpoint"):
        raise ConfigError(f"{run}: it trained nothing (policy.checkpoint={cfg.policy.checkpoint})")
    return cfg


def follow_provenance(run: Path) -> None:
    """The recorded torch and numba thread counts, and the recorded commit beside this code's."""
    path = run / FILE
    if not path.is_file():
        print(f"{run}: no {FILE} (made before runs recorded their commit and threads): "
              f"this process's {torch.get_num_threads()} torch and {numba.get_num_threads()} numba threads")
        return
    record = json.loads(path.read_text())
    commit, dirty = code_commit()
    said = f"recorded commit {record['commit']}" + (" (dirty)" if record["dirty"] is True else "")
    here = f"this code's {commit}" + (" (dirty)" if dirty is True else "")
    print(f"{said}; {here}" + ("" if record["commit"] == commit and dirty is False else
                               ": a difference may be the code's, check out the recorded commit"))
    if numba.config.NUMBA_NUM_THREADS < record["numba_threads"]:
        raise ConfigError(f"{run} ran with {record['numba_threads']} numba threads, this process allows "
                          f"{numba.config.NUMBA_NUM_THREADS}: run with NUMBA_NUM_THREADS={record['numba_threads']}")
    torch.set_num_threads(record["torch_threads"])
    numba.set_num_threads(record["numba_threads"])


def retrain(run: Path, out: Path) -> None:
    """Train the recorded config into `out`, with the recorded threads; no evaluation."""
    from heural.build import build
    from heural.job import check_run_folder, trained_agent
    from heural.provenance import write_provenance
    from heural.schema import evaluated_stream

    cfg = recorded_config(run)
    follow_provenance(run)
    built = build(cfg)
    check_run_folder(out, resume=False, trains=True)
    write_provenance(out, evaluated_stream(built.config.eval)[1], resumed=False)
    trained_agent(built, out, continues=False)


def compare_csv(a: Path, b: Path) -> str | None:
    """The first difference between two train.csv files outside the TIMING columns, or None."""
    with a.open(newline="") as fa, b.open(newline="") as fb:
        rows_a, rows_b = list(csv.reader(fa)), list(csv.reader(fb))
    if not rows_a or not rows_b or rows_a[0] != rows_b[0]:
        return f"train.csv: the columns differ: {rows_a[0] if rows_a else []} against {rows_b[0] if rows_b else []}"
    header = rows_a[0]
    kept = [k for k, name in enumerate(header) if name not in TIMING]
    for r, (row_a, row_b) in enumerate(zip(rows_a[1:], rows_b[1:]), start=1):
        for k in kept:
            if row_a[k] != row_b[k]:
                return (f"train.csv: row {r} ({header[0]} {row_a[0]}), column {header[k]}: "
                        f"the run's {row_a[k]!r}, reproduced {row_b[k]!r}")
    if len(rows_a) != len(rows_b):
        return f"train.csv: the run has {len(rows_a) - 1} rows, the reproduction {len(rows_b) - 1}"
    return None


def leaves(value, path: str = "") -> dict:
    """A checkpoint's entries by path (`policy.fc.weight`, `rows[3].cost`), clocks and STARTED left out."""
    if isinstance(value, dict):
        found = {}
        for key, item in value.items():
            sub = f"{path}.{key}" if path else str(key)
            if str(key) not in TIMING and sub not in STARTED:
                found |= leaves(item, sub)
        return found
    if isinstance(value, list | tuple):
        found = {}
        for i, item in enumerate(value):
            found |= leaves(item, f"{path}[{i}]")
        return found
    return {path: value}


def same_leaf(a, b) -> bool:
    """Bit for bit: a tensor's dtype, shape and bytes (NaN and -0.0 included), any other value's type and repr."""
    if isinstance(a, torch.Tensor) or isinstance(b, torch.Tensor):
        return (isinstance(a, torch.Tensor) and isinstance(b, torch.Tensor) and a.dtype == b.dtype
                and a.shape == b.shape and torch.equal(_bytes(a), _bytes(b)))
    return type(a) is type(b) and repr(a) == repr(b)


def _bytes(t: torch.Tensor) -> torch.Tensor:
    return t.detach().cpu().contiguous().reshape(-1).view(torch.uint8)


def compare_checkpoint(a: Path, b: Path) -> tuple[str | None, int]:
    """(the first difference between two checkpoints or None, the tensors compared)."""
    if not b.is_file():
        return f"checkpoints/{a.name}: the reproduction has none", 0
    la, lb = (leaves(torch.load(p, weights_only=True, map_location="cpu")) for p in (a, b))
    for path in [*la, *(p for p in lb if p not in la)]:
        if path not in la or path not in lb:
            return f"checkpoints/{a.name}: {path} is only in the {'run' if path in la else 'reproduction'}", 0
        if not same_leaf(la[path], lb[path]):
            shown = [v if not isinstance(v, torch.Tensor) else f"tensor {v.dtype} {tuple(v.shape)}"
                     for v in (la[path], lb[path])]
            return f"checkpoints/{a.name}: {path} differs: the run's {shown[0]}, reproduced {shown[1]}", 0
    return None, sum(isinstance(v, torch.Tensor) for v in la.values())


def compare(run: Path, again: Path) -> bool:
    """Print what matches between a run and its reproduction, or the first difference; whether they are the same."""
    same = True
    differs = compare_csv(run / "train.csv", again / "train.csv")
    if differs:
        print(differs)
        same = False
    else:
        print(f"train.csv: identical (columns {', '.join(TIMING)} left out, being clocks)")
    for path in sorted((run / "checkpoints").glob("*.pt")):
        differs, tensors = compare_checkpoint(path, again / "checkpoints" / path.name)
        print(differs or f"checkpoints/{path.name}: identical, {tensors} tensors to the byte")
        same = same and differs is None
    return same


def check_run(run: Path, out: Path | None) -> None:
    """Refuse a folder that holds no trained run, or a reproduction folder inside it."""
    if not run.is_dir():
        raise ConfigError(f"{run}: no such run folder")
    if not (run / "train.csv").is_file() or not list((run / "checkpoints").glob("*.pt")):
        raise ConfigError(f"{run}: holds no train.csv and checkpoints/*.pt: not a training run")
    if out is not None and (out.resolve() == run.resolve() or run.resolve() in out.resolve().parents):
        raise ConfigError(f"--out {out}: inside the run folder {run}, which is never written into")


def main(argv: list[str]) -> int:
    parser = OneLineParser(prog="python -m heural.reproduce",
                           description="Train a run again from its recorded config and threads; compare bit for bit.")
    parser.add_argument("run", type=Path, help="a run folder (its .hydra/, train.csv, checkpoints/)")
    parser.add_argument("--out", type=Path, help="where to train (default: a fresh temporary folder)")
    parser.add_argument("--against", type=Path, help="compare with this earlier reproduction instead of training")
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    outcome = {}

    def act():
        check_run(args.run, args.out)
        again = args.against
        if again is None:
            again = args.out or Path(tempfile.mkdtemp(prefix="heural-reproduce-"))
            print(f"training {args.run} again into {again}")
            retrain(args.run, again)
        elif not (again / "train.csv").is_file():
            raise ConfigError(f"--against {again}: holds no train.csv")
        outcome["same"] = compare(args.run, again)

    code = exit_code(act)
    if code:
        return code
    return 0 if outcome["same"] else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
