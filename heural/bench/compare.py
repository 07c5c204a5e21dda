"""This tree against a git revision, side by side on one machine: the four throughput ratios.

Timings on a shared machine drift, so both trees run the same command lines in alternating
rounds (this tree, the base, this tree, ...) and each figure is the median over rounds.
The base is checked out with `git worktree` into a temporary folder and run by the same
interpreter with its own tree (and its own conf/, linked as heural/conf) first on the path.
Only command lines both revisions accept are used, and only the figures both write
(train.csv's `steps_per_s`, eval.parquet's `s_per_task` and `decisions_per_s`), so any
revision since the agent landed can be a base.

Measured, for charging off (the same episodes, to the bit, in every revision since the
non-charging pinned costs were set) and on at 0.2 % a move (the rules differ slightly
since the battery calibration):
- training decisions per second: PPO collecting and updating, validation left out;
- the trained agent's milliseconds per decision in evaluation (greedy, not recorded);
- fifo's milliseconds per task;
- the recording's milliseconds per task: fifo recorded minus fifo not recorded.
"""

import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

import pandas as pd

from heural.bench.table import machine

# The runs: a short training of the paper's agent evaluated beside fifo, and fifo recorded.
TRAIN = ["policy=ppo", "trainer.episodes=6", "trainer.validate_every=1000", "trainer.validation_lists=1",
         "eval.lists=2", "eval.baselines=[fifo]", "eval.record=0", "eval.rrd=false"]
RECORD = ["policy=fifo", "eval.lists=2", "eval.baselines=[]", "eval.record=2", "eval.rrd=false",
          "eval.validate=false"]
SETTINGS = {"charging off": ["charging=false"], "charging on, 0.2 %": ["charging=true", "battery.discharge_per_move=0.2"]}
FIGURES = ("training decisions / s", "agent ms / decision", "fifo ms / task", "recording ms / task")
# Higher is better for the first figure, lower for the others: the ratio is always "x faster".
HIGHER_IS_BETTER = {"training decisions / s"}


def _run(tree: Path, overrides: list[str], out: Path) -> None:
    env = {**os.environ, "PYTHONPATH": str(tree)}
    subprocess.run([sys.executable, "-m", "heural.run", *overrides, f"hydra.run.dir={out}"], cwd=tree, env=env,
                   check=True, capture_output=True, text=True)


def measure(tree: Path, setting: list[str], scratch: Path) -> dict[str, float]:
    """The four figures of one round in `tree`."""
    train, record = scratch / "train", scratch / "record"
    _run(tree, TRAIN + setting, train)
    _run(tree, RECORD + setting, record)
    log = pd.read_csv(train / "train.csv")
    frame = pd.read_parquet(train / "eval.parquet")
    recorded = pd.read_parquet(record / "eval.parquet")
    agent = frame[frame["policy"] == "ppo"]
    fifo_ms = 1e3 * frame[frame["policy"] == "fifo"]["s_per_task"].mean()
    return {
        "training decisions / s": float(log["steps_per_s"].iloc[-1]),
        "agent ms / decision": float((1e3 / agent["decisions_per_s"]).mean()),
        "fifo ms / task": fifo_ms,
        "recording ms / task": 1e3 * recorded["s_per_task"].mean() - fifo_ms,
    }


def main(base: str, rounds: int) -> None:
    here = Path(__file__).resolve().parents[2]
    with tempfile.TemporaryDirectory(prefix="heural-bench-") as tmp:
        tmp = Path(tmp)
        subprocess.run(["git", "-C", str(here), "worktree", "add", "--detach", str(tmp / "base"), base],
                       check=True, capture_output=True, text=True)
        # The installed heural maps heural.conf to this tree's conf/; the base runs on its own configs,
        # found first on its path as heural/conf.
        (tmp / "base" / "heural" / "conf").symlink_to("../conf")
        try:
            trees = {"this tree": here, f"base {base}": tmp / "base"}
            figures = {(name, tree): {f: [] for f in FIGURES} for name in SETTINGS for tree in trees}
            for r in range(rounds):
                for s, (setting, overrides) in enumerate(SETTINGS.items()):
                    for k, (tree, path) in enumerate(trees.items()):
                        print(f"round {r + 1}/{rounds}: {setting}, {tree}", file=sys.stderr, flush=True)
                        got = measure(path, overrides, tmp / f"round{r}_setting{s}_tree{k}")
                        for f in FIGURES:
                            figures[setting, tree][f].append(got[f])
        finally:
            subprocess.run(["git", "-C", str(here), "worktree", "remove", "--force", str(tmp / "base")],
                           capture_output=True)
    print(report(figures, list(trees), rounds))


def report(figures: dict, trees: list[str], rounds: int) -> str:
    this, base = trees
    lines = [f"Machine: {machine()}", "", f"Median over {rounds} alternating rounds; ratio = how many times "
             f"faster this tree is than the {base}.", "",
             f"| setting | figure | {this} | {base} | ratio |", "|---|---|---|---|---|"]
    for setting in SETTINGS:
        for f in FIGURES:
            ours = statistics.median(figures[setting, this][f])
            theirs = statistics.median(figures[setting, base][f])
            ratio = ours / theirs if f in HIGHER_IS_BETTER else theirs / ours
            lines.append(f"| {setting} | {f} | {ours:.4g} | {theirs:.4g} | {ratio:.2f} x |")
    return "\n".join(lines)
