"""Battery parameters and the arithmetic of discharging and charging (docs/model.md, The battery and the docks).

The arithmetic is written once, as plain functions of numbers (`after_moves`, `after_charging`,
`charge_steps`, `needs_charge`, `moves_left`) that numba compiles as they are: the simulator
calls them from Python through `Battery`, and the completion estimates of
`heural.sim.rules.dispatch` call their compiled twins inside the kernel. A change to the battery
rule is therefore one edit, seen by both sides.
"""

import math
from dataclasses import dataclass

from heural.checks import integer, number
from heural.errors import ConfigError

# Tolerance of SOC comparisons and of the charge-time rounding, far below one move's discharge.
# SOC is a float sum of per-move steps: a trip that ends exactly on the threshold must not count
# as below it through rounding (at 0.2 % a move, 32.8 - 14 * 0.2 = 29.999999999999996).
SOC_EPS = 1e-9

# How robots take turns on a dock (docs/model.md, The battery and the docks). `queue`: a robot heads
# for its dock once the robot booked before it has charged and left, so the dock idles while it
# travels (the paper's set-ups). `reserve`: a robot books the dock where its charge can begin first
# counting its own trip, sets off at once, and the next in line waits beside the dock.
DOCK_RULES = ("queue", "reserve")


def after_moves(soc: float, moves: int, rate: float) -> float:
    """SOC after `moves` moves at `rate` % a move; it never goes below 0."""
    return max(0.0, soc - moves * rate)


def after_charging(soc: float, steps: int, per_step: float, charge_to: float) -> float:
    """SOC after `steps` steps on a dock at `per_step` % a step; it stops at `charge_to`."""
    return min(charge_to, soc + steps * per_step)


def charge_steps(soc: float, charge_to: float, per_step: float) -> int:
    """Steps on a dock to go from `soc` to `charge_to`."""
    if soc >= charge_to:
        return 0
    return int(math.ceil((charge_to - soc) / per_step - SOC_EPS))


def needs_charge(soc: float, moves: int, rate: float, threshold: float) -> bool:
    """Whether a trip of `moves` moves from `soc` would end below `threshold` (not clamped at 0)."""
    return soc - moves * rate < threshold - SOC_EPS


def is_full(soc: float, charge_to: float) -> bool:
    """Whether `soc` is at `charge_to` (within SOC_EPS): charging cannot add to it."""
    return soc >= charge_to - SOC_EPS


def moves_left(soc: float, rate: float) -> int:
    """Moves a robot can make on `soc` before it reaches 0 %."""
    return int(soc / rate + SOC_EPS)


@dataclass
class Battery:
    """SOC in percent. A move costs `discharge_per_move`; a step on a dock adds `charge_factor` times that.

    The paper's battery (docs/model.md, The battery and the docks), the `battery` config group's option `default`; it
    applies when the run's `charging` is true. Whether the threshold reaches a dock and a full
    charge covers a task depends on the layout: heural.build checks those.
    """

    # SOC percentage points a robot loses per move; nothing while it waits. Calibrated to the
    # paper's charging / no-charging cost ratio (docs/choices.md, "Battery calibration").
    discharge_per_move: float = 0.15
    # Charging rate on a dock, as a multiple of discharge_per_move.
    charge_factor: float = 16.0
    # Below this SOC (%) a robot goes to a dock; it must cover the trip from any cell to its nearest dock.
    threshold: float = 30.0
    # SOC (%) a robot charges to before it leaves the dock.
    charge_to: float = 100.0
    # Steps a robot that ran flat (SOC 0, docs/model.md, The battery and the docks) stands stranded,
    # a fixed obstacle, until a technician has charged it in place to the level it charges below
    # (`charge_below`: the threshold, plus the reserve rule's margin).
    rescue_steps: int = 300
    # How robots take turns on a dock (DOCK_RULES): `queue`, the paper's set-ups' rule, or `reserve`.
    dock_rule: str = "queue"
    # SOC points the `reserve` rule keeps above the threshold when it decides to charge: the moves a
    # robot may be pushed aside while it waits near its dock (docs/model.md, The battery and the docks).
    # The `queue` rule keeps none, so the paper's set-ups decide as the paper does.
    reserve: float = 10.0
    # Opportunistic charging: a robot left with nothing to do below this SOC (%) tops up at the nearest
    # dock where its charge begins as it arrives, if there is one (docs/model.md, The battery and the
    # docks). 0: never, the paper's rule, which charges only what a trip needs.
    top_up: float = 0.0

    def __post_init__(self):
        number(self.discharge_per_move, "battery.discharge_per_move", lambda v: 0 < v <= 100, "in (0, 100]")
        number(self.charge_factor, "battery.charge_factor", lambda v: v > 0, "> 0")
        charge_to = number(self.charge_to, "battery.charge_to", lambda v: 0 < v <= 100, "in (0, 100]")
        number(self.threshold, "battery.threshold", lambda v: 0 <= v < charge_to, f"in [0, charge_to={charge_to:g})")
        integer(self.rescue_steps, "battery.rescue_steps", 1)
        if self.dock_rule not in DOCK_RULES:
            raise ConfigError(f"battery.dock_rule={self.dock_rule!r}: expected one of {', '.join(DOCK_RULES)}")
        if self.dock_rule == "reserve":
            room = charge_to - self.threshold
            number(self.reserve, "battery.reserve", lambda v: 0 <= v < room, f"in [0, charge_to - threshold = {room:g})")
        else:
            number(self.reserve, "battery.reserve", lambda v: v >= 0, ">= 0")
        number(self.top_up, "battery.top_up", lambda v: 0 <= v <= charge_to, f"in [0, charge_to={charge_to:g}]")

    @property
    def charge_per_step(self) -> float:
        return self.charge_factor * self.discharge_per_move

    @property
    def reserves(self) -> bool:
        """Whether docks are reserved ahead (`reserve`) rather than taken in turn (`queue`)."""
        return self.dock_rule == "reserve"

    @property
    def charge_below(self) -> float:
        """The SOC a trip must end above not to need a charge: the threshold, plus the reserve rule's margin."""
        return self.threshold + (self.reserve if self.reserves else 0.0)

    def after_moves(self, soc: float, moves: int) -> float:
        return after_moves(soc, moves, self.discharge_per_move)

    def after_charging(self, soc: float, steps: int) -> float:
        return after_charging(soc, steps, self.charge_per_step, self.charge_to)

    def charge_steps(self, soc: float) -> int:
        return charge_steps(soc, self.charge_to, self.charge_per_step)

    def needs_charge(self, soc: float, moves: int) -> bool:
        return needs_charge(soc, moves, self.discharge_per_move, self.charge_below)

    def is_full(self, soc: float) -> bool:
        return is_full(soc, self.charge_to)

    def moves_left(self, soc: float) -> int:
        return moves_left(soc, self.discharge_per_move)
