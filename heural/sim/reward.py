"""The step reward of the paper's equation 1, kept as its three separate figures.

`r = -(TRTO + alpha * TTGT + beta * penalty)`: TRTO is d(p_j, o_i), the trip from where
robot j starts task i to the task's origin; TTGT is `t_exec_i - t_stamp_i`, the gap from
the task's entry into the look-ahead to the start of its execution; the penalty is `p`
when the task stayed in the look-ahead longer than `t_threshold` before it was chosen.
"""

from dataclasses import dataclass


@dataclass(frozen=True)
class RewardParams:
    """Equation 1's constants. The paper gives none; these are SPEC section 4's."""

    alpha: float = 0.75
    beta: float = 1.0
    penalty: float = 25.0
    t_threshold: int = 75


@dataclass(frozen=True)
class StepCost:
    trto: float
    ttgt: float
    penalty: float

    def total(self, params: RewardParams) -> float:
        """The step cost `-r`: TRTO + alpha * TTGT + beta * penalty."""
        return self.trto + params.alpha * self.ttgt + params.beta * self.penalty


def step_cost(trto: int, t_exec: int, t_stamp: int, now: int, params: RewardParams) -> StepCost:
    """Equation 1's components for a task chosen at `now` that entered the LA at `t_stamp`."""
    waited = now - t_stamp
    return StepCost(float(trto), float(t_exec - t_stamp), params.penalty if waited > params.t_threshold else 0.0)
