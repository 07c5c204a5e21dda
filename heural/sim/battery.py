"""Battery parameters and the arithmetic of discharging and charging (SPEC section 3)."""

import math
from dataclasses import dataclass

# Tolerance of SOC comparisons, far below one move's discharge.
SOC_EPS = 1e-9


@dataclass(frozen=True)
class Battery:
    """SOC in percent. A move costs `discharge_per_move`; a step on a dock adds `charge_factor` times that."""

    discharge_per_move: float = 0.2
    charge_factor: float = 16.0
    threshold: float = 30.0
    charge_to: float = 100.0

    @property
    def charge_per_step(self) -> float:
        return self.charge_factor * self.discharge_per_move

    def after_moves(self, soc: float, moves: int) -> float:
        """SOC after `moves` moves; it never goes below 0."""
        return max(0.0, soc - moves * self.discharge_per_move)

    def charge_steps(self, soc: float) -> int:
        """Steps on a dock to go from `soc` to `charge_to`."""
        if soc >= self.charge_to:
            return 0
        return math.ceil((self.charge_to - soc) / self.charge_per_step - 1e-9)

    def needs_charge(self, soc: float, moves: int) -> bool:
        """Whether a trip of `moves` moves from `soc` would end below the threshold.

        SOC is a float sum of 0.2 % steps: a trip that ends exactly on the threshold must
        not count as below it through rounding (32.8 - 14 * 0.2 = 29.999999999999996).
        """
        return soc - moves * self.discharge_per_move < self.threshold - SOC_EPS
