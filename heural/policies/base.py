"""The one policy interface (docs/model.md, The policies): given a decision's view, choose an LA slot.

Every allocator, the rule-based baselines and the learned PPO agent alike, implements
`Policy`: `choose` gets the `DecisionView` of a due decision and returns the LA slot to
take; the robot is then always chosen by `select_robot`, as in the paper. The learned
policy builds its observation from the same view, so the simulator never knows which
kind of policy drives it.
"""

import abc
from typing import NamedTuple

import numpy as np

from heural.sim.view import DecisionView


class Choice(NamedTuple):
    """The chosen LA slot, and the policy's probabilities over the K slots when it has them."""

    slot: int
    probs: np.ndarray | None = None


class Policy(abc.ABC):
    """Chooses an LA slot at each decision; `reset` is called once per episode with its seed."""

    name: str
    # What a learned policy was trained on ({"fleet", "tasks", "dataset", "charging", "seed"});
    # None for a rule, which is the same policy on any fleet and task count.
    trained_on: dict | None = None

    def reset(self, seed: int | None) -> None:
        """Start an episode; a policy without randomness or memory has nothing to do."""

    @abc.abstractmethod
    def choose(self, view: DecisionView) -> Choice:
        """The slot to take from `view.slots`."""
