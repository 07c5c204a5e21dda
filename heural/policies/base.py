"""The one policy interface (docs/model.md, The policies): given a decision's view, choose an LA slot.

Every allocator, the rule-based baselines and the learned PPO agent alike, implements
`Policy`: `choose` gets the `DecisionView` of a due decision and returns the LA slot to
take; the robot is then always chosen by `select_robot`, as in the paper. The learned
policy builds its observation from the same view, so the simulator never knows which
kind of policy drives it.
"""

import abc
import inspect
from collections.abc import Callable
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from heural.sim.episode.view import DecisionView


class Choice(NamedTuple):
    """The chosen LA slot, and the policy's probabilities over the K slots when it has them."""

    slot: int
    probs: np.ndarray | None = None


@dataclass(frozen=True)
class TrainedOn:
    """What a learned policy was trained on: its evaluation rows name it (train_fleet, train_tasks,
    agent), so an agent run on another fleet or task count says so. A checkpoint stores it as a
    plain dict (dataclasses.asdict), which torch.load(weights_only=True) reads back."""

    # Robots of the training fleet.
    fleet: int
    # Tasks per training list.
    tasks: int
    # The training lists' dataset (gauss, uniform, ...).
    dataset: str
    # Whether the training episodes drained the batteries (the run's `charging`).
    charging: bool
    # The run's seed.
    seed: int
    # "paper" for the paper's agent ("default" for PairNet's shipped settings), else the training
    # settings that differ from them (heural.run.variant): the tables' `agent` column.
    variant: str


class Policy(abc.ABC):
    """Chooses an LA slot at each decision; `reset` is called once per episode with its seed."""

    name: str
    # What a learned policy was trained on; None for a rule, which is the same policy on any
    # fleet and task count.
    trained_on: TrainedOn | None = None
    # (code, lead) of the compiled twin of `choose` (heural.sim.rules.allocation), for a rule that has
    # one: an episode, watched or not, plays it in the compiled loop (heural.sim.episode.warehouse.Warehouse.play);
    # None: it decides in Python.
    rule: tuple[int, int] | None = None

    def __init_subclass__(cls, **kwargs):
        """A subclass that writes its own `choose` has no compiled twin unless it names one (`rule`):
        the compiled loop would otherwise play its parent's rule instead of its choice."""
        super().__init_subclass__(**kwargs)
        if "choose" in cls.__dict__ and "rule" not in cls.__dict__:
            cls.rule = None

    def reset(self, seed: int | None) -> None:
        """Start an episode; a policy without randomness or memory has nothing to do."""

    @abc.abstractmethod
    def choose(self, view: DecisionView) -> Choice:
        """The slot to take from `view.slots`."""


def build_policy(factory: Callable[..., "Policy"], options, setup=None, dataset=None) -> "Policy":
    """The policy `factory` makes from its option, given the option if it has an `options` parameter, the
    run's `heural.sim.setup.Setup` if it has `setup`, the run's dataset option if it has `dataset`."""
    params = inspect.signature(factory).parameters
    given = {"options": options, "setup": setup, "dataset": dataset}
    return factory(**{key: value for key, value in given.items() if key in params})
