"""Training PairNet through `python -m heural.run policy=pairnet trainer=dagger`: train.csv, checkpoints,
determinism whatever the number of workers, exact resume, evaluation of a checkpoint, bad config."""

import csv
import logging
import re
import sys

import pytest
import torch
from hydra import compose, initialize_config_dir

from heural.agent import checkpoint, dagger
from heural.agent.learned import Learned, load_agent
from heural.agent.settings import AgentSpec, DaggerConfig, PairSpec, Trainer
from heural.agent.training import TrainingJob, validate
from heural.build import build, validation_lists
from heural.config import CONF_DIR, checked
from heural.errors import ConfigError
from heural.policies.base import TrainedOn
from heural.policies.rollout import Rollout
from heural.policies.rollout_tree import RolloutTree
from heural.run import main, run
from heural.sim.episode.warehouse import Warehouse

TINY = ("policy=pairnet", "trainer=dagger", "trainer.episodes=3", "trainer.teacher_episodes=1",
        "trainer.episodes_per_iteration=1", "trainer.validation_lists=1", "trainer.teacher.horizon=4",
        "trainer.epochs=5", "trainer.workers=1")
# TINY's training settings beside the shipped ones: its checkpoints' variant.
VARIANT = ("trainer.episodes=3,trainer.episodes_per_iteration=1,trainer.epochs=5,trainer.teacher.horizon=4,"
           "trainer.teacher_episodes=1,trainer.validation_lists=1")
# What differs from run to run of the same config: the clock.
CLOCKS = ("label_cpu_s", "wall_s", "cpu_s")


def rows(path) -> list[dict]:
    with path.open(newline="") as f:
        return list(csv.DictReader(f))


def timeless(path) -> list[dict]:
    return [{k: v for k, v in r.items() if k not in CLOCKS} for r in rows(path)]


def weights(path) -> dict:
    return torch.load(path, weights_only=True)["policy"]


def same_weights(a: dict, b: dict) -> bool:
    return a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)


def test_the_rounds_are_the_teachers_then_the_students():
    cfg = DaggerConfig(episodes=30, teacher_episodes=8, episodes_per_iteration=10)
    assert cfg.iterations() == [range(0, 8), range(8, 18), range(18, 28), range(28, 30)]
    assert DaggerConfig(episodes=8, teacher_episodes=8).iterations() == [range(0, 8)]


# The progress line of one labelled list: lists done, elapsed<remaining, the round and the list's figures.
LISTED = re.compile(r"training: (\d)/3 episodes \[\d\d:\d\d<\d\d:\d\d, +[\d.]+(?:s/episode|episode/s)\], "
                    r"round (\d)/3 \((teacher|student)\), labels (\d+), cost ([\d.]+)")


def test_training_writes_train_csv_checkpoints_and_evaluates_the_agent(compose_cfg, tmp_path, caplog):
    caplog.set_level(logging.INFO)
    frame = run(compose_cfg(*TINY), tmp_path)
    log = rows(tmp_path / "train.csv")
    # The log counts the lists labelled, with an ETA, and sums up each round: the figures of train.csv.
    messages = [r.getMessage() for r in caplog.records if r.name.startswith("heural.agent")]
    listed = [m.groups() for m in map(LISTED.fullmatch, messages) if m]
    assert listed == [(r["episode"], str(int(r["iteration"]) + 1), r["player"], r["labels"], f"{float(r['cost']):.2f}")
                      for r in log]
    rounds = [m for m in messages if m.startswith("round ")]
    assert [m.partition(":")[0] for m in rounds] == [
        "round 1/3 (teacher, lists 1)", "round 2/3 (student, lists 2)", "round 3/3 (student, lists 3)"]
    assert all(f"validation {float(r['validation_cost']):.2f}" in m for r, m in zip(log, rounds))
    assert list(log[0]) == dagger.COLUMNS
    assert [(r["episode"], r["iteration"], r["player"]) for r in log] == [
        ("1", "0", "teacher"), ("2", "1", "student"), ("3", "2", "student")]
    assert all(r["validation_cost"] != "" and int(r["labels"]) > 0 for r in log)
    assert (tmp_path / "checkpoints" / "last.pt").is_file() and (tmp_path / "checkpoints" / "best.pt").is_file()
    assert sorted(p.name for p in (tmp_path / "checkpoints" / "labels").iterdir()) == [
        "episode_00000.pt", "episode_00001.pt", "episode_00002.pt"]
    assert set(frame["policy"]) == {"pairnet", "pairnet_sampled"}
    assert (frame["delivered"] == 40).all()
    assert (frame["agent"] == VARIANT).all()
    best = torch.load(tmp_path / "checkpoints" / "best.pt", weights_only=True)
    assert best["trained_on"]["fleet"] == 4 and best["best"] == min(float(r["validation_cost"]) for r in log)


def test_the_same_seed_gives_the_same_agent_with_one_worker_or_two(compose_cfg, tmp_path):
    run(compose_cfg(*TINY), tmp_path / "one")
    run(compose_cfg(*TINY, "trainer.workers=2"), tmp_path / "two")
    # The workers got their labeller from the pool's initializer: this process never held one.
    assert dagger._worker is None
    assert timeless(tmp_path / "one" / "train.csv") == timeless(tmp_path / "two" / "train.csv")
    assert same_weights(weights(tmp_path / "one" / "checkpoints" / "last.pt"),
                        weights(tmp_path / "two" / "checkpoints" / "last.pt"))
    run(compose_cfg(*TINY, "seed=1"), tmp_path / "other")
    assert not same_weights(weights(tmp_path / "one" / "checkpoints" / "last.pt"),
                            weights(tmp_path / "other" / "checkpoints" / "last.pt"))


def test_a_task_shown_its_two_soonest_robots_is_labelled_and_evaluated_so(compose_cfg, tmp_path):
    frame = run(compose_cfg(*TINY, "policy.robots_per_task=2"), tmp_path)
    for name in ("episode_00000.pt", "episode_00002.pt"):
        pairs = torch.load(tmp_path / "checkpoints" / "labels" / name, weights_only=True)["pairs"]
        assert pairs.shape[1:] == (5, 2, 13) and (pairs[..., 0, 5] == 1).all()
    assert (frame["delivered"] == 40).all() and (frame["agent"] == f"policy.robots_per_task=2,{VARIANT}").all()


def test_a_resumed_run_goes_on_as_if_it_had_never_stopped(compose_cfg, tmp_path):
    run(compose_cfg(*TINY), tmp_path / "straight")
    short = (*TINY, "trainer.episodes=2")
    run(compose_cfg(*short), tmp_path / "resumed")
    # Killed while labelling the third episode: its label file is not there yet.
    with pytest.raises(ConfigError, match="seed: 0 then, 1 now"):
        run(compose_cfg(*TINY, "resume=true", "seed=1"), tmp_path / "resumed")
    run(compose_cfg(*TINY, "resume=true"), tmp_path / "resumed")
    assert timeless(tmp_path / "straight" / "train.csv") == timeless(tmp_path / "resumed" / "train.csv")
    for name in ("last.pt", "best.pt"):
        assert same_weights(weights(tmp_path / "straight" / "checkpoints" / name),
                            weights(tmp_path / "resumed" / "checkpoints" / name))


def composed(*overrides: str):
    """The config as the command line composes it, without the suite's small defaults."""
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
        return compose("config", overrides=list(overrides))


def test_agent_pairnet_picks_the_policy_and_its_trainer_beside_an_experiment():
    settings = checked(composed("experiment=table1_gauss", "agent=pairnet"))
    assert isinstance(settings.policy, PairSpec) and isinstance(settings.trainer, DaggerConfig)
    assert (settings.fleet, settings.tasks, settings.trainer.episodes) == (10, 505, 56)
    paper = checked(composed("experiment=table1_gauss"))
    assert isinstance(paper.policy, AgentSpec) and isinstance(paper.trainer, Trainer)


def test_a_checkpoint_is_evaluated_on_another_fleet_and_task_count(compose_cfg, tmp_path):
    run(compose_cfg(*TINY), tmp_path / "train")
    best = tmp_path / "train" / "checkpoints" / "best.pt"
    frame = run(compose_cfg("policy=pairnet", "trainer=dagger", "trainer.episodes=0", "fleet=6", "tasks=50",
                            f"policy.checkpoint={best}", "eval.baselines=[fifo]"), tmp_path / "eval")
    assert (frame["delivered"] == 50).all()
    agent = frame[frame["policy"] == "pairnet"].iloc[0]
    assert (agent["fleet"], agent["tasks"], agent["train_fleet"], agent["train_tasks"]) == (6, 50, 4, 40)
    assert not (tmp_path / "eval" / "train.csv").exists()
    # The same decisions as the agent loaded by hand.
    cfg = compose_cfg("policy=pairnet", f"policy.checkpoint={best}")
    built = build(cfg)
    loaded = load_agent(built.setup, built.config.policy, best)
    assert isinstance(loaded, Learned) and loaded.trained_on == TrainedOn(
        fleet=4, tasks=40, dataset="gauss", charging=True, seed=0, variant=VARIANT)


def test_a_short_training_lowers_the_validation_cost_below_the_untrained_agents(compose_cfg, tmp_path):
    cfg = compose_cfg(*TINY, "trainer.episodes=4", "trainer.teacher_episodes=2", "trainer.validation_lists=2",
                      "trainer.epochs=20", "trainer.teacher.horizon=10")
    built = build(cfg)
    setup, settings = built.setup, built.config
    lists = validation_lists(built)
    spec = settings.policy
    torch.manual_seed(cfg.trainer.seed)  # the initial weights dagger.train starts from
    untrained = validate(Learned(spec.net(cfg.charging), spec, setup.fleet, greedy=True), setup, lists)
    job = TrainingJob(setup=setup, dataset=settings.dataset, validation=lists, out_dir=tmp_path,
                      trained_on=TrainedOn(4, 40, "gauss", True, 0, "test"), config={})
    path = dagger.train(job, spec, settings.trainer)
    best = checkpoint.load(path, spec.net(cfg.charging))["best"]
    # Seeded, so these are the same figures on every run (untrained 4.33, best 3.62 here).
    assert best < 0.95 * untrained


def test_pairnet_with_ppos_trainer_gives_one_line_and_exit_2(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(sys, "argv", ["heural.run", "policy=pairnet", "tasks=40", "fleet=4",
                                      f"hydra.run.dir={tmp_path / 'run'}"])
    with pytest.raises(SystemExit) as exit_:
        main()
    assert exit_.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "policy=pairnet trains with trainer=dagger" in err[0], err


@pytest.mark.parametrize("override, says", [
    ("trainer.label_share=0", "trainer.label_share=0"),
    ("trainer.episodes=0", "trainer.episodes=0 evaluates a trained agent"),
    ("trainer.teacher.horizon=-1", "policy.horizon=-1"),
    ("trainer.teacher_episodes=5", "trainer.episodes=3: allowed 0, or at least trainer.teacher_episodes=5"),
    ("policy.hidden=0", "policy.hidden=0"),
    ("policy.robots_per_task=-1", "policy.robots_per_task=-1: allowed an integer >= 0"),
    ("trainer.teacher_width=-1", "trainer.teacher_width=-1"),
    ("trainer.teacher.information=la_only trainer.teacher_width=2",
     "trainer.teacher_width=2 deepens the rollout's exact forks"),
])
def test_a_bad_setting_gives_one_line_and_exit_2(override, says, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(sys, "argv", ["heural.run", *TINY, "tasks=40", "fleet=4", *override.split(),
                                      f"hydra.run.dir={tmp_path / 'run'}"])
    with pytest.raises(SystemExit) as exit_:
        main()
    assert exit_.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and says in err[0], err


def test_the_tree_teacher_scores_no_slot_above_the_rollout(compose_cfg):
    """trainer.teacher_width: the teacher is rollout_tree over that many slots, whose scores are the
    rollout's or, where it searched deeper, no higher."""
    built = build(compose_cfg(*TINY, "tasks=40", "fleet=4", "trainer.teacher_width=2"))
    setup, trainer = built.setup, built.config.trainer
    tree = dagger.make_teacher(setup, built.config.dataset, trainer.teacher, None, trainer.teacher_width)
    plain = dagger.make_teacher(setup, built.config.dataset, trainer.teacher)
    assert isinstance(tree, RolloutTree) and tree.width == 2 and isinstance(plain, Rollout)
    wh = Warehouse(setup)
    wh.reset(validation_lists(built)[0])
    compared = 0
    while wh.next_decision():
        view = wh.view()
        if view.la_size > 2:
            deeper, first = tree.scores(view), plain.scores(view)
            assert (deeper <= first + 1e-9).all()
            compared += 1
        wh.decide(0, view)
    assert compared > 5
