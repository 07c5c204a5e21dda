"""Sweeps that outlive a failed job: each job writes its status, the sweep reports them all at the end.

Hydra's sweeper raises the first failed job's exception once the batch has run, so one bad
job would end the sweep with a traceback, and a `SystemExit` would stop it on the spot. In a
sweep `heural.run` therefore catches a job's error itself and writes it to `job.json` in the
job's folder (the same on every launcher: basic, joblib and submitit run the job function
where the job runs, and leave its folder on a disk the sweep can read). `SweepReport`, a Hydra
callback run where the sweep was started, then prints one line per job and exits with 1 when
any failed or left no status (killed, or timed out on a cluster). A search's job that a kill
interrupted, and that a later trial replaced when the search was resumed (hydra_plugins/heural_optuna),
has the status "interrupted": it is listed, and fails nothing.

In a search (`hydra/sweeper=optuna`, whose config names an `objective`) a job is a trial:
`search_trial` trains the run's learner and returns its best validation cost, and plays no
test list.
"""

import csv
import json
import math
import sys
from pathlib import Path

from hydra.experimental.callback import Callback
from omegaconf import DictConfig

from heural.errors import ConfigError
from heural.files import atomic_write_bytes

JOB_FILE = "job.json"
# train.csv's column of the validation costs (x 10^3), of PPO's and DAgger's alike.
VALIDATION_COLUMN = "validation_cost"


def write_status(out_dir: Path, status: str, seconds: float, error: str | None = None,
                 value: float | None = None) -> None:
    """Write the job's `job.json` ({"status": "ok" | "failed" | "interrupted", "seconds", "error", "value"})
    atomically; `value` is a search trial's objective, which a resumed search reads back when the kill came
    after the job's end but before the study was told."""
    atomic_write_bytes(out_dir / JOB_FILE, json.dumps({"status": status, "seconds": round(seconds, 3),
                                                       "error": error, "value": value}) + "\n")


def read_statuses(sweep_dir: Path) -> list[tuple[str, dict | None]]:
    """(job folder name, its job.json or None) for every job folder of a sweep, in job order."""
    jobs = [d for d in Path(sweep_dir).iterdir() if d.is_dir() and (d / ".hydra").is_dir()]
    jobs.sort(key=lambda d: (_job_number(d.name), d.name))
    return [(job.name, read_job(job)) for job in jobs]


def read_job(out_dir: Path) -> dict | None:
    """The job.json of the job in `out_dir`, or None if it has none."""
    path = Path(out_dir) / JOB_FILE
    return json.loads(path.read_text()) if path.is_file() else None


def _job_number(name: str) -> float:
    """The job number a folder's name starts with (hydra.sweep.subdir), or inf when it has none."""
    head = name.split("_", 1)[0]
    return int(head) if head.isdigit() else math.inf


class SweepReport(Callback):
    """At the end of a sweep: one line per job (status, seconds, error) and exit 1 if any did not finish."""

    def on_multirun_end(self, config: DictConfig, **kwargs) -> None:
        sweep_dir = Path(config.hydra.sweep.dir)
        statuses = read_statuses(sweep_dir)
        failed = [name for name, s in statuses if s is None or s["status"] == "failed"]
        replaced = sum(1 for _, s in statuses if s is not None and s["status"] == "interrupted")
        done = len(statuses) - len(failed) - replaced
        print(f"sweep {sweep_dir}: {done} of {len(statuses) - replaced} jobs finished"
              + (f" ({replaced} interrupted and replaced)" if replaced else ""))
        for name, s in statuses:
            if s is None:
                print(f"  {name}: no status (killed before it ended?)")
            else:
                error = f": {s['error']}" if s["error"] else ""
                print(f"  {name}: {s['status']} in {s['seconds']:.1f} s{error}")
        if failed:
            print(f"error: {len(failed)} of {len(statuses) - replaced} jobs failed: {', '.join(failed)}",
                  file=sys.stderr)
            raise SystemExit(1)


def search_trial(cfg: DictConfig, out_dir: Path) -> float:
    """A search's trial: train the run's learner in `out_dir` and return its best validation cost (x 10^3).

    The value is train.csv's lowest validation cost, the score of checkpoints/best.pt. No test
    set is drawn or played, so that no choice of hyperparameters is made on a test stream; the
    best trial's checkpoint is evaluated afterwards like any trained agent (policy.checkpoint=PATH).
    """
    # The work's modules, imported in the job only (this module is imported before the command line is checked).
    from heural.agent.settings import AgentSpec, PairSpec
    from heural.build import build
    from heural.job import check_run_folder, trained_agent
    from heural.provenance import write_provenance

    built = build(cfg)
    spec = built.config.policy
    if not isinstance(spec, AgentSpec | PairSpec) or spec.checkpoint:
        raise ConfigError(f"policy={spec.name}{' with policy.checkpoint' if getattr(spec, 'checkpoint', None) else ''} "
                          "trains nothing: a search tunes a learned policy that it trains (ppo, pairnet)")
    continues = check_run_folder(out_dir, built.config.resume, trains=True)
    write_provenance(out_dir, "none: a search trial plays no test list", resumed=continues)
    trained_agent(built, out_dir, continues)
    return best_validation_cost(Path(out_dir) / "train.csv")


def best_validation_cost(train_csv: Path) -> float:
    """The lowest validation cost train.csv holds (rows without a validation leave the column empty)."""
    with open(train_csv, newline="") as f:
        costs = [float(row[VALIDATION_COLUMN]) for row in csv.DictReader(f) if row[VALIDATION_COLUMN]]
    return min(costs)
