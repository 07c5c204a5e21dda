"""Training through `python -m heural.run policy=ppo`: train.csv, checkpoints, resume, bad checkpoints."""

import csv
import sys

import pytest
import torch

from heural.agent import checkpoint
from heural.agent.learned import Learned
from heural.agent.scalars import FOLDER, TAGS, Scalars
from heural.agent.train import COLUMNS, train
from heural.agent.training import TrainingJob, validate
from heural.build import build, validation_lists
from heural.config import checked
from heural.policies.base import TrainedOn
from heural.run import main, run

def make_net(cfg):
    return checked(cfg).policy.net(cfg.charging)


TINY = ("policy=ppo", "tasks=30", "fleet=4", "trainer.episodes=4", "trainer.num_steps=16",
        "trainer.num_envs=2", "trainer.validate_every=2", "trainer.validation_lists=1")


def rows(path) -> list[dict]:
    with path.open(newline="") as f:
        return list(csv.DictReader(f))


def test_training_writes_train_csv_checkpoints_and_evaluates_the_agent(compose_cfg, tmp_path):
    cfg = compose_cfg(*TINY)
    frame = run(cfg, tmp_path)
    log = rows(tmp_path / "train.csv")
    assert [int(r["episode"]) for r in log] == [1, 2, 3, 4]
    assert list(log[0]) == COLUMNS
    assert all(float(r["cost"]) * -1e3 == pytest.approx(float(r["return"])) for r in log)
    assert [r["validation_cost"] != "" for r in log] == [False, True, False, True]
    assert (tmp_path / "checkpoints" / "last.pt").is_file() and (tmp_path / "checkpoints" / "best.pt").is_file()
    assert set(frame["policy"]) == {"ppo", "ppo_sampled"}
    assert (frame["delivered"] == 30).all()
    assert (tmp_path / "episodes" / "ppo_gauss_0.mcap").is_file()


def scalars(folder) -> dict[str, list[tuple[int, float]]]:
    """(episode, value) of every scalar tag in the event files of `folder`, as `tensorboard --logdir` reads them."""
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    events = EventAccumulator(str(folder))
    events.Reload()
    return {tag: [(e.step, e.value) for e in events.Scalars(tag)] for tag in events.Tags()["scalars"]}


def test_logger_tensorboard_writes_train_csvs_columns_under_cleanrls_tags(compose_cfg, tmp_path):
    run(compose_cfg(*TINY, "logger=tensorboard"), tmp_path)
    # Resumed after rows past the checkpoint were written (a kill between the two): each episode once.
    Scalars(tmp_path / FOLDER, []).write([{**rows(tmp_path / "train.csv")[-1], "episode": 5, "return": 1.0}])
    run(compose_cfg(*TINY, "logger=tensorboard", "trainer.episodes=6", "resume=true"), tmp_path)
    found = scalars(tmp_path / FOLDER)
    assert set(found) == set(TAGS.values())
    assert {"charts/episodic_return", "losses/value_loss", "losses/policy_loss", "losses/entropy", "losses/approx_kl",
            "losses/clipfrac", "losses/explained_variance", "charts/SPS"} <= set(found)
    log = rows(tmp_path / "train.csv")
    for column, tag in TAGS.items():
        expected = [(int(r["episode"]), float(r[column])) for r in log if r[column] != ""]
        assert [(step, pytest.approx(value, rel=1e-6)) for step, value in found[tag]] == expected, tag
    assert [step for step, _ in found["heural/validation_cost"]] == [2, 4, 6]


def test_checkpoint_round_trip(compose_cfg, tmp_path):
    cfg = compose_cfg(*TINY)
    run(cfg, tmp_path)
    state = torch.load(tmp_path / "checkpoints" / "last.pt", weights_only=True)
    net = make_net(cfg)
    checkpoint.load(tmp_path / "checkpoints" / "last.pt", net)
    for key, value in net.state_dict().items():
        assert torch.equal(value, state["policy"][key])
    assert state["episodes"] == 4


def test_resume_continues_a_stopped_run(compose_cfg, tmp_path):
    run(compose_cfg(*TINY), tmp_path)
    first = rows(tmp_path / "train.csv")
    # A killed run may have written rows past its last checkpoint: resume keeps the checkpoint's.
    with (tmp_path / "train.csv").open("a", newline="") as f:
        f.write("99,99" + "," * (len(COLUMNS) - 2) + "\n")
    run(compose_cfg(*TINY, "trainer.episodes=6", "resume=true"), tmp_path)
    log = rows(tmp_path / "train.csv")
    assert [int(r["episode"]) for r in log] == [1, 2, 3, 4, 5, 6]
    assert log[:4] == first
    assert torch.load(tmp_path / "checkpoints" / "last.pt", weights_only=True)["episodes"] == 6


def test_a_checkpoint_runs_on_another_fleet_and_task_count_and_says_what_it_was_trained_on(compose_cfg, tmp_path):
    run(compose_cfg(*TINY), tmp_path / "train")
    best = tmp_path / "train" / "checkpoints" / "best.pt"
    variant = "trainer.episodes=4,trainer.num_envs=2,trainer.num_steps=16,trainer.validate_every=2,trainer.validation_lists=1"
    # Stored as a plain dict (what torch.load(weights_only=True) reads), loaded as TrainedOn.
    assert torch.load(best, weights_only=True)["trained_on"] == {
        "fleet": 4, "tasks": 30, "dataset": "gauss", "charging": True, "seed": 0, "variant": variant}
    assert checkpoint.load(best, make_net(compose_cfg(*TINY)))["trained_on"] == TrainedOn(
        fleet=4, tasks=30, dataset="gauss", charging=True, seed=0, variant=variant)
    # The paper's way to run fewer robots: 4 observation rows, the absent one with a huge wait.
    frame = run(compose_cfg(*TINY, "fleet=3", "tasks=45", f"policy.checkpoint={best}", "policy.max_robots=4",
                            "policy.absent=wait", "eval.baselines=[fifo]"), tmp_path / "eval")
    assert (frame["delivered"] == 45).all()
    agent, fifo = frame[frame["policy"] == "ppo"].iloc[0], frame[frame["policy"] == "fifo"].iloc[0]
    assert (agent["fleet"], agent["tasks"], agent["train_fleet"], agent["train_tasks"]) == (3, 45, 4, 30)
    assert (fifo["train_fleet"], fifo["train_tasks"]) == (3, 45)
    assert (agent["agent"], fifo["agent"]) == (variant, "")
    assert not (tmp_path / "eval" / "train.csv").exists()


@pytest.mark.parametrize("case", ["garbage", "other_network", "no_trained_on", "trained_on_lacks_the_variant"])
def test_a_bad_checkpoint_gives_one_line_and_exit_2(case, compose_cfg, tmp_path, monkeypatch, capsys):
    path = tmp_path / "agent.pt"
    fits = make_net(compose_cfg(*TINY)).state_dict()
    if case == "garbage":
        path.write_bytes(b"not a checkpoint")
    elif case == "other_network":
        checkpoint.save(path, {"policy": make_net(compose_cfg("charging=false", "policy=ppo")).state_dict(),
                               "trained_on": {"fleet": 4, "tasks": 30}})
    elif case == "trained_on_lacks_the_variant":
        checkpoint.save(path, {"policy": fits, "trained_on": {"fleet": 4, "tasks": 30, "dataset": "gauss",
                                                              "charging": True, "seed": 0}})
    else:
        checkpoint.save(path, {"policy": fits})
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(sys, "argv", ["heural.run", *TINY, f"policy.checkpoint={path}", "eval.lists=1",
                                      "eval.baselines=[]", "eval.test_seed=7357", f"hydra.run.dir={tmp_path / 'run'}"])
    with pytest.raises(SystemExit) as exit_:
        main()
    assert exit_.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"checkpoint {path}" in err[0]
    assert not (tmp_path / "run" / "eval.parquet").exists()


def test_a_short_seeded_training_lowers_the_validation_cost_below_the_untrained_agents(compose_cfg, tmp_path):
    cfg = compose_cfg("policy=ppo", "tasks=60", "trainer.episodes=30", "trainer.num_steps=64", "trainer.num_envs=2",
                      "trainer.validation_lists=2", "trainer.validate_every=5")
    built = build(cfg)
    setup, settings = built.setup, built.config
    torch.manual_seed(cfg.trainer.seed)  # the initial weights train() starts from
    lists = validation_lists(built)
    spec = settings.policy
    untrained = validate(Learned(spec.net(cfg.charging), spec, setup.fleet, greedy=True), setup, lists)
    job = TrainingJob(setup=setup, dataset=settings.dataset, validation=lists, out_dir=tmp_path,
                      trained_on=TrainedOn(4, 60, "gauss", True, 0, "test"), config={})
    path = train(job, spec, settings.trainer)
    best = checkpoint.load(path, make_net(cfg))["best"]
    validations = [float(r["validation_cost"]) for r in rows(tmp_path / "train.csv") if r["validation_cost"]]
    assert len(validations) == 6
    # Seeded, so these are the same figures on every run (untrained 8.19, best 7.48 here);
    # every validation after 5 episodes already beats the untrained agent.
    assert max(validations) < untrained
    assert best == min(validations) < 0.95 * untrained
