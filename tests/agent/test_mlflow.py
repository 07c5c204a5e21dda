"""`logger=mlflow`: a run, a resumed run and a sweep in a local MLflow store, read back through MLflow's own client."""

import csv
import json
import subprocess
import sys

import pandas as pd
import pytest
from mlflow.tracking import MlflowClient

from tests.commandline import assert_one_line, main_in_process, subprocess_env
from heural.agent.settings import MLflow
from heural.agent.tracking import DEFAULT_EXPERIMENT, RUN_FILE, open_run
from heural.errors import ConfigError
from heural.run import run

TINY = ("policy=ppo", "tasks=30", "fleet=4", "trainer.episodes=4", "trainer.num_steps=16",
        "trainer.num_envs=2", "trainer.validate_every=2", "trainer.validation_lists=1", "logger=mlflow")


def store(tmp_path) -> str:
    return f"sqlite:///{tmp_path}/store/mlflow.db"


def rows(path) -> list[dict]:
    with path.open(newline="") as f:
        return list(csv.DictReader(f))


def test_a_run_and_its_resume_are_one_mlflow_run_with_params_curves_and_artifacts(compose_cfg, tmp_path):
    out = tmp_path / "run"
    run(compose_cfg(*TINY, f"logger.tracking_uri={store(tmp_path)}"), out)
    first = json.loads((out / RUN_FILE).read_text())["run_id"]
    frame = run(compose_cfg(*TINY, f"logger.tracking_uri={store(tmp_path)}", "trainer.episodes=6", "resume=true"), out)
    record = json.loads((out / RUN_FILE).read_text())
    assert record["run_id"] == first and record["experiment"] == DEFAULT_EXPERIMENT

    client = MlflowClient(tracking_uri=store(tmp_path))
    (experiment,) = [e for e in client.search_experiments() if e.name == DEFAULT_EXPERIMENT]
    (found,) = client.search_runs([experiment.experiment_id])
    assert found.info.run_id == first and found.info.run_name == "run" and found.info.status == "FINISHED"
    # The composed config by its dotted keys; a key a resume may change keeps its first value, the new one a tag.
    params = found.data.params
    assert {k: params[k] for k in ("fleet", "tasks", "policy.name", "trainer.num_steps", "trainer.lr", "eval.lists")} \
        == {"fleet": "4", "tasks": "30", "policy.name": "ppo", "trainer.num_steps": "16", "trainer.lr": "0.0003",
            "eval.lists": "1"}
    assert params["trainer.episodes"] == "4" and found.data.tags["trainer.episodes"] == "6"
    # Every train.csv column but the episode, at the episode, each episode once across the resume.
    log = rows(out / "train.csv")
    assert [int(r["episode"]) for r in log] == [1, 2, 3, 4, 5, 6]
    for column in ("return", "cost", "value_loss", "entropy", "validation_cost"):
        history = sorted((m.step, m.value) for m in client.get_metric_history(first, column))
        assert history == [(int(r["episode"]), pytest.approx(float(r[column]))) for r in log if r[column] != ""], column
    assert [m.step for m in client.get_metric_history(first, "validation_cost")] == [2, 4, 6]
    # The mean test cost per test set and policy, under the stream's name, after each evaluation (4, then 6 episodes).
    means = frame.groupby(["test_set", "policy"])["cost"].mean()
    assert len(means) == 6
    for (test_set, policy), cost in means.items():
        history = client.get_metric_history(first, f"development/cost.{test_set}.{policy}")
        assert [m.step for m in history] == [4, 6] and history[-1].value == pytest.approx(cost), (test_set, policy)
    # The artifacts, byte for byte as the run folder has them.
    assert sorted(a.path for a in client.list_artifacts(first)) == ["checkpoints", "episode.rrd", "eval.parquet"]
    assert [a.path for a in client.list_artifacts(first, "checkpoints")] == ["checkpoints/best.pt"]
    fetched = client.download_artifacts(first, "", str(tmp_path / "fetched"))
    for name in ("eval.parquet", "checkpoints/best.pt", "episode.rrd"):
        assert (tmp_path / "fetched" / name).read_bytes() == (out / name).read_bytes(), name
    assert pd.read_parquet(f"{fetched}/eval.parquet").equals(frame)


def test_a_sweeps_jobs_side_by_side_are_runs_of_one_experiment_named_after_the_sweep(tmp_path):
    sweep = tmp_path / "sweep"
    done = subprocess.run([sys.executable, "-m", "heural.run", "-m", "hydra/launcher=joblib", "seed=0,1",
                           "policy=fifo", "tasks=20", "fleet=3", "eval.lists=1", "eval.baselines=[]", "eval.record=0",
                           "eval.test_seed=7357", "logger=mlflow", f"logger.tracking_uri={store(tmp_path)}",
                           f"hydra.sweep.dir={sweep}"],
                          capture_output=True, text=True, timeout=900, cwd=tmp_path, env=subprocess_env())
    assert done.returncode == 0, done.stderr
    client = MlflowClient(tracking_uri=store(tmp_path))
    experiment = client.get_experiment_by_name(str(sweep))
    found = client.search_runs([experiment.experiment_id])
    folders = sorted(d.name for d in sweep.iterdir() if d.is_dir() and not d.name.startswith("."))
    assert len(folders) == 2 and sorted(r.info.run_name for r in found) == folders
    for r in found:
        assert r.info.status == "FINISHED"
        frame = pd.read_parquet(sweep / r.info.run_name / "eval.parquet")
        assert r.data.params["seed"] == str(frame["seed"].iloc[0])
        assert r.data.metrics["development/cost.similar.fifo"] == pytest.approx(
            frame[frame["test_set"] == "similar"]["cost"].mean())
    assert sorted(r.data.params["seed"] for r in found) == ["0", "1"]


def test_a_resume_whose_mlflow_run_the_store_lacks_is_refused(tmp_path):
    (tmp_path / "run").mkdir()
    (tmp_path / "run" / RUN_FILE).write_text(json.dumps({"run_id": "0" * 32}))
    with pytest.raises(ConfigError, match=f"names MLflow run {'0' * 32}, which sqlite:///.* does not hold"):
        open_run(MLflow(tracking_uri=store(tmp_path)), {"fleet": 4}, tmp_path / "run", resume=True, sweep=None)


def test_logger_mlflow_without_mlflow_installed_is_one_line_naming_the_extra(tmp_path, monkeypatch, capsys):
    # As if MLflow were not installed: importing it fails and finding it finds nothing.
    monkeypatch.setitem(sys.modules, "mlflow", None)
    code, err = main_in_process(["policy=fifo", "eval.test_seed=7357", "logger=mlflow", f"hydra.run.dir={tmp_path}/run"], monkeypatch, capsys)
    assert code == 2
    assert_one_line(err, "logger=mlflow needs MLflow, which is not installed: pip install -e '.[tracking]'")
    assert not (tmp_path / "run").exists()


def test_mlflow_is_imported_only_when_a_run_opens_one(tmp_path):
    # A run's modules and a config with logger=mlflow, checked, load no MLflow; a run without it never opens one.
    probe = ("import sys\nfrom hydra import compose, initialize_config_dir\nimport heural.job\n"
             "from heural.config import CONF_DIR, checked\n"
             "with initialize_config_dir(config_dir=str(CONF_DIR), version_base='1.3'):\n"
             "    print(type(checked(compose('config', overrides=['logger=mlflow'])).logger).__name__)\n"
             "print(sorted(m for m in sys.modules if m.split('.')[0] == 'mlflow'))")
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=300,
                          env=subprocess_env(), cwd=tmp_path)
    assert done.stdout.split("\n")[:2] == ["MLflow", "[]"], done.stderr


def test_a_continued_run_logs_only_the_episodes_past_its_history_and_no_text_column(tmp_path):
    settings, out = MLflow(tracking_uri=store(tmp_path)), tmp_path / "run"
    out.mkdir()
    rows_ = [{"episode": e, "player": "teacher" if e < 3 else "student", "cost": 1.0 + e,
              "validation_cost": "" if e % 2 else 0.5 * e} for e in (1, 2, 3, 4)]
    first = open_run(settings, {"fleet": 4, "trainer.episodes": 2}, out, resume=False, sweep="multirun/a")
    first.write(rows_[:2])
    # As after a kill between a checkpoint of 3 episodes and their log: the resumed run hands in all 3, then the 4th.
    again = open_run(settings, {"fleet": 4, "trainer.episodes": 4}, out, resume=True, sweep=None)
    assert again.run_id == first.run_id and again.logged == 2
    again.write(rows_[:3])
    again.write(rows_[3:])
    client = MlflowClient(tracking_uri=store(tmp_path))
    assert sorted((m.step, m.value) for m in client.get_metric_history(first.run_id, "cost")) == \
        [(1, 2.0), (2, 3.0), (3, 4.0), (4, 5.0)]
    assert sorted((m.step, m.value) for m in client.get_metric_history(first.run_id, "validation_cost")) == \
        [(2, 1.0), (4, 2.0)]
    found = client.get_run(first.run_id)
    assert set(found.data.metrics) == {"cost", "validation_cost"}
    assert found.data.params == {"fleet": "4", "trainer.episodes": "2"} and found.data.tags["trainer.episodes"] == "4"
    assert client.get_experiment(found.info.experiment_id).name == "multirun/a" and found.info.status == "RUNNING"


def test_a_store_mlflow_will_not_open_is_one_line(tmp_path, monkeypatch):
    # MLflow's file store, deprecated: it opens only when asked for by MLFLOW_ALLOW_FILE_STORE.
    monkeypatch.delenv("MLFLOW_ALLOW_FILE_STORE", raising=False)
    monkeypatch.chdir(tmp_path)
    with pytest.raises(ConfigError, match=r"^logger.tracking_uri=./mlruns: The filesystem tracking backend .*"
                                          r"MLFLOW_ALLOW_FILE_STORE=true"):
        open_run(MLflow(tracking_uri="./mlruns"), {"fleet": 4}, tmp_path, resume=False, sweep=None)
