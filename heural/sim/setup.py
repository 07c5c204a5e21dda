"""What every episode of a run shares, built once: the floor, its distances, the rules, the planner."""

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from heural.planning.pibt import PIBT
from heural.planning.planner import Planner
from heural.planning.solver import Solver
from heural.sim.rules.dispatch import Dispatcher
from heural.sim.world.distances import DistanceTable
from heural.sim.world.layout import Layout
from heural.sim.rules.params import SimParams
from heural.sim.motion.stepwise import Stepwise
from heural.sim.motion.traffic import Traffic

# The planners behind `params.planner.name` (heural.planning.settings): the part that moves the robots with each
# (a heural.sim.motion.protocol.Motion). A step-wise planner's solver is built by `Setup.solver`.
MOTIONS = {"astar": Traffic, "pibt": Stepwise}


@dataclass(frozen=True, eq=False)
class Setup:
    """The read-only part of a run's episodes: every episode, and every fork of one, shares it.

    The planner (space-time A*'s, with its search space of some tens of MB, or a step-wise
    solver that episodes fork) and the dispatcher are built on first use and then serve
    every episode.
    """

    layout: Layout
    distances: DistanceTable
    params: SimParams
    fleet: int
    n_tasks: int

    @property
    def motion(self) -> type:
        """The class that moves the robots of an episode, by `params.planner.name`."""
        return MOTIONS[self.params.planner.name]

    @cached_property
    def planner(self) -> Planner:
        return Planner(self.layout.grid.neighbors, self.distances, self.layout.docks, self.params.planner)

    @cached_property
    def solver(self) -> Solver:
        """The step-wise solver on this map, with no robots yet: each episode forks it and resets the fork."""
        return PIBT(self.layout.grid.neighbors, self.distances, swap=self.params.planner.swap)

    @cached_property
    def longest_trip(self) -> int:
        """The most moves a task can take a robot: twice the largest distance between two cells.

        No task's trip is longer, so a robot that can do this many moves need not look at the
        tasks themselves to know that none would take it below the threshold.
        """
        return 2 * self.distances.diameter(np.flatnonzero(self.layout.component))

    @cached_property
    def all_distances(self) -> np.ndarray:
        """The all-pairs table, d(a, b) = table[b, a], that the compiled loop reads (heural.sim.episode.loop);
        empty (0 x 0) on a map too large for one, where the loop searches each row it needs."""
        if not self.distances.all_pairs:
            return np.zeros((0, 0), dtype=np.uint16)
        return self.distances.rows_for(np.zeros(1, dtype=np.int64))[0]

    @cached_property
    def dispatcher(self) -> Dispatcher:
        return Dispatcher(self.distances, self.layout.docks, self.params.battery, self.params.charging)
