"""heural.reproduce: a run's comparison with its reproduction (bit for bit, clocks left out), its bad input,
and (slow) a tiny training run rebuilt from its own folder."""

import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import torch

from heural.reproduce import TIMING, main
from tests.commandline import subprocess_env

ROOT = Path(__file__).resolve().parents[1]
HEADER = ["episode", "update", "cost", "validation_cost", "wall_s", "steps_per_s"]


def fake_run(folder: Path) -> Path:
    """A run folder as training leaves it: train.csv and a checkpoint with weights and rows."""
    (folder / "checkpoints").mkdir(parents=True)
    (folder / "train.csv").write_text(",".join(HEADER) + "\n1,4,33.71275,,2.83,721.8\n2,4,33.84875,35.5,5.61,722.0\n")
    torch.save({"policy": {"w": torch.tensor([[0.5, -0.0], [1e-8, 2.0]]), "b": torch.zeros(2)}, "best": 35.5,
                "rows": [{"episode": 1, "cost": 33.71275, "wall_s": 2.83}]}, folder / "checkpoints" / "best.pt")
    return folder


def compared(run: Path, again: Path, capsys) -> tuple[int, str]:
    code = main([str(run), "--against", str(again)])
    return code, capsys.readouterr().out


@pytest.fixture
def pair(tmp_path):
    run = fake_run(tmp_path / "run")
    again = tmp_path / "again"
    shutil.copytree(run, again)
    return run, again


def test_the_same_files_are_reported_identical(pair, capsys):
    code, out = compared(*pair, capsys)
    assert code == 0
    assert out.splitlines() == [
        "train.csv: identical (columns wall_s, cpu_s, label_cpu_s, steps_per_s left out, being clocks)",
        "checkpoints/best.pt: identical, 2 tensors to the byte"]


def test_a_changed_train_csv_value_is_the_first_difference_and_exit_1(pair, capsys):
    run, again = pair
    (again / "train.csv").write_text((again / "train.csv").read_text().replace("33.84875", "33.84876"))
    code, out = compared(run, again, capsys)
    assert code == 1
    assert out.splitlines()[0] == ("train.csv: row 2 (episode 2), column cost: the run's '33.84875', "
                                   "reproduced '33.84876'")


def test_the_clocks_may_differ(pair, capsys):
    run, again = pair
    assert {"wall_s", "steps_per_s"} <= set(TIMING)
    (again / "train.csv").write_text((again / "train.csv").read_text().replace("5.61,722.0", "9.99,100.0"))
    state = torch.load(again / "checkpoints" / "best.pt", weights_only=True)
    state["rows"][0]["wall_s"] = 99.0
    torch.save(state, again / "checkpoints" / "best.pt")
    assert compared(run, again, capsys)[0] == 0


@pytest.mark.parametrize("change, says", [
    (lambda s: s["policy"]["w"].__setitem__((0, 1), 0.0), "policy.w differs"),  # -0.0 against 0.0: other bits
    (lambda s: s["policy"]["b"].__setitem__(1, 1e-45), "policy.b differs"),
    (lambda s: s.__setitem__("best", 35.50000000000001), "best differs"),
    (lambda s: s["rows"][0].__setitem__("cost", 1.0), "rows[0].cost differs"),
    (lambda s: s.pop("best"), "best is only in the run"),
])
def test_a_changed_checkpoint_entry_is_a_difference(pair, capsys, change, says):
    run, again = pair
    state = torch.load(again / "checkpoints" / "best.pt", weights_only=True)
    change(state)
    torch.save(state, again / "checkpoints" / "best.pt")
    code, out = compared(run, again, capsys)
    assert code == 1
    assert out.splitlines()[1].startswith(f"checkpoints/best.pt: {says}"), out


def test_fewer_rows_is_a_difference(pair, capsys):
    run, again = pair
    (again / "train.csv").write_text("\n".join((again / "train.csv").read_text().splitlines()[:2]) + "\n")
    code, out = compared(run, again, capsys)
    assert code == 1 and out.splitlines()[0] == "train.csv: the run has 2 rows, the reproduction 1"


@pytest.mark.parametrize("args, says", [
    (["{t}/missing"], "no such run folder"),
    (["{t}"], "not a training run"),
    (["{t}/run", "--out", "{t}/run/again"], "inside the run folder"),
    (["{t}/run", "--against", "{t}"], "holds no train.csv"),
    (["{t}/run", "--out", "{t}/again"], "no .hydra/config.yaml"),
])
def test_bad_input_is_one_line_and_exit_2(tmp_path, capsys, args, says):
    fake_run(tmp_path / "run")
    code = main([a.format(t=tmp_path) for a in args])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and says in err[0], err
    assert not (tmp_path / "run" / "again").exists()


@pytest.mark.slow
def test_a_tiny_training_run_rebuilds_bit_for_bit(tmp_path):
    run = tmp_path / "run"
    trained = subprocess.run([sys.executable, "-m", "heural.run", "policy=ppo", "tasks=30", "fleet=4",
                              "trainer.episodes=4", "trainer.num_steps=16", "trainer.num_envs=2",
                              "trainer.validate_every=2", "trainer.validation_lists=1", "eval.lists=1",
                              "eval.baselines=[]", "eval.record=0", "eval.rrd=false", "eval.test_seed=7357",
                              f"hydra.run.dir={run}"], cwd=tmp_path, env=subprocess_env(), capture_output=True,
                             text=True, timeout=900)
    assert trained.returncode == 0, trained.stderr
    again = subprocess.run([sys.executable, "-m", "heural.reproduce", str(run), "--out", str(tmp_path / "again")],
                           cwd=ROOT, env=subprocess_env(), capture_output=True, text=True, timeout=900)
    assert again.returncode == 0, again.stdout + again.stderr
    lines = again.stdout.splitlines()
    assert lines[-3:] == ["train.csv: identical (columns wall_s, cpu_s, label_cpu_s, steps_per_s left out, "
                          "being clocks)",
                          "checkpoints/best.pt: identical, 24 tensors to the byte",
                          "checkpoints/last.pt: identical, 126 tensors to the byte"]
    assert not (tmp_path / "again" / "eval.parquet").exists()
