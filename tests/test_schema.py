"""The config schema (heural/schema.py): each node is its dataclass, with one default per key, and each bad key or value is one line.

Types and keys are OmegaConf's to check as the config is composed; ranges are the dataclasses'
own (`__post_init__`), run by heural.config.checked. The command line's side of the same
refusals is in tests/test_cli.py (REFUSED) and tests/test_run.py (BAD_INPUTS).
"""

import dataclasses
import inspect
import subprocess
import sys

import pytest
from omegaconf import OmegaConf

from heural.agent.settings import AgentSpec, Budget, DaggerConfig, TensorBoard, Trainer
from heural.compose import compose
from heural.config import CONF_DIR, checked
from heural.errors import ConfigError
from heural.rl.config import PPOConfig
from heural.schema import EvalConfig, Rules, RunConfig
from heural.sim.rules.battery import Battery
from heural.sim.rules.params import SimParams
from heural.sim.rules.reward import RewardParams
from heural.planning.planner import Planner
from heural.planning.settings import AStar, Pibt
from heural.policies.baselines import BruteforceAging
from heural.policies.rollout import Rollout
from heural.policies.settings import AgingRule, RolloutConfig, Rule, Teacher, TreeConfig
from heural.sim.world.settings import GaussDataset, GaussModerateDataset, LayoutConfig, UniformDataset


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


def test_each_option_without_values_of_its_own_is_its_dataclass_defaults_and_no_yaml():
    assert checked(compose([])).planner == AStar()
    assert checked(compose(["planner=pibt"])).planner == Pibt()
    for name in ("fifo", "lifo", "bruteforce", "random", "greedy_cost"):
        assert checked(compose([f"policy={name}"])).policy == Rule(name)
    assert checked(compose(["policy=bruteforce_aging"])).policy == AgingRule()
    assert checked(compose(["policy=rollout"])).policy == RolloutConfig()
    assert checked(compose(["policy=rollout_tree"])).policy == TreeConfig()
    # The options that are their dataclass are ConfigStore entries only; the YAML files left hold their own values.
    assert not (CONF_DIR / "planner").exists()
    assert sorted(p.name for p in (CONF_DIR / "policy").iterdir()) == ["rollout_la_only.yaml", "rollout_tree_full.yaml"]


def test_the_settings_that_used_to_be_written_twice_are_taken_from_the_options():
    # No constructor default of its own: the planner, the rollout and bruteforce_aging take their option.
    for parameter in (inspect.signature(Planner).parameters["settings"],
                      inspect.signature(Rollout).parameters["options"],
                      inspect.signature(BruteforceAging).parameters["options"]):
        assert parameter.default is inspect.Parameter.empty, parameter
    assert DaggerConfig().teacher == Teacher() == Teacher(**{k: getattr(RolloutConfig(), k) for k in
                                                             ("base", "horizon", "information", "samples")})
    assert SimParams().planner == AStar()
    assert (AStar().stuck_bound, Pibt().stuck_bound, AStar().ring, AStar().slack) == (2000, 2000, 1024, 64)
    assert (AgingRule().lead, RolloutConfig().horizon, RolloutConfig().base) == (10, 20, "bruteforce_aging")


# The option dataclasses whose keys a user sets: each key has a comment above it, as conf/*.yaml had.
COMMENTED = [GaussDataset, UniformDataset, GaussModerateDataset, LayoutConfig, AStar, Pibt, Rule, AgingRule, Teacher,
             RolloutConfig]


@pytest.mark.parametrize("kind", COMMENTED, ids=lambda kind: kind.__name__)
def test_every_key_of_an_option_dataclass_says_what_it_is(kind):
    lines = inspect.getsource(kind).splitlines()
    for name in (f.name for f in dataclasses.fields(kind) if f.name in kind.__annotations__):
        k = next(i for i, line in enumerate(lines) if line.startswith(f"    {name}: "))
        assert lines[k - 1].strip().startswith("# "), f"{kind.__name__}.{name} has no comment above it"


@pytest.mark.parametrize("module", ["heural.schema", "heural.config"])
def test_the_schema_and_the_check_load_no_torch_numba_pandas_or_simulator(module):
    code = (f"import sys; import {module}; "
            "print(sorted(m for m in ('torch', 'numba', 'pandas', 'heural.sim.episode.warehouse', 'heural.agent.train') "
            "if m in sys.modules))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=True)
    assert done.stdout.strip() == "[]"
