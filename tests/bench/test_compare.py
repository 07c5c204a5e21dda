"""The side-by-side bench: what the probe records of a real run, and how the figures are read off the runs."""

import json
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

from heural.bench import compare, probe
from tests.commandline import subprocess_env

ROOT = Path(__file__).resolve().parents[2]


def test_probe_times_every_choose_of_every_episode_and_every_fork(tmp_path):
    """A rollout run of 3 short lists (one a test set): one probe episode per evaluated episode, with its
    decisions, the rollout's own `choose` timed (the base rule's calls inside its forks are not separate
    episodes), and a fork per LA slot tried: more than one a decision, at most the LA's 5. fifo, played
    by the compiled loop, is never asked."""
    script = tmp_path / "probe.py"
    script.write_text(Path(probe.__file__).read_text())
    out = tmp_path / "probed.json"
    subprocess.run([sys.executable, str(script), str(out), "policy=rollout", "policy.horizon=2", "tasks=30",
                    "fleet=3", "eval.lists=1", "eval.baselines=[fifo]", "eval.test_seed=7357",
                    "eval.record=0", "eval.rrd=false", f"hydra.run.dir={tmp_path / 'run'}"],
                   cwd=tmp_path, env={**subprocess_env(), "PYTHONPATH": str(ROOT)}, check=True, capture_output=True)
    probed = json.loads(out.read_text())
    frame = pd.read_parquet(tmp_path / "run" / "eval.parquet")
    asked = frame["decisions"].where(frame["policy"] == "rollout", 0)
    assert [(e["policy"], e["decisions"]) for e in probed["episodes"]] == \
        list(zip(frame["policy"].map({"rollout": "Rollout", "fifo": "Fifo"}), asked))
    assert [e["choose_s"] > 0 for e in probed["episodes"]] == (frame["policy"] == "rollout").tolist()
    rollout_decisions = int(frame[frame["policy"] == "rollout"]["decisions"].sum())
    assert rollout_decisions < len(probed["fork_s"]) <= 5 * rollout_decisions
    rollouts = [1e3 * e["choose_s"] / e["decisions"] for e in probed["episodes"] if e["policy"] == "Rollout"]
    assert len(rollouts) == 3
    assert compare.choose_ms(probed, "Rollout") == pytest.approx((rollouts[1] + rollouts[2]) / 2)


def test_warm_figures_leave_out_each_policys_first_episode():
    frame = pd.DataFrame({"policy": ["ppo", "ppo", "fifo", "ppo", "fifo", "fifo"],
                          "decisions_per_s": [10.0, 1000.0, 1.0, 500.0, 200.0, 100.0]})
    assert compare.ms_per_decision(frame, "ppo") == pytest.approx(1.5)     # median of 1 and 2 ms
    assert compare.ms_per_decision(frame, "fifo") == pytest.approx(7.5)    # median of 5 and 10 ms


def test_training_rate_counts_the_decisions_after_the_first_row():
    # 1,000 decisions in the first 10 s, then 3,000 more in 2 s.
    log = pd.DataFrame({"steps_per_s": [100.0, 2000 / 11, 4000 / 12], "wall_s": [10.0, 11.0, 12.0]})
    assert compare.training_rate(log) == pytest.approx(1500.0)


def test_report_gives_each_ratio_as_times_faster_and_says_when_the_trees_did_different_work():
    this, base = "this tree", "base abc"
    figures = {(s, t): {f: [1.0] for f in compare.FIGURES} for s in compare.SETTINGS for t in (this, base)}
    for s in compare.SETTINGS:
        figures[s, this]["fifo ms / task"] = [0.02, 0.03, 0.025]
        figures[s, base]["fifo ms / task"] = [0.1]
        figures[s, this]["training decisions / s"] = [3000.0]
        figures[s, base]["training decisions / s"] = [1000.0]
    same = {"costs": {name: [1.0] for name in compare.RUNS}, "train.csv": {"cost": [1.0]}}
    did = {(s, t): same for s in compare.SETTINGS for t in (this, base)}
    did["charging off", base] = {"costs": {**same["costs"], "pairnet": [1.5]}, "train.csv": {"cost": [1.0]}}
    text = compare.report(figures, did, [this, base], 3)
    assert "| charging off | fifo ms / task | 0.025 | 0.1 | 4.00 x |" in text
    assert "| charging off | training decisions / s | 3000 | 1000 | 3.00 x |" in text
    assert "- charging off: costs: DIFFER between the trees, in the pairnet runs" in text
    assert "- charging on, 0.2 %: costs: the same in both trees" in text
