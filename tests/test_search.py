"""Hyperparameter search (`python -m heural.run -m hparams_search=ppo`): heural's Optuna sweeper, as a user runs it.

The searches are tiny (20 tasks, 4 robots, 2 training episodes, one validation list, the
development stream); what is checked is the search's contract: each trial's value is its
job's best validation cost, no trial plays a test list, a killed search resumes to exactly
n_trials counted trials, on the basic launcher and on joblib, and a bad space, setting or
study file is one line and exit code 2.
"""

import csv
import json
import os
import signal
import subprocess
import sys
import time

import optuna
import pytest
import torch
import yaml
from hydra.types import RunMode
from omegaconf import OmegaConf

import heural.evaluate
from heural.cli import check_command_line, compose_run
from heural.errors import ConfigError
from heural.run import EXIT_BAD_INPUT
from heural.sweep import SweepReport, best_validation_cost, search_trial, write_status
from hydra_plugins.heural_optuna._search import INTERRUPTED, SEARCH, STUDY_FILE, sampler_for
from tests.commandline import assert_one_line, main_in_process, subprocess_env

TINY = ["hparams_search=ppo", "tasks=20", "fleet=4", "trainer.episodes=2", "trainer.num_steps=16",
        "trainer.validation_lists=1", "eval=development"]
# The space of conf/hparams_search/ppo.yaml, as trials.csv names its columns.
PPO_KEYS = ["trainer.lr", "trainer.ent_coef", "trainer.vf_coef", "trainer.clip_coef", "trainer.update_epochs",
            "trainer.num_steps", "trainer.gamma", "trainer.reward_scale", "trainer.reward"]
PAIRNET_KEYS = ["trainer.lr", "trainer.epochs", "trainer.temperature", "trainer.label_share",
                "trainer.expert_iteration", "trainer.teacher.base", "trainer.teacher.horizon",
                "trainer.teacher.information", "trainer.teacher_width"]


@pytest.mark.parametrize("option, policy, trainer, keys, episodes", [
    ("ppo", "ppo", "Trainer", PPO_KEYS, 300), ("pairnet", "pairnet", "DaggerConfig", PAIRNET_KEYS, 56)])
def test_each_learners_search_passes_the_check_at_every_end_of_its_space(option, policy, trainer, keys, episodes,
                                                                         tmp_path):
    # Every end of every interval and every choice composed and checked as a job's value would be.
    check_command_line([f"hparams_search={option}", f"hydra.sweep.dir={tmp_path}"])
    cfg = compose_run([f"hparams_search={option}", "seed=7"])
    sweeper = cfg.hydra.sweeper
    assert sweeper._target_ == "hydra_plugins.heural_optuna.optuna_sweeper.OptunaSweeper"
    assert list(sweeper.params) == keys and sweeper.n_trials == 40 and sweeper.direction == "minimize"
    assert sweeper.sampler._target_ == "optuna.samplers.TPESampler" and sweeper.sampler.seed == 7
    assert cfg.hydra.mode == RunMode.MULTIRUN and cfg.policy.name == policy and cfg.trainer.episodes == episodes
    assert OmegaConf.get_type(cfg.trainer).__name__ == trainer


def search(sweep_dir, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "heural.run", "-m", *TINY, *args, f"hydra.sweep.dir={sweep_dir}"],
                          capture_output=True, text=True, timeout=900, cwd=sweep_dir.parent, env=subprocess_env())


def study_of(sweep_dir) -> optuna.Study:
    return optuna.load_study(study_name="search", storage=f"sqlite:///{sweep_dir / STUDY_FILE}")


def trials_csv(sweep_dir) -> list[dict]:
    with open(sweep_dir / "trials.csv", newline="") as f:
        return list(csv.DictReader(f))


def test_a_two_trial_search_returns_each_trials_best_validation_cost_and_plays_no_test_list(tmp_path, monkeypatch,
                                                                                             capsys):
    def no_test_list(*args, **kwargs):
        raise AssertionError("a trial drew or played a test list")

    monkeypatch.setattr(heural.evaluate, "eval_sets", no_test_list)
    monkeypatch.setattr(heural.evaluate, "evaluate", no_test_list)
    sweep_dir = tmp_path / "search"
    code, err = main_in_process(["-m", *TINY, "hydra.sweeper.n_trials=2", "trainer.num_steps=choice(16, 32)",
                                 f"hydra.sweep.dir={sweep_dir}"], monkeypatch, capsys)
    assert code in (0, None), err
    trials = study_of(sweep_dir).trials
    assert [t.state for t in trials] == [optuna.trial.TrialState.COMPLETE] * 2
    for trial in trials:
        job = sweep_dir / str(trial.number)
        best = torch.load(job / "checkpoints" / "best.pt", weights_only=False)["best"]
        with open(job / "train.csv", newline="") as f:
            validated = [float(row["validation_cost"]) for row in csv.DictReader(f) if row["validation_cost"]]
        assert trial.value == best == min(validated) == best_validation_cost(job / "train.csv")
        assert json.loads((job / "job.json").read_text())["status"] == "ok"
        assert not (job / "eval.parquet").exists() and not (job / "episodes").exists()
        # The searched keys reached the job: its composed config has the values the trial drew.
        composed = yaml.safe_load((job / ".hydra" / "config.yaml").read_text())["trainer"]
        assert composed["lr"] == trial.params["trainer.lr"]
        assert str(composed["num_steps"]) == trial.params["trainer.num_steps"] in ("16", "32")
    rows = trials_csv(sweep_dir)
    assert list(rows[0]) == ["number", "state", "value", "seconds", *PPO_KEYS, "error"]
    assert [(r["number"], r["state"], float(r["value"])) for r in rows] == [(str(t.number), "COMPLETE", t.value)
                                                                            for t in trials]
    best = min(trials, key=lambda t: t.value)
    summary = yaml.safe_load((sweep_dir / "best.yaml").read_text())
    assert summary["best_trial"] == best.number and summary["best_value"] == best.value
    assert summary["best_params"]["trainer.num_steps"] == int(best.params["trainer.num_steps"])
    assert f"trainer.lr={best.params['trainer.lr']!r}" in summary["overrides"].split()


@pytest.fixture(scope="module")
def killed_and_resumed(tmp_path_factory):
    """A search of 2 trials in one batch, on the basic launcher (one job after the other), killed while its
    trial 1 runs, then rerun on joblib with 3: (sweep dir, the trials as the kill left them, the rerun)."""
    sweep_dir = tmp_path_factory.mktemp("killed") / "search"
    sweep_dir.mkdir()
    started = subprocess.Popen([sys.executable, "-m", "heural.run", "-m", *TINY, "hydra.sweeper.n_trials=2",
                                "hydra.sweeper.n_jobs=2", f"hydra.sweep.dir={sweep_dir}"],
                               cwd=sweep_dir.parent, env=subprocess_env(), stdout=subprocess.DEVNULL,
                               stderr=subprocess.DEVNULL, start_new_session=True)
    deadline = time.monotonic() + 600
    # Hydra writes overrides.yaml after hydra.yaml (the job's number), as trial 1 starts.
    while not (sweep_dir / "1" / ".hydra" / "overrides.yaml").is_file() and started.poll() is None:
        assert time.monotonic() < deadline, "trial 1 never started"
        time.sleep(0.05)
    os.killpg(started.pid, signal.SIGKILL)
    started.wait()
    killed = study_of(sweep_dir).trials
    # The batch is told once it has run: trial 0's job had ended, and only its job.json says how.
    assert [t.state.name for t in killed] == ["RUNNING", "RUNNING"]
    assert json.loads((sweep_dir / "0" / "job.json").read_text())["status"] == "ok"
    resumed = search(sweep_dir, "hydra/launcher=joblib", "hydra.sweeper.n_trials=3", "hydra.sweeper.n_jobs=2")
    return sweep_dir, killed, resumed


def test_a_killed_search_resumes_with_its_trials_and_ends_with_exactly_n_trials(killed_and_resumed):
    sweep_dir, killed, resumed = killed_and_resumed
    assert resumed.returncode == 0, resumed.stderr
    study = study_of(sweep_dir)
    # Trial 0 told from its job.json, trial 1 (killed) failed and not counted, trials 2 and 3 one joblib batch.
    assert [t.state.name for t in study.trials] == ["COMPLETE", "FAIL", "COMPLETE", "COMPLETE"]
    assert study.trials[0].params == killed[0].params
    # Resumed with its seed as it started, the sampler would have drawn trial 0's parameters again.
    assert study.trials[2].params != study.trials[0].params
    assert study.user_attrs[INTERRUPTED] == [1]
    assert json.loads((sweep_dir / "1" / "job.json").read_text())["status"] == "interrupted"
    for number in (0, 2, 3):
        assert study.trials[number].value == best_validation_cost(sweep_dir / str(number) / "train.csv")
    rows = trials_csv(sweep_dir)
    assert [(r["state"], r["error"]) for r in rows] == [("COMPLETE", ""), ("FAIL", "interrupted: killed while running"),
                                                        ("COMPLETE", ""), ("COMPLETE", "")]
    assert yaml.safe_load((sweep_dir / "best.yaml").read_text())["counted"] == 3
    assert f"sweep {sweep_dir}: 3 of 3 jobs finished (1 interrupted and replaced)" in resumed.stdout
    # Once done, the same command runs no trial.
    again = search(sweep_dir, "hydra.sweeper.n_trials=3")
    assert again.returncode == 0, again.stderr
    assert len(study_of(sweep_dir).trials) == 4


@pytest.mark.parametrize("change, fragment", [
    (["trainer.lr=tag(log, interval(1e-3, 1e-2))"],
     "holds a study of another search (trainer.lr: tag(log,interval(1e-05,0.003)) there, "
     "tag(log,interval(0.001,0.01)) here)"),
    (["trainer.episodes=3"], "holds a study of another search (trainer.episodes=2 there only; "
                             "trainer.episodes=3 here only)"),
    (["hydra.sweeper.direction=maximize"], "holds a study of another search (direction minimize there, maximize here)"),
])
def test_a_study_of_another_search_is_refused_in_one_line(killed_and_resumed, change, fragment):
    sweep_dir = killed_and_resumed[0]
    refused = search(sweep_dir, "hydra.sweeper.n_trials=5", *change)
    assert refused.returncode == EXIT_BAD_INPUT
    assert_one_line(refused.stderr, f"error: {sweep_dir / STUDY_FILE}: {fragment}; rerun the search's own command")
    assert len(study_of(sweep_dir).trials) == 4


def test_a_study_file_heural_did_not_make_is_refused_in_one_line(tmp_path, monkeypatch, capsys):
    sweep_dir = tmp_path / "search"
    sweep_dir.mkdir()
    optuna.create_study(study_name="search", storage=f"sqlite:///{sweep_dir / STUDY_FILE}")
    # Without -m: the search's config sets hydra.mode to MULTIRUN.
    code, err = main_in_process([*TINY, f"hydra.sweep.dir={sweep_dir}"], monkeypatch, capsys)
    assert code == EXIT_BAD_INPUT
    assert_one_line(err, f"error: {sweep_dir / STUDY_FILE}: holds a study heural did not make")
    assert SEARCH not in study_of(sweep_dir).user_attrs and not study_of(sweep_dir).trials


@pytest.mark.parametrize("override, fragment", [
    ("trainer.lr=interval(0.01,0.001)", "trainer.lr=interval(0.01,0.001): the interval's start must be below its end, "
                                        "got 0.01 and 0.001"),
    ("trainer.lr=tag(log, interval(0, 0.1))", "a log interval needs a start > 0, got 0.0"),
    ("trainer.lr=tag(uniform, interval(0.001, 0.1))", "the one tag a search reads is tag(log, interval(a,b))"),
    ("trainer.reward=choice(paper, paper)", "a value is given twice"),
    # An end of an interval is checked as a job's value: gamma may not exceed 1.
    ("trainer.gamma=interval(0.9, 1.5)", "trainer.gamma=1.5: allowed a number in (0, 1]"),
    ("trainer.update_epochs=int(interval(0, 4))", "trainer.update_epochs=0: allowed an integer >= 1"),
    ("trainer.reward=choice(paper, shaped)", "trainer.reward='shaped' is unknown; allowed paper, accrued_waiting"),
    ("hydra.sweeper.n_trials=0", "hydra.sweeper.n_trials=0: allowed an integer >= 1"),
    ("hydra.sweeper.direction=lowest", "hydra.sweeper.direction='lowest' is unknown; allowed minimize, maximize"),
    ("hydra.sweeper.params=null", "the search searches no key: every trial would be the same run"),
])
def test_a_bad_search_space_value_is_refused_in_one_line(override, fragment, tmp_path, monkeypatch, capsys):
    code, err = main_in_process(["-m", *TINY, override, f"hydra.sweep.dir={tmp_path / 'search'}"], monkeypatch, capsys)
    assert code == EXIT_BAD_INPUT
    assert_one_line(err, fragment)
    assert not (tmp_path / "search").exists()


@pytest.mark.parametrize("override", ["trainer.lr=interval(0.0001,0.001)", "trainer.lr=tag(log, interval(1e-4, 1e-3))"])
def test_the_basic_sweeper_still_refuses_an_interval(override, tmp_path, monkeypatch, capsys):
    code, err = main_in_process(["-m", "policy=ppo", override, f"hydra.sweep.dir={tmp_path}"], monkeypatch, capsys)
    assert code == EXIT_BAD_INPUT
    assert_one_line(err, f"{override}: the basic sweeper runs a list of jobs and cannot enumerate interval(...)")


def test_a_search_trial_refuses_a_policy_it_cannot_train(compose_cfg, tmp_path):
    with pytest.raises(ConfigError, match=r"^policy=fifo trains nothing: a search tunes a learned policy"):
        search_trial(compose_cfg("policy=fifo"), tmp_path)


def test_an_interrupted_job_is_listed_and_fails_no_sweep(tmp_path, capsys):
    for name in ("0", "1", "2"):
        (tmp_path / name / ".hydra").mkdir(parents=True)
    write_status(tmp_path / "0", "ok", 3.0)
    write_status(tmp_path / "1", "interrupted", 0.0, "killed while running; a later trial replaces it")
    write_status(tmp_path / "2", "ok", 2.0)
    SweepReport().on_multirun_end(OmegaConf.create({"hydra": {"sweep": {"dir": str(tmp_path)}}}))
    out = capsys.readouterr().out
    assert f"sweep {tmp_path}: 2 of 2 jobs finished (1 interrupted and replaced)" in out
    assert "  1: interrupted in 0.0 s: killed while running; a later trial replaces it" in out


def test_a_resumed_studys_sampler_is_seeded_by_the_trials_it_holds():
    conf = OmegaConf.create({"_target_": "optuna.samplers.RandomSampler", "seed": 7})
    distribution = {"x": optuna.distributions.FloatDistribution(0.0, 1.0)}

    def first_draw(held):
        study = optuna.create_study(sampler=sampler_for(conf, held))
        return study.ask(distribution).params["x"]

    fresh = optuna.create_study(sampler=optuna.samplers.RandomSampler(seed=7)).ask(distribution).params["x"]
    assert first_draw(0) == fresh
    assert first_draw(3) == first_draw(3) != fresh
    assert len({first_draw(held) for held in range(5)}) == 5
    unseeded = OmegaConf.create({"_target_": "optuna.samplers.RandomSampler", "seed": None})
    assert isinstance(sampler_for(unseeded, 3), optuna.samplers.RandomSampler)
