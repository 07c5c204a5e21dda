"""The rules of an episode that are not the map, the fleet or the tasks."""

from dataclasses import dataclass, field

from heural.planning.settings import AStar, Pibt
from heural.sim.rules.battery import Battery
from heural.sim.rules.reward import RewardParams


@dataclass(frozen=True)
class SimParams:
    """The look-ahead, charging, decision cap, service time, equation 1, the battery and the planner.

    `planner` is the `planner` group's option (heural.planning.settings): its `name` picks the part
    that moves the robots (heural.sim.setup.MOTIONS).
    """

    la: int = 5
    charging: bool = True
    outstanding_per_robot: int = 1
    service_steps: int = 0
    reward: RewardParams = field(default_factory=RewardParams)
    battery: Battery = field(default_factory=Battery)
    planner: AStar | Pibt = field(default_factory=AStar)
