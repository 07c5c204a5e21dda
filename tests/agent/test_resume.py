"""Exact resume: a training run killed by SIGKILL at a random moment and resumed ends with the same
train.csv (wall-clock columns aside), the same checkpoints and the same eval.parquet (timings
aside) as a run never killed. And the run folder guards: nothing is overwritten silently."""

import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import torch

ROOT = Path(__file__).resolve().parents[2]
BASE = ["policy=ppo", "tasks=30", "fleet=4", "trainer.episodes=8", "trainer.num_steps=16", "trainer.validate_every=2",
        "trainer.validation_lists=1", "eval.lists=1", "eval.baselines=[fifo]", "eval.record=1", "eval.rrd=false", "eval.test_seed=7357"]
WALL_CLOCK = ["steps_per_s", "wall_s"]
TIMINGS = ["seconds", "s_per_task", "decisions_per_s"]


def command(folder: Path, *extra: str) -> list[str]:
    return [sys.executable, "-m", "heural.run", *BASE, *extra, f"hydra.run.dir={folder}"]


def run(folder: Path, *extra: str) -> subprocess.CompletedProcess:
    return subprocess.run(command(folder, *extra), cwd=ROOT, capture_output=True, text=True)


def killed_then_resumed(folder: Path, envs: str, delay: float) -> None:
    """Start the run, SIGKILL it after `delay` seconds, then finish it the way a user would."""
    process = subprocess.Popen(command(folder, envs), cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    time.sleep(delay)
    process.send_signal(signal.SIGKILL)
    process.wait()
    # A run that wrote a checkpoint (a best.pt alone, when the kill came before the first last.pt) is resumed.
    resume = ["resume=true"] if (folder / "checkpoints").is_dir() else []
    done = run(folder, envs, *resume)
    assert done.returncode == 0, done.stderr


def assert_same_results(a: Path, b: Path) -> None:
    pd.testing.assert_frame_equal(pd.read_csv(a / "train.csv").drop(columns=WALL_CLOCK),
                                  pd.read_csv(b / "train.csv").drop(columns=WALL_CLOCK))
    pd.testing.assert_frame_equal(pd.read_parquet(a / "eval.parquet").drop(columns=TIMINGS),
                                  pd.read_parquet(b / "eval.parquet").drop(columns=TIMINGS))
    for name in ("last.pt", "best.pt"):
        x, y = (torch.load(f / "checkpoints" / name, weights_only=True) for f in (a, b))
        for key in ("policy", "episodes", "best", "trained_on"):
            assert _same(x[key], y[key]), (name, key)
        if name == "last.pt":
            assert _same(x["trainer"], y["trainer"])
            assert _same([{k: v for k, v in r.items() if k not in WALL_CLOCK} for r in x["rows"]],
                         [{k: v for k, v in r.items() if k not in WALL_CLOCK} for r in y["rows"]])


def _same(x, y) -> bool:
    if isinstance(x, torch.Tensor):
        return isinstance(y, torch.Tensor) and torch.equal(x, y)
    if isinstance(x, dict):
        return isinstance(y, dict) and x.keys() == y.keys() and all(_same(x[k], y[k]) for k in x)
    if isinstance(x, list | tuple):
        return len(x) == len(y) and all(_same(i, j) for i, j in zip(x, y))
    return x == y


def kill_points(envs: str, n: int, seed: int) -> list[tuple[str, float]]:
    return [(envs, float(delay)) for delay in np.random.default_rng(seed).uniform(4.0, 14.0, n)]


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """Each setting's run, never killed (the first run also warms the compiled code's cache)."""
    folders = {}
    for envs in ("trainer.num_envs=2", "trainer.num_envs=4"):
        folder = tmp_path_factory.mktemp("reference")
        done = run(folder, envs)
        assert done.returncode == 0, done.stderr
        folders[envs] = folder
    return folders


@pytest.mark.parametrize("envs, delay", kill_points("trainer.num_envs=2", 1, 0) + kill_points("trainer.num_envs=4", 1, 1))
def test_a_run_killed_at_a_random_moment_resumes_to_the_same_results(reference, tmp_path, envs, delay):
    killed_then_resumed(tmp_path / "run", envs, delay)
    assert_same_results(reference[envs], tmp_path / "run")


@pytest.mark.slow
@pytest.mark.parametrize("envs, delay", kill_points("trainer.num_envs=2", 4, 2) + kill_points("trainer.num_envs=4", 4, 3))
def test_more_random_kill_points(reference, tmp_path, envs, delay):
    killed_then_resumed(tmp_path / "run", envs, delay)
    assert_same_results(reference[envs], tmp_path / "run")


def test_a_finished_folder_is_never_overwritten_and_resume_needs_a_checkpoint(reference, tmp_path):
    folder = reference["trainer.num_envs=2"]
    before = (folder / "train.csv").read_bytes(), (folder / "checkpoints" / "last.pt").read_bytes()
    again = run(folder, "trainer.num_envs=2")
    assert again.returncode == 2 and "holds an earlier run" in again.stderr and "resume=true" in again.stderr
    fifo = run(folder, "policy=fifo")
    assert fifo.returncode == 2 and len(fifo.stderr.strip().splitlines()) == 1
    other = run(folder, "trainer.num_envs=2", "resume=true", "seed=5")
    assert other.returncode == 2 and "seed: 0 then, 5 now" in other.stderr
    assert ((folder / "train.csv").read_bytes(), (folder / "checkpoints" / "last.pt").read_bytes()) == before
    empty = run(tmp_path / "new", "resume=true")
    assert empty.returncode == 2 and "holds no checkpoints/last.pt" in empty.stderr


def test_a_run_stopped_before_its_first_last_pt_is_resumed_from_its_start(reference, tmp_path):
    """The first validation writes best.pt before the first last.pt: a kill between them leaves best.pt alone,
    and resume=true (which nothing else there could continue) runs it from its start, as if never killed."""
    folder = tmp_path / "run"
    (folder / "checkpoints").mkdir(parents=True)
    shutil.copy(reference["trainer.num_envs=2"] / "checkpoints" / "best.pt", folder / "checkpoints" / "best.pt")
    (folder / "checkpoints" / ".last.pt.123.tmp").write_bytes(b"half")
    fresh = run(folder, "trainer.num_envs=2")
    assert fresh.returncode == 2 and "holds an earlier run (checkpoints)" in fresh.stderr
    done = run(folder, "trainer.num_envs=2", "resume=true")
    assert done.returncode == 0, done.stderr
    assert_same_results(reference["trainer.num_envs=2"], folder)
    # More than a kill before the first checkpoint leaves is not taken for one.
    other = tmp_path / "other"
    (other / "checkpoints").mkdir(parents=True)
    (other / "checkpoints" / "best.pt").write_bytes(b"")
    (other / "train.csv").write_text("episode\n")
    refused = run(other, "trainer.num_envs=2", "resume=true")
    assert refused.returncode == 2 and "holds no checkpoints/last.pt" in refused.stderr


def test_sigkill_leaves_no_half_file(tmp_path):
    """Kill early and often: every file in the folder is whole (it loads), or absent."""
    folder = tmp_path / "run"
    for delay in (3.0, 5.0, 7.0):
        resume = ["resume=true"] if (folder / "checkpoints" / "last.pt").is_file() else []
        process = subprocess.Popen(command(folder, "trainer.num_envs=2", *resume), cwd=ROOT,
                                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        time.sleep(delay)
        process.send_signal(signal.SIGKILL)
        process.wait()
        for path in (folder / "checkpoints").glob("*.pt"):
            torch.load(path, weights_only=True)
        if (folder / "train.csv").is_file():
            rows = pd.read_csv(folder / "train.csv")
            assert list(rows["episode"]) == list(range(1, len(rows) + 1))
