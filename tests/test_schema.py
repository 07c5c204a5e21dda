"""The config schema (heural/schema.py): each node is its dataclass, with one default per key, and each bad key or value is one line.

Types and keys are OmegaConf's to check as the config is composed; ranges are the dataclasses'
own (`__post_init__`), run by heural.config.checked. The command line's side of the same
refusals is in tests/test_cli.py (REFUSED) and tests/test_run.py (BAD_INPUTS).
"""

import pytest
from omegaconf import OmegaConf

from heural.agent.settings import AgentSpec, Budget, TensorBoard, Trainer
from heural.config import checked, compose
from heural.errors import ConfigError
from heural.rl.config import PPOConfig
from heural.schema import EvalConfig, Rules, RunConfig
from heural.sim.battery import Battery
from heural.sim.params import SimParams
from heural.sim.reward import RewardParams
from heural.planning.settings import Pibt
from heural.policies.settings import AgingRule, RolloutConfig, Rule
from heural.sim.settings import LayoutConfig, UniformDataset


def test_the_default_config_is_the_dataclasses_defaults():
    cfg = compose(["seed=3"])
    run = checked(cfg)
    assert isinstance(run, RunConfig)
    assert (run.fleet, run.la, run.charging, run.tasks, run.seed, run.resume) == (10, 5, True, 505, 3, False)
    assert (run.la, run.charging, run.sim) == (SimParams.la, SimParams.charging, Rules())
    assert (run.reward, run.battery, run.eval, run.policy) == (RewardParams(), Battery(), EvalConfig(), AgentSpec())
    # PPO's seed is the run's.
    assert run.trainer == Trainer(seed=3)
    assert run.logger is None
    for key, kind in {"reward": RewardParams, "sim": Rules, "battery": Battery, "trainer": Trainer,
                      "policy": AgentSpec, "eval": EvalConfig}.items():
        assert OmegaConf.get_type(cfg[key]) is kind, key


def test_the_trainer_group_is_ppos_hyperparameters_and_the_budget_side_by_side():
    trainer = Trainer()
    assert isinstance(trainer, PPOConfig) and isinstance(trainer, Budget)
    assert (trainer.episodes, trainer.validation_lists, trainer.validate_every, trainer.reward) == (300, 5, 10, "paper")
    assert (trainer.gamma, trainer.lr, trainer.ent_coef, trainer.vf_coef, trainer.minibatch_size) == (
        0.99, 3e-4, 0.001, 0.0002, 32)


def test_every_option_comes_back_as_its_dataclass():
    run = checked(compose(["policy=bruteforce_aging", "logger=tensorboard", "planner=pibt", "dataset=uniform"]))
    assert run.policy == AgingRule(lead=10)
    assert run.logger == TensorBoard()
    assert run.planner == Pibt()
    assert run.dataset == UniformDataset(name="uniform", low=0, high=1200)
    assert run.layout == LayoutConfig(name="open64", map="open64.map", docks=[
        [0, 16], [0, 47], [63, 16], [63, 47], [16, 0], [47, 0], [16, 63], [47, 63]])
    assert checked(compose(["policy=rollout_la_only"])).policy == RolloutConfig(horizon=5, information="la_only",
                                                                                  samples=4)
    assert checked(compose(["policy=fifo"])).policy == Rule("fifo")


def test_experiments_set_typed_keys():
    run = checked(compose(["experiment=table4_fleet15", "policy.checkpoint=agent.pt"]))
    assert (run.fleet, run.policy.max_robots, run.policy.absent, run.trainer.episodes) == (15, 20, "wait", 0)
    assert checked(compose(["experiment=quickstart"])).trainer.episodes == 40


# One bad value per node, as each dataclass reports it: (override, the one line).
OUT_OF_RANGE = [
    ("la=0", "la=0: allowed an integer >= 1"),
    # trainer.seed is ${seed}, and nodes are checked before the run's own keys.
    ("seed=-1", "trainer.seed=-1: allowed an integer >= 0"),
    ("reward.alpha=-1", "reward.alpha=-1: allowed a number >= 0"),
    ("sim.service_steps=-1", "sim.service_steps=-1: allowed an integer >= 0"),
    ("sim.outstanding_per_robot=0", "sim.outstanding_per_robot=0: allowed an integer >= 1"),
    ("battery.charge_to=101", "battery.charge_to=101: allowed a number in (0, 100]"),
    ("battery.threshold=100", "battery.threshold=100: allowed a number in [0, charge_to=100)"),
    ("battery.discharge_per_move=inf", "battery.discharge_per_move=inf: allowed a number in (0, 100]"),
    ("eval.lists=0", "eval.lists=0: allowed an integer >= 1"),
    ("eval.record=-1", "eval.record=-1: allowed an integer >= 0"),
    ("eval.max_record_mb=0", "eval.max_record_mb=0: allowed an integer >= 1"),
    ("policy.hidden=0", "policy.hidden=0: allowed an integer >= 1"),
    ("policy.time_scale=0", "policy.time_scale=0: allowed a number > 0"),
    ("policy.max_robots=0", "policy.max_robots=0: allowed an integer >= 1"),
    ("policy.absent=nope", "policy.absent='nope' is unknown; allowed mask, wait"),
    ("trainer.gamma=0", "trainer.gamma=0: allowed a number in (0, 1]"),
    ("trainer.target_kl=0", "trainer.target_kl=0: allowed a number > 0"),
    ("trainer.validation_lists=0", "trainer.validation_lists=0: allowed an integer >= 1"),
    ("eval.baselines=[fifo,nope]", "policy='nope' is unknown; allowed"),
]


@pytest.mark.parametrize("override, line", OUT_OF_RANGE, ids=[case[0] for case in OUT_OF_RANGE])
def test_a_value_out_of_range_is_refused_by_its_dataclass(override, line):
    cfg = compose([override])
    with pytest.raises(ConfigError) as error:
        checked(cfg)
    assert str(error.value).startswith(line)


# Keys and types, refused by OmegaConf as the config is composed, in the same words.
WRONG = [
    ("la=x", "la='x': allowed an integer >= 1"),
    ("reward.t_threshold=1.5", "reward.t_threshold=1.5: allowed an integer >= 0"),
    ("trainer.update_epochs=2.5", "trainer.update_epochs=2.5: allowed an integer >= 1"),
    ("trainer.anneal_lr=sometimes", "trainer.anneal_lr='sometimes': allowed true or false"),
    ("battery.charge_factor=fast", "battery.charge_factor='fast': allowed a number > 0"),
    ("eval.test_sets=3", "eval.test_sets=3: allowed a mapping"),
    ("policy.hiden=3", "policy.hiden: policy has no key 'hiden'; it has name, checkpoint, max_robots"),
    ("sim.service=3", "sim.service: sim has no key 'service'; it has outstanding_per_robot, service_steps"),
]


@pytest.mark.parametrize("override, line", WRONG, ids=[case[0] for case in WRONG])
def test_a_wrong_key_or_type_is_refused_while_composing(override, line):
    with pytest.raises(ConfigError) as error:
        compose([override])
    assert str(error.value).startswith(line)


def test_keys_added_or_taken_away_are_refused():
    with pytest.raises(ConfigError, match=r"^battery\.extra: battery has no key 'extra'; it has discharge_per_move"):
        checked(compose(["+battery.extra=1"]))
    cfg = compose([])
    del cfg.reward.alpha
    with pytest.raises(ConfigError, match=r"^reward\.alpha was deleted; the run needs every key of its schema"):
        checked(cfg)
