"""The run's config schema: the dataclasses the code runs on, registered as Hydra structured configs.

Each config node that the code reads as an object is a dataclass, and its fields are the
node's keys, their types and their one default. Hydra's ConfigStore holds them, so OmegaConf
refuses an unknown key or a value of the wrong type while the config is composed; each
dataclass checks its ranges and cross-field rules itself (`__post_init__`, heural.checks)
when heural.config turns the composed config into objects (`checked`).

| config node | dataclass | options |
|---|---|---|
| the run's own keys (fleet, la, charging, tasks, seed, resume) | `RunConfig` | conf/config.yaml extends it |
| `reward` | `heural.sim.rules.reward.RewardParams` | |
| `sim` | `Rules` | |
| `dataset` | `heural.sim.world.settings.GaussDataset`, `UniformDataset`, `GaussModerateDataset` | conf/dataset/ (each extends `schema/dataset/KIND`) |
| `layout` | `heural.sim.world.settings.LayoutConfig` | conf/layout/ |
| `battery` | `heural.sim.rules.battery.Battery` | `battery=default` |
| `planner` | `heural.planning.settings.AStar`; `Pibt` | `astar`; `pibt` |
| `trainer` | `heural.agent.settings.Trainer` (PPOConfig, Budget); `DaggerConfig` | `ppo`; `dagger` |
| `policy` | `heural.agent.settings.AgentSpec`; `PairSpec`; `heural.policies.settings.Rule`; `AgingRule`; `RolloutConfig`; `TreeConfig` | `ppo`; `pairnet`; `fifo`, `lifo`, `bruteforce`, `random`, `greedy_cost`; `bruteforce_aging`; `rollout` (conf/policy/rollout_la_only.yaml extends it); `rollout_tree` (conf/policy/rollout_tree_full.yaml extends it) |
| `eval` | `EvalConfig` | `eval=default` (the sealed stream, 25 lists); `eval=development`; `eval=paper5` (conf/eval/) |
| `logger` | `heural.agent.settings.TensorBoard`; `MLflow` | `logger=tensorboard`; `logger=mlflow` (conf/logger/mlflow.yaml extends it) (default: none) |

The groups `dataset`, `planner`, `policy` and `trainer` have options of different dataclasses, so
their node is typed `Any` here and each option carries its own type. A user's `--config-dir` may
add options to any group: one that extends a schema here (a `defaults` list naming it, as the
shipped option files do) is checked against it as it is composed; one that names none is given
the dataclass its `kind` (dataset) or `name` (planner, policy) names when the config is checked
(heural.config.checked). This module imports only the dataclasses, so the check runs before
torch, numba or the simulator is loaded.
"""

from dataclasses import dataclass, field
from typing import Any

from hydra.core.config_store import ConfigStore
from omegaconf import MISSING

from heural.agent.settings import AgentSpec, DaggerConfig, MLflow, PairSpec, TensorBoard, Trainer
from heural.checks import boolean, integer, one_of
from heural.errors import ConfigError
from heural.planning.settings import PLANNERS
from heural.policies.settings import NAMED_RULES, AgingRule, RolloutConfig, Rule, TreeConfig
from heural.sim.rules.battery import Battery
from heural.sim.rules.params import SimParams
from heural.sim.rules.reward import RewardParams
from heural.sim.world.settings import DATASETS, LayoutConfig

# The name conf/config.yaml's defaults list extends.
RUN_SCHEMA = "run_schema"
# The group of the dataset kinds' schemas, which the dataset option files extend (`/schema/dataset/gauss@_here_`).
DATASET_SCHEMAS = "schema/dataset"
# The group of the logger options' schemas that an option file extends (`/schema/logger/mlflow@_here_`).
LOGGER_SCHEMAS = "schema/logger"

# First entropy words of the seed streams (docs/choices.md, "Which stream each choice was made on").
# The sealed test stream, the default eval.test_seed: drawn once from the operating system's entropy
# (Python's secrets.randbelow(2**31)) and committed before any list of it was generated.
SEALED_STREAM = 481742732
# The stream the test lists used until the sealed one: development choices were measured on its
# lists, so its figures are the development set's, never a test result.
DEVELOPMENT_STREAM = 7357
# Validation lists (heural.build.validation_lists) and DAgger's training lists
# (heural.agent.dagger.TRAIN_STREAM, which the agent layer keeps itself: it may not import this
# module; tests/test_streams.py holds the two equal). Both are 3-word seeds like the test lists',
# so a test stream with either first word could draw the very same lists.
VALIDATION_STREAM = 2
TRAINING_STREAM = 1
RESERVED_STREAMS = {VALIDATION_STREAM: "the validation lists'", TRAINING_STREAM: "DAgger's training lists'"}


def stream_name(test_seed: int) -> str:
    """What eval.parquet's `stream` column calls a test stream: "sealed", "development", or its number."""
    return {SEALED_STREAM: "sealed", DEVELOPMENT_STREAM: "development"}.get(test_seed, str(test_seed))


def evaluated_stream(eval_cfg) -> tuple[int, str]:
    """The first entropy word of the lists an evaluation draws (`eval.stream`), and what eval.parquet calls it."""
    if eval_cfg.stream == "validation":
        return VALIDATION_STREAM, "validation"
    return eval_cfg.test_seed, stream_name(eval_cfg.test_seed)


@dataclass
class Rules:
    """The `sim` node: rules of the episode beyond the map and the fleet (SimParams' fields of the same names)."""

    # Decisions are taken while assigned-but-undelivered tasks < fleet x this.
    outstanding_per_robot: int = SimParams.outstanding_per_robot
    # Steps a robot stays on the origin and on the destination to load and unload.
    service_steps: int = SimParams.service_steps

    def __post_init__(self):
        integer(self.outstanding_per_robot, "sim.outstanding_per_robot", 1)
        integer(self.service_steps, "sim.service_steps", 0)


@dataclass
class EvalConfig:
    """The evaluation protocol (docs/model.md, The evaluation protocol): fixed test sets, every baseline beside the run's policy."""

    # Task lists per test set: 25, so that a per-list test has power; the paper's 5 are `eval=paper5`.
    lists: int = 25
    # Test sets by training distribution: test-set name -> dataset config (conf/dataset/) it draws from.
    test_sets: dict[str, dict[str, str]] = field(default_factory=lambda: {
        "gauss": {"similar": "gauss", "moderately_different": "gauss_moderate", "totally_different": "uniform"},
        "uniform": {"similar": "uniform", "different": "gauss"},
        "gauss_moderate": {"similar": "gauss_moderate", "different": "gauss"},
    })
    # The test sets evaluated, by name (empty: every one of the training distribution's), e.g. [similar]
    # for a policy too slow for all of them.
    sets: list[str] = field(default_factory=list)
    # First entropy word of the test seeds: list i of dataset D uses SeedSequence((test_seed, crc32(D), i)).
    # The default is the sealed stream; 7357 (`eval=development`) is the development set. 1 and 2 are
    # refused: DAgger's training (1, seed, episode) and the validation lists (2, crc32(D), i) use them.
    test_seed: int = SEALED_STREAM
    # Which lists: `test` (eval.test_seed's), or `validation` (`eval=validation`): the validation stream's lists,
    # (2, crc32(D), i), on which choices are made; eval.parquet labels them so, and no table reads them as a test.
    stream: str = "test"
    # Policies evaluated beside the run's own (options of the policy group).
    baselines: list[str] = field(default_factory=lambda: [
        "fifo", "lifo", "bruteforce", "greedy_cost", "bruteforce_aging"])
    # Episodes recorded to MCAP per test set, for the run's own policy: the first `record` lists.
    record: int = 1
    # Write the first recorded episode as episode.rrd in the run directory, for `rerun FILE`.
    rrd: bool = True
    # Check every recorded episode with the independent validator.
    validate: bool = True
    # Largest recording of one episode, in MiB: a run whose episode would write more stops with
    # one line and removes the file (an episode of the default setup takes about 1 MiB).
    max_record_mb: int = 1024

    def __post_init__(self):
        integer(self.lists, "eval.lists", 1)
        integer(self.test_seed, "eval.test_seed", 0)
        if self.test_seed in RESERVED_STREAMS:
            raise ConfigError(f"eval.test_seed={self.test_seed} is {RESERVED_STREAMS[self.test_seed]} stream: "
                              f"its lists could be the ones trained or validated on; allowed any other integer >= 0 "
                              f"(default {SEALED_STREAM}, the sealed set; {DEVELOPMENT_STREAM}, the development set)")
        one_of(self.stream, "eval.stream", ("test", "validation"))
        if self.stream == "validation" and self.test_seed != SEALED_STREAM:
            raise ConfigError(f"eval.stream=validation draws the validation lists, and eval.test_seed={self.test_seed} "
                              "would not be used: set one of the two")
        integer(self.record, "eval.record", 0)
        boolean(self.rrd, "eval.rrd")
        boolean(self.validate, "eval.validate")
        integer(self.max_record_mb, "eval.max_record_mb", 1)


@dataclass
class RunConfig:
    """The run's own keys and its config nodes: the schema conf/config.yaml extends."""

    # Number of robots N (at most the free non-dock cells of the layout).
    fleet: int = 10
    # Look-ahead length K: tasks the policy chooses from.
    la: int = SimParams.la
    # Whether robots discharge, go to docks and charge (the battery group).
    charging: bool = SimParams.charging
    # Tasks per episode.
    tasks: int = 505
    # Training seed; test sets use their own fixed seeds (eval.test_seed).
    seed: int = 0
    # Continue a killed training run from its run directory's checkpoints/last.pt.
    resume: bool = False
    # Equation 1: r = -(TRTO + alpha * TTGT + beta * penalty).
    reward: RewardParams = field(default_factory=RewardParams)
    # Rules of the episode beyond the map and the fleet.
    sim: Rules = field(default_factory=Rules)
    # The config groups; conf/config.yaml's defaults list picks their options.
    dataset: Any = MISSING
    layout: LayoutConfig = MISSING
    battery: Battery = MISSING
    planner: Any = MISSING
    policy: Any = MISSING
    trainer: Any = MISSING
    eval: EvalConfig = MISSING
    logger: Any = None

    def __post_init__(self):
        integer(self.fleet, "fleet", 1)
        integer(self.la, "la", 1)
        boolean(self.charging, "charging")
        integer(self.tasks, "tasks", 1)
        integer(self.seed, "seed", 0)
        boolean(self.resume, "resume")


def register() -> None:
    """Put the schema and the dataclass-backed group options into Hydra's ConfigStore."""
    store = ConfigStore.instance()
    store.store(name=RUN_SCHEMA, node=RunConfig)
    for kind, schema in DATASETS.items():
        store.store(group=DATASET_SCHEMAS, name=kind, node=schema)
    store.store(group="battery", name="default", node=Battery)
    for name, schema in PLANNERS.items():
        store.store(group="planner", name=name, node=schema)
    store.store(group="trainer", name="ppo", node=Trainer)
    store.store(group="policy", name="ppo", node=AgentSpec)
    store.store(group="policy", name="pairnet", node=PairSpec)
    for name in NAMED_RULES:
        store.store(group="policy", name=name, node=Rule(name))
    store.store(group="policy", name="bruteforce_aging", node=AgingRule)
    store.store(group="policy", name="rollout", node=RolloutConfig)
    store.store(group="policy", name="rollout_tree", node=TreeConfig)
    store.store(group="trainer", name="dagger", node=DaggerConfig)
    store.store(group="eval", name="default", node=EvalConfig)
    store.store(group="logger", name="tensorboard", node=TensorBoard)
    store.store(group=LOGGER_SCHEMAS, name="mlflow", node=MLflow)


register()
