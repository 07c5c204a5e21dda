"""provenance.json: every run folder names the code's commit, whether its tree was dirty, and the thread
counts; "unknown" outside a git tree; a resume adds its own start."""

import json
import subprocess

import numba
import torch

from heural import provenance
from heural.run import run


def git(*args: str) -> str:
    done = subprocess.run(["git", *args], cwd=provenance.CODE, capture_output=True, text=True, check=True)
    return done.stdout.strip()


def test_a_run_folder_records_the_commit_and_the_threads(compose_cfg, tmp_path):
    run(compose_cfg("tasks=20", "eval.record=0", "eval.rrd=false"), tmp_path)
    record = json.loads((tmp_path / "provenance.json").read_text())
    assert record["commit"] == git("rev-parse", "HEAD")
    assert isinstance(record["dirty"], bool)
    assert (record["torch_threads"], record["numba_threads"]) == (torch.get_num_threads(), numba.get_num_threads())
    assert record["test_stream"] == "development" and record["torch"] == torch.__version__
    assert "resumed" not in record


def test_dirty_means_a_changed_tracked_file_or_new_code_not_a_run_folder(monkeypatch, tmp_path):
    """A run inside the repository makes its own untracked folder: that is not a change of the code."""
    def in_repo(*args: str) -> None:
        subprocess.run(["git", "-c", "user.name=t", "-c", "user.email=t@t", *args], cwd=tmp_path, check=True,
                       capture_output=True)

    (tmp_path / "heural").mkdir()
    (tmp_path / "conf").mkdir()
    (tmp_path / "heural" / "provenance.py").write_text("")
    (tmp_path / "conf" / "config.yaml").write_text("a: 1\n")
    in_repo("init", "-q")
    in_repo("add", "-A")
    in_repo("commit", "-q", "-m", "code")
    monkeypatch.setattr(provenance, "CODE", tmp_path / "heural")
    head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=tmp_path, capture_output=True, text=True).stdout.strip()
    assert provenance.code_commit() == (head, False)
    (tmp_path / "results" / "run").mkdir(parents=True)
    (tmp_path / "results" / "run" / "eval.parquet").write_text("")
    assert provenance.code_commit() == (head, False)
    (tmp_path / "conf" / "extra.yaml").write_text("")
    assert provenance.code_commit() == (head, True)
    (tmp_path / "conf" / "extra.yaml").unlink()
    (tmp_path / "heural" / "provenance.py").write_text("# changed\n")
    assert provenance.code_commit() == (head, True)


def test_outside_a_git_tree_the_commit_is_unknown(monkeypatch, tmp_path):
    monkeypatch.setattr(provenance, "CODE", tmp_path)
    assert provenance.code_commit() == ("unknown", "unknown")
    record = provenance.write_provenance(tmp_path / "run", "sealed", resumed=False)
    assert json.loads((tmp_path / "run" / "provenance.json").read_text()) == record
    assert (record["commit"], record["dirty"], record["test_stream"]) == ("unknown", "unknown", "sealed")


def test_a_resume_keeps_the_first_start_and_adds_its_own(monkeypatch, tmp_path):
    first = provenance.write_provenance(tmp_path, "development", resumed=False)
    monkeypatch.setattr(provenance, "CODE", tmp_path / "elsewhere")
    again = provenance.write_provenance(tmp_path, "development", resumed=True)
    assert {k: v for k, v in again.items() if k != "resumed"} == first
    assert again["resumed"] == [{"commit": "unknown", "dirty": "unknown", "torch_threads": torch.get_num_threads(),
                                 "numba_threads": numba.get_num_threads()}]
