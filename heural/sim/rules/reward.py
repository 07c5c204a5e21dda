"""The step reward of the paper's equation 1, kept as its three separate figures.

`r = -(TRTO + alpha * TTGT + beta * penalty)`: TRTO is d(p_j, o_i), the trip from where
robot j starts task i to the task's origin; TTGT is `t_exec_i - t_stamp_i`, the gap from
the task's entry into the look-ahead to the start of its execution; the penalty is `p`
when the task stayed in the look-ahead longer than `t_threshold` before it was chosen.

`figures` and `total` are the only place the rule is written, over plain numbers, so that numba
compiles them too (heural.sim.rules.allocation, `step_figures`): the compiled decision and
rules (the simulator, `greedy_cost`) call the compiled twins, and Python (the reward shaping,
the rollout's terminal charge) calls them through `equation1` and `step_costs`, on single tasks
or on arrays of them alike.
"""

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from heural.checks import integer, number


@dataclass
class RewardParams:
    """Equation 1's constants (the `reward` config node). The paper gives none; these are the project's (docs/model.md, Equation 1)."""

    # Weight of TTGT, the wait from entering the LA to the start of execution.
    alpha: float = 0.75
    # Weight of the penalty.
    beta: float = 1.0
    # The penalty p for a task chosen after more than t_threshold steps in the LA.
    penalty: float = 25.0
    # Steps a task may wait in the LA before its choice is penalised.
    t_threshold: int = 75

    def __post_init__(self):
        for key in ("alpha", "beta", "penalty"):
            number(getattr(self, key), f"reward.{key}", lambda v: v >= 0, ">= 0")
        integer(self.t_threshold, "reward.t_threshold", 0)


def equation1(trto, ttgt, penalty, params: RewardParams):
    """The step cost `-r` = TRTO + alpha * TTGT + beta * penalty (numbers or arrays)."""
    return total(trto, ttgt, penalty, params.alpha, params.beta)


def step_costs(trto, t_exec, t_stamp, now: int, params: RewardParams):
    """(TRTO, TTGT, penalty, total) of tasks chosen at `now`, started at `t_exec`, that entered the
    LA at `t_stamp`, with empty runs `trto` (numbers or arrays alike)."""
    ttgt, penalty = figures(t_exec, t_stamp, now, params.penalty, params.t_threshold)
    return trto, ttgt, penalty, total(trto, ttgt, penalty, params.alpha, params.beta)


def as_array(params: RewardParams) -> np.ndarray:
    """float64 [4]: (alpha, beta, penalty, t_threshold), the constants as the compiled rules take them."""
    return np.array([params.alpha, params.beta, params.penalty, params.t_threshold], dtype=np.float64)


def total(trto, ttgt, penalty, alpha, beta):
    """Equation 1 from its three figures, with its constants as numbers (numbers or arrays; compiled
    by heural.sim.rules.allocation)."""
    return trto + alpha * ttgt + beta * penalty


def figures(t_exec, t_stamp, now, p, t_threshold):
    """(TTGT, penalty) of tasks chosen at `now`, started at `t_exec`, that entered the LA at `t_stamp`
    (numbers or arrays; compiled by heural.sim.rules.allocation)."""
    return t_exec - t_stamp, p * (now - t_stamp > t_threshold)


class StepCost(NamedTuple):
    """Equation 1's figures for one decision (a named tuple: one is made per decision)."""

    trto: float
    ttgt: float
    penalty: float
    total: float
