"""Sweeps (`python -m heural.run -m ...`) on the basic, joblib and submitit_local launchers, as a user runs them.

Each sweep has a good job and one that fails inside the job (a fleet larger than the floor,
which only the job's own build sees): the good one must finish and the sweep must say which
one failed, with exit code 1, on every launcher.
"""

import json
import subprocess
import sys

import pandas as pd
import pytest
from omegaconf import OmegaConf

from heural.sweep import SweepReport, write_status

# fifo: the default policy, ppo, would train.
TINY = ["policy=fifo", "tasks=20", "eval.lists=1", "eval.baselines=[]", "eval.record=0", "eval.test_seed=7357"]
GOOD = "0_eval.baselines=[],eval.lists=1,eval.record=0,eval.test_seed=7357,fleet=4,policy=fifo,tasks=20"
BAD = "1_eval.baselines=[],eval.lists=1,eval.record=0,eval.test_seed=7357,fleet=5000,policy=fifo,tasks=20"


def sweep(tmp_path, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "heural.run", "-m", *args, *TINY, f"hydra.sweep.dir={tmp_path}"],
                          capture_output=True, text=True, timeout=900, cwd=tmp_path)


@pytest.mark.parametrize("launcher", ["basic", "joblib", "submitit_local"])
def test_a_failed_job_does_not_stop_the_sweep_and_is_reported(launcher, tmp_path):
    extra = [] if launcher == "basic" else [f"hydra/launcher={launcher}"]
    done = sweep(tmp_path, *extra, "fleet=4,5000")
    assert done.returncode == 1, done.stderr
    assert "Traceback" not in done.stderr
    good, bad = json.loads((tmp_path / GOOD / "job.json").read_text()), json.loads((tmp_path / BAD / "job.json").read_text())
    assert good["status"] == "ok" and good["error"] is None
    assert bad["status"] == "failed"
    assert bad["error"] == "bad input: fleet=5000: layout open64 has only 4088 free non-dock cells; allowed 1..4088"
    frame = pd.read_parquet(tmp_path / GOOD / "eval.parquet")
    assert set(frame["fleet"]) == {4} and (frame["delivered"] == 20).all()
    assert not (tmp_path / BAD / "eval.parquet").exists()
    assert f"sweep {tmp_path}: 1 of 2 jobs finished" in done.stdout
    assert f"  {BAD}: failed in " in done.stdout
    assert done.stderr.strip().splitlines()[-1] == f"error: 1 of 2 jobs failed: {BAD}"


def test_a_sweep_that_succeeds_exits_0_with_one_folder_per_job_named_by_its_overrides(tmp_path):
    done = sweep(tmp_path, "dataset=gauss,uniform", "charging=true,false", "fleet=3")
    assert done.returncode == 0, done.stderr
    names = sorted(d.name for d in tmp_path.iterdir() if d.is_dir() and not d.name.startswith("."))
    assert len(names) == 4 and names[0].startswith("0_charging=True,dataset=gauss,")
    for name in names:
        assert json.loads((tmp_path / name / "job.json").read_text())["status"] == "ok"
        assert (tmp_path / name / "eval.parquet").is_file() and (tmp_path / name / ".hydra" / "config.yaml").is_file()
    assert "4 of 4 jobs finished" in done.stdout
    # Each job's lines in the terminal start with its number; its run.log has them without. A line
    # per test list: 3 test sets for gauss, 2 for uniform.
    progress = [line for line in done.stdout.splitlines() if " evaluation: " in line]
    assert sorted({line.split()[0] for line in progress}) == ["#0", "#1", "#2", "#3"] and len(progress) == 3 + 3 + 2 + 2
    assert all(" - evaluation: " in line for name in names for line in (tmp_path / name / "run.log").read_text().splitlines()
               if "evaluation:" in line)


def test_the_slurm_launcher_composes_with_the_projects_resources(tmp_path):
    done = subprocess.run([sys.executable, "-m", "heural.run", "hydra/launcher=slurm", "--cfg", "hydra"],
                          capture_output=True, text=True, timeout=600, cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    launcher = done.stdout.split("\n  launcher:\n", 1)[1].split("\n  sweeper:", 1)[0]
    assert "_target_: hydra_plugins.hydra_submitit_launcher.submitit_launcher.SlurmLauncher" in launcher
    assert "cpus_per_task: 2" in launcher and "timeout_min: 60" in launcher


def test_a_job_killed_before_it_wrote_its_status_is_reported_as_unfinished(tmp_path, capsys):
    for name in ("0_seed=0", "1_seed=1", "10_seed=10"):
        (tmp_path / name / ".hydra").mkdir(parents=True)
    write_status(tmp_path / "0_seed=0", "ok", 12.34)
    write_status(tmp_path / "10_seed=10", "ok", 1.0)
    with pytest.raises(SystemExit) as exit_:
        SweepReport().on_multirun_end(OmegaConf.create({"hydra": {"sweep": {"dir": str(tmp_path)}}}))
    assert exit_.value.code == 1
    out, err = capsys.readouterr()
    assert out.splitlines() == [f"sweep {tmp_path}: 2 of 3 jobs finished", "  0_seed=0: ok in 12.3 s",
                                "  1_seed=1: no status (killed before it ended?)", "  10_seed=10: ok in 1.0 s"]
    assert err == "error: 1 of 3 jobs failed: 1_seed=1\n"
