"""The agent's config dataclasses: the `policy` group's options `ppo` and `pairnet`, the `trainer` group's
`ppo` and `dagger`, and the `logger` group's `tensorboard` and `mlflow`.

They sit apart from the code that trains and runs the agent so that the config schema (heural.schema)
and its check import no torch, numba or simulator: an agent's network, env and observation are
imported by the methods that build them, when a run first needs them.
"""

from __future__ import annotations

import importlib.util
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from heural.checks import boolean, integer, number, one_of
from heural.errors import ConfigError
from heural.policies.settings import Teacher
from heural.rl.config import PPOConfig
from heural.sim.world.settings import ABSENT_MODES, DatasetConfig

if TYPE_CHECKING:
    import numpy as np

    from heural.agent.network import HeuralNet
    from heural.agent.pairnet import PairNet
    from heural.sim.env.environment import WarehouseEnv
    from heural.sim.setup import Setup
    from heural.sim.episode.view import DecisionView

# The task rows of the observation: the paper's 6 features, or those and select_robot's estimates.
TASK_FEATURE_SETS = ("paper", "heuristic")
# The reward the agent learns from: equation 1 as the paper has it, or shaped (heural.agent.shaping).
REWARDS = ("paper", "accrued_waiting")


@dataclass
class Budget:
    """How long training runs and how it is scored: the trainer group's keys beyond PPOConfig's."""

    # Training episodes of the warehouse env, a fresh task list each: the paper's 300 (0 evaluates
    # the agent of policy.checkpoint without training, as Tables 4-6 do).
    episodes: int = 300
    # Validation-stream task lists the agent is scored on during training: 5, as a test set has.
    validation_lists: int = 5
    # Reward learned from: paper (equation 1, charged when a task is chosen) or accrued_waiting
    # (LA waiting charged as it accrues; same episode return, heural/agent/shaping.py). Tables report equation 1.
    reward: str = "paper"
    # Episodes between two validations; the best validated checkpoint is the one evaluated.
    validate_every: int = 10

    def __post_init__(self):
        integer(self.episodes, "trainer.episodes", 0)
        integer(self.validation_lists, "trainer.validation_lists", 1)
        one_of(self.reward, "trainer.reward", REWARDS)
        integer(self.validate_every, "trainer.validate_every", 1)


@dataclass
class Trainer(PPOConfig, Budget):
    """The `trainer` config group's option `ppo`: clipped PPO with GAE (heural/rl/ppo.py, docs/model.md, The agent),
    PPOConfig's keys and defaults (the paper's values where it gives them, else CleanRL's), and the budget."""

    def __post_init__(self):
        Budget.__post_init__(self)
        PPOConfig.__post_init__(self)


@dataclass
class AgentSpec:
    """HeuRAL-MATE, the paper's embedding/attention network trained by PPO: the `policy` group's option `ppo`."""

    # Policy name.
    name: str = "ppo"
    # A checkpoint to evaluate instead of training (a path; null: train, then evaluate the best one).
    checkpoint: str | None = None
    # Robot rows of the observation (null: the fleet); an agent runs any fleet up to it.
    max_robots: int | None = None
    # Seconds per unit of the observation's time features.
    time_scale: float = 100.0
    # How rows beyond the fleet are shown: mask (left out of the robot sum) or wait (the paper's huge wait).
    absent: str = "mask"
    # Task rows of the observation: paper (its 6 features) or heuristic (also select_robot's start
    # wait, delivery time and TRTO for the task: an ablation, the paper's network pools robots first).
    task_features: str = "paper"
    # Width of the embeddings and attention layers: the paper's 16.
    hidden: int = 16
    # Width of the slot and value heads: the paper's 8.
    head: int = 8

    def __post_init__(self):
        one_of(self.name, "policy.name", ("ppo",))
        one_of(self.task_features, "policy.task_features", TASK_FEATURE_SETS)
        one_of(self.absent, "policy.absent", ABSENT_MODES)
        number(self.time_scale, "policy.time_scale", lambda v: v > 0, "> 0")
        for key in ("hidden", "head"):
            integer(getattr(self, key), f"policy.{key}", 1)
        if self.max_robots is not None:
            integer(self.max_robots, "policy.max_robots", 1)

    @property
    def heuristic(self) -> bool:
        """Whether the task rows carry select_robot's estimates."""
        return self.task_features == "heuristic"

    def rows(self, fleet: int) -> int:
        """Robot rows of the observation: max_robots, or the fleet."""
        rows = self.max_robots or fleet
        if rows < fleet:
            raise ConfigError(f"policy.max_robots={rows} is below fleet={fleet}; allowed max_robots >= fleet")
        return rows

    def observe(self, view: DecisionView, rows: int) -> dict[str, np.ndarray]:
        """The network's input for one decision, with `rows` robot rows."""
        from heural.sim.env.observation import observe

        return observe(view, rows, self.time_scale, self.absent, self.heuristic)

    def env(self, setup: Setup, dataset_cfg: DatasetConfig) -> WarehouseEnv:
        """The warehouse env as this agent sees it: its robot rows, time scale, absent rows and task features."""
        from heural.sim.env.environment import WarehouseEnv

        return WarehouseEnv(setup, dataset_cfg, max_robots=self.rows(setup.fleet), time_scale=self.time_scale,
                            absent=self.absent, heuristic=self.heuristic)

    def net(self, charging: bool) -> HeuralNet:
        """A fresh network for this spec: 4 robot features with charging, 3 without."""
        from heural.agent.network import HeuralNet

        return HeuralNet(4 if charging else 3, hidden=self.hidden, head=self.head, heuristic=self.heuristic)


@dataclass
class PairSpec:
    """PairNet (heural.agent.pairnet), trained by imitation of the rollout planner: the `policy` group's option `pairnet`.

    PairNet reads select_robot's estimates for every robot of the fleet, whatever its size, so
    it needs no robot rows beyond the fleet and no way to show absent robots.
    """

    # Policy name.
    name: str = "pairnet"
    # A checkpoint to evaluate instead of training (a path; null: train, then evaluate the best one).
    checkpoint: str | None = None
    # Seconds per unit of the time features.
    time_scale: float = 100.0
    # Width of the pair and slot embeddings.
    hidden: int = 32
    # Width of the slot and value heads.
    head: int = 16
    # Robots each LA task is shown: the ones select_robot would finish it soonest with (0: the whole fleet).
    robots_per_task: int = 0

    def __post_init__(self):
        one_of(self.name, "policy.name", ("pairnet",))
        number(self.time_scale, "policy.time_scale", lambda v: v > 0, "> 0")
        for key in ("hidden", "head"):
            integer(getattr(self, key), f"policy.{key}", 1)
        integer(self.robots_per_task, "policy.robots_per_task", 0)

    def rows(self, fleet: int) -> int:
        """PairNet has one pair row per robot of the fleet, or per robot shown (robots_per_task)."""
        return min(fleet, self.robots_per_task) if self.robots_per_task else fleet

    def observe(self, view: DecisionView, rows: int) -> dict[str, np.ndarray]:
        from heural.agent.pairnet import observe_pairs

        return observe_pairs(view, self.time_scale, rows)

    def net(self, charging: bool) -> PairNet:
        """A fresh PairNet; the SOC is in its pair rows with charging and without (100 %), so one shape serves both."""
        from heural.agent.pairnet import PairNet

        return PairNet(hidden=self.hidden, head=self.head)


@dataclass
class DaggerConfig:
    """The `trainer` config group's option `dagger`, for policy=pairnet: the teacher plays first and
    labels every decision; then the student plays and the teacher labels what it visits; after
    each round the network is trained on every label so far. Every value is checked here."""

    # Task lists labelled in all, a fresh training list each (0: evaluate policy.checkpoint).
    episodes: int = 56
    # Lists the teacher plays in the first round.
    teacher_episodes: int = 8
    # Lists the student plays in each later round.
    episodes_per_iteration: int = 12
    # Share of the student's decisions the teacher labels, in (0, 1].
    label_share: float = 0.5
    # Temperature of the soft targets softmax(-(score - min) / temperature), in equation 1's cost
    # units (0: the teacher's argmin as a one-hot target).
    temperature: float = 0.0
    # Passes over all labels after each round.
    epochs: int = 30
    # Adam's learning rate.
    lr: float = 3e-3
    # Labelled decisions per minibatch.
    minibatch_size: int = 256
    # Processes labelling episodes side by side; the result does not depend on it.
    workers: int = 2
    # Validation-stream task lists the student is scored on after each round.
    validation_lists: int = 5
    # The teacher: policy=rollout's keys beside its name (heural.policies.settings.Teacher).
    teacher: Teacher = field(default_factory=Teacher)
    # The teacher's best slots searched one decision deeper (policy=rollout_tree's width, integer >= 0;
    # 0: the plain rollout). The tree searches exact forks: information arrived or full.
    teacher_width: int = 0
    # From the second round on, the teacher's forks play the current student instead of teacher.base
    # (expert iteration: each round's teacher is the rollout of the last round's student).
    expert_iteration: bool = True
    # Seed of the training lists, the teacher's draws and the minibatch order: the run's seed.
    seed: int = 0

    def __post_init__(self):
        integer(self.episodes, "trainer.episodes", 0)
        integer(self.teacher_episodes, "trainer.teacher_episodes", 1)
        integer(self.episodes_per_iteration, "trainer.episodes_per_iteration", 1)
        number(self.label_share, "trainer.label_share", lambda v: 0 < v <= 1, "in (0, 1]")
        number(self.temperature, "trainer.temperature", lambda v: v >= 0, ">= 0")
        integer(self.epochs, "trainer.epochs", 1)
        number(self.lr, "trainer.lr", lambda v: v > 0, "> 0")
        integer(self.minibatch_size, "trainer.minibatch_size", 1)
        integer(self.workers, "trainer.workers", 1)
        integer(self.validation_lists, "trainer.validation_lists", 1)
        integer(self.seed, "trainer.seed", 0)
        boolean(self.expert_iteration, "trainer.expert_iteration")
        integer(self.teacher_width, "trainer.teacher_width", 0)
        if self.teacher_width and (self.teacher.information == "la_only" or self.teacher.horizon < 1):
            raise ConfigError(f"trainer.teacher_width={self.teacher_width} deepens the rollout's exact forks: "
                              "allowed with trainer.teacher.information arrived or full and trainer.teacher.horizon "
                              f">= 1, got {self.teacher.information} and {self.teacher.horizon}; or 0")
        if self.episodes and self.episodes < self.teacher_episodes:
            raise ConfigError(f"trainer.episodes={self.episodes}: allowed 0, or at least "
                              f"trainer.teacher_episodes={self.teacher_episodes}")

    def iterations(self) -> list[range]:
        """The episode numbers of each iteration: the teacher's first, then the student's."""
        bounds = [0, self.teacher_episodes]
        while bounds[-1] < self.episodes:
            bounds.append(min(bounds[-1] + self.episodes_per_iteration, self.episodes))
        return [range(a, b) for a, b in zip(bounds, bounds[1:])]


@dataclass
class TensorBoard:
    """The `logger` group's option `tensorboard`: event files in the run directory's FOLDER, for
    `tensorboard --logdir runs`."""

    # Logger name.
    name: str = "tensorboard"

    def __post_init__(self):
        one_of(self.name, "logger.name", ("tensorboard",))




# The extra that brings MLflow in (pyproject.toml): heavy, so only logger=mlflow needs it.
TRACKING_EXTRA = "pip install -e '.[tracking]'"


@dataclass
class MLflow:
    """The `logger` group's option `mlflow`: the run in an MLflow store with no server (heural.agent.tracking),
    for `mlflow ui --backend-store-uri TRACKING_URI` (docs/tracking.md).

    Whether MLflow is installed is checked here, with the config, so that a run without it stops
    with one line before anything is trained, and without importing it.
    """

    # Logger name.
    name: str = "mlflow"
    # The store: SQLite, MLflow's recommended local backend (its file store is deprecated); a relative
    # path is from the directory the run is started in, as runs/ is.
    tracking_uri: str = "sqlite:///runs/mlruns/mlflow.db"
    # The experiment the run joins (null: a sweep's folder names the experiment of its jobs, a single run's is heural).
    experiment: str | None = None

    def __post_init__(self):
        one_of(self.name, "logger.name", ("mlflow",))
        if not self.tracking_uri:
            raise ConfigError("logger.tracking_uri='': allowed an MLflow tracking URI, e.g. sqlite:///runs/mlruns/mlflow.db")
        if self.experiment == "":
            raise ConfigError("logger.experiment='': allowed a name, or null (the sweep's folder, or heural)")
        if importlib.util.find_spec("mlflow") is None:
            raise ConfigError(f"logger=mlflow needs MLflow, which is not installed: {TRACKING_EXTRA}")
