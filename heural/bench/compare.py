"""This tree against a git revision, side by side on one machine: the throughput ratios.

Timings on a shared machine drift, so both trees run the same command lines in alternating
rounds (this tree, the base, this tree, ...) and each figure is the median over rounds.
The base is checked out with `git worktree` into a temporary folder and run by the same
interpreter with its own tree (and its own conf/, linked as heural/conf) first on the path,
through `heural.bench.probe`, which times what the runs' own logs cannot say (a policy's
`choose` alone, the forks). Only command lines both revisions accept are used, and only the
figures both write, so any revision since PairNet landed can be a base; each tree evaluates
PairNet from its own committed checkpoint.

Measured, for charging off and on at 0.2 % a move, each figure a median over warm episodes
(every policy's first episode in a run, while numba compiles and caches warm, left out):
- training decisions per second of the paper's agent (PPO at the paper's settings: 4 envs,
  128 steps, minibatches of 32), from train.csv after its first row;
- the paper's agent, PairNet and the rollout planner (arrived, H 20) in evaluation,
  milliseconds per decision twice: end to end (simulator and policy), and the policy's
  `choose` alone;
- fifo's milliseconds per task, and the recording's: fifo recorded minus fifo not recorded;
- a fork of a running episode, in milliseconds (the rollout's, median over all).

It also checks that both trees did the same work: the same costs on every evaluated episode,
and the same train.csv but for its timing columns, with the same seed.
"""

import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

import pandas as pd

from heural.bench.table import machine

EVAL = ["eval.lists=3", "eval.record=0", "eval.rrd=false", "eval.test_seed=7357"]
# The runs, each with the figures it gives: a short training of the paper's agent evaluated
# beside fifo, fifo recorded, PairNet from its committed checkpoint, and the rollout planner.
RUNS = {
    "train": ["policy=ppo", "trainer.episodes=8", "trainer.validate_every=1000", "trainer.validation_lists=1",
              "eval.baselines=[fifo]", *EVAL],
    "record": ["policy=fifo", "eval.baselines=[]", *EVAL, "eval.record=3", "eval.validate=false"],
    "pairnet": ["agent=pairnet", "trainer.episodes=0", "eval.baselines=[]", *EVAL],
    "rollout": ["policy=rollout", "eval.baselines=[]", "eval.lists=2", "eval.record=0", "eval.rrd=false",
                "eval.test_seed=7357"],
}
SETTINGS = {"charging off": ["charging=false"], "charging on, 0.2 %": ["charging=true", "battery.discharge_per_move=0.2"]}
# PairNet's committed checkpoint by setting, in each tree's results/: the sealed stream's run where the
# tree has it (the network its code builds), else the development set's.
PAIRNET = {setting: [f"results/{where}pairnet/gauss_charging-{charging}_seed-0/checkpoints/best.pt"
                     for where in ("sealed/", "")]
           for setting, charging in (("charging off", "false"), ("charging on, 0.2 %", "true"))}


def pairnet_checkpoint(tree: Path, setting: str) -> str:
    """The first of PAIRNET[setting] that `tree` holds."""
    return next(path for path in PAIRNET[setting] if (tree / path).is_file())
FIGURES = ("training decisions / s", "agent ms / decision", "agent choose ms / decision",
           "pairnet ms / decision", "pairnet choose ms / decision", "rollout ms / decision",
           "rollout choose ms / decision", "fork ms", "fifo ms / task", "recording ms / task")
# Higher is better for the first figure, lower for the others: the ratio is always "x faster".
HIGHER_IS_BETTER = {"training decisions / s"}
# train.csv's columns that time the run rather than say what it did.
TIMING = {"steps_per_s", "wall_s", "label_cpu_s", "cpu_s"}


def _run(tree: Path, overrides: list[str], out: Path, probe: Path) -> dict:
    env = {**os.environ, "PYTHONPATH": str(tree)}
    probed = out.with_suffix(".probe.json")
    subprocess.run([sys.executable, str(probe), str(probed), *overrides, f"hydra.run.dir={out}"], cwd=tree, env=env,
                   check=True, capture_output=True, text=True)
    return json.loads(probed.read_text())


def warm(frame: pd.DataFrame, policy: str) -> pd.DataFrame:
    """`policy`'s episodes of eval.parquet but its first."""
    return frame[frame["policy"] == policy].iloc[1:]


def ms_per_decision(frame: pd.DataFrame, policy: str) -> float:
    return statistics.median(1e3 / warm(frame, policy)["decisions_per_s"])


def choose_ms(probed: dict, policy_class: str) -> float:
    """The median over `policy_class`'s warm episodes of its `choose`'s milliseconds per decision."""
    episodes = [e for e in probed["episodes"] if e["policy"] == policy_class and e["decisions"]][1:]
    return statistics.median(1e3 * e["choose_s"] / e["decisions"] for e in episodes)


def training_rate(log: pd.DataFrame) -> float:
    """Decisions per second after train.csv's first row (the first episode, while numba compiles, left out)."""
    steps = log["steps_per_s"] * log["wall_s"]
    return float((steps.iloc[-1] - steps.iloc[0]) / (log["wall_s"].iloc[-1] - log["wall_s"].iloc[0]))


def measure(tree: Path, setting: str, scratch: Path, probe: Path) -> tuple[dict[str, float], dict]:
    """The figures of one round in `tree`, and what the runs did (costs, train.csv) to compare trees by."""
    overrides = SETTINGS[setting]
    probed = {}
    for name, run in RUNS.items():
        extra = [f"policy.checkpoint={pairnet_checkpoint(tree, setting)}"] if name == "pairnet" else []
        probed[name] = _run(tree, run + overrides + extra, scratch / name, probe)
    frames = {name: pd.read_parquet(scratch / name / "eval.parquet") for name in RUNS}
    log = pd.read_csv(scratch / "train" / "train.csv")
    fifo_ms = 1e3 * statistics.median(warm(frames["train"], "fifo")["s_per_task"])
    figures = {
        "training decisions / s": training_rate(log),
        "agent ms / decision": ms_per_decision(frames["train"], "ppo"),
        "agent choose ms / decision": choose_ms(probed["train"], "Learned"),
        "pairnet ms / decision": ms_per_decision(frames["pairnet"], "pairnet"),
        "pairnet choose ms / decision": choose_ms(probed["pairnet"], "Learned"),
        "rollout ms / decision": ms_per_decision(frames["rollout"], "rollout"),
        "rollout choose ms / decision": choose_ms(probed["rollout"], "Rollout"),
        "fork ms": 1e3 * statistics.median(probed["rollout"]["fork_s"]),
        "fifo ms / task": fifo_ms,
        "recording ms / task": 1e3 * statistics.median(warm(frames["record"], "fifo")["s_per_task"]) - fifo_ms,
    }
    did = {"costs": {name: frame["cost"].tolist() for name, frame in frames.items()},
           "train.csv": log.drop(columns=[c for c in log.columns if c in TIMING]).fillna("").to_dict("list")}
    return figures, did


def main(base: str, rounds: int) -> None:
    here = Path(__file__).resolve().parents[2]
    with tempfile.TemporaryDirectory(prefix="heural-bench-") as tmp:
        tmp = Path(tmp)
        # The probe runs from outside both trees, so the heural it imports is the one first on its path.
        probe = tmp / "probe.py"
        probe.write_text((here / "heural" / "bench" / "probe.py").read_text())
        subprocess.run(["git", "-C", str(here), "worktree", "add", "--detach", str(tmp / "base"), base],
                       check=True, capture_output=True, text=True)
        # The installed heural maps heural.conf to this tree's conf/; the base runs on its own configs,
        # found first on its path as heural/conf.
        (tmp / "base" / "heural" / "conf").symlink_to("../conf")
        try:
            trees = {"this tree": here, f"base {base}": tmp / "base"}
            figures = {(setting, tree): {f: [] for f in FIGURES} for setting in SETTINGS for tree in trees}
            did = {}
            for r in range(rounds):
                for s, setting in enumerate(SETTINGS):
                    for k, (tree, path) in enumerate(trees.items()):
                        print(f"round {r + 1}/{rounds}: {setting}, {tree}", file=sys.stderr, flush=True)
                        got, did[setting, tree] = measure(path, setting, tmp / f"round{r}_setting{s}_tree{k}", probe)
                        for f in FIGURES:
                            figures[setting, tree][f].append(got[f])
        finally:
            subprocess.run(["git", "-C", str(here), "worktree", "remove", "--force", str(tmp / "base")],
                           capture_output=True)
    print(report(figures, did, list(trees), rounds))


def report(figures: dict, did: dict, trees: list[str], rounds: int) -> str:
    this, base = trees
    lines = [f"Machine: {machine()}", "", f"Median over {rounds} alternating rounds, each a median over warm "
             f"episodes; ratio = how many times faster this tree is than the {base}.", "",
             f"| setting | figure | {this} | {base} | ratio |", "|---|---|---|---|---|"]
    for setting in SETTINGS:
        for f in FIGURES:
            ours = statistics.median(figures[setting, this][f])
            theirs = statistics.median(figures[setting, base][f])
            ratio = ours / theirs if f in HIGHER_IS_BETTER else theirs / ours
            lines.append(f"| {setting} | {f} | {ours:.4g} | {theirs:.4g} | {ratio:.2f} x |")
    lines.append("")
    for setting in SETTINGS:
        ours, theirs = did[setting, this], did[setting, base]
        differ = [name for name in RUNS if ours["costs"][name] != theirs["costs"][name]]
        lines.append(f"- {setting}: costs: " + (f"DIFFER between the trees, in the {', '.join(differ)} runs" if differ
                                                 else "the same in both trees"))
        same = "the same in both trees" if ours["train.csv"] == theirs["train.csv"] else "DIFFER between the trees"
        lines.append(f"- {setting}: train.csv (timing columns aside): {same}")
    return "\n".join(lines)
