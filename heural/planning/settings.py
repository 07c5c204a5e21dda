"""The `planner` group's options, one dataclass per planner: each key's one default and its range.

Hydra's ConfigStore holds them as the options `planner=astar` and `planner=pibt` (heural.schema);
`Planner` and the simulator read them as they are. A plain module: the config check imports it
before anything heavy is loaded.
"""

from dataclasses import dataclass

from heural.checks import boolean, integer, one_of
from heural.errors import ConfigError

# Steps a robot may make no progress before the episode stops as stuck: both planners' default.
STUCK_BOUND = 2000


@dataclass
class AStar:
    """Space-time A* per leg against a reservation table (heural.planning.planner): the paper's set-ups,
    the default."""

    # The planner (astar | pibt); it names the motion part that moves the robots (heural.sim.setup.MOTIONS).
    name: str = "astar"
    # Steps the reservation ring spans; a plan is at most this long (a power of two, >= 64).
    ring: int = 1024
    # Search horizon beyond max(d(start, goal), earliest allowed arrival) (integer >= 1).
    slack: int = 64
    # Expansions one search may make before it gives up and the robot waits (integer >= 100).
    max_expansions: int = 20_000
    # Steps a parked robot is given to clear a cell before a plan through it may enter (integer >= 1).
    clear_steps: int = 2
    # Longest wait between two tries of a robot whose plans keep failing; it doubles from 1 (integer >= 1).
    max_backoff: int = 8
    # Steps a robot may fail to find any path before the episode stops as stuck (integer >= 1).
    stuck_bound: int = STUCK_BOUND

    def __post_init__(self):
        one_of(self.name, "planner.name", ("astar",))
        integer(self.stuck_bound, "planner.stuck_bound", 1)
        ring = integer(self.ring, "planner.ring", 64, 1 << 16)
        if ring & (ring - 1):
            raise ConfigError(f"planner.ring={ring}: allowed a power of two in 64..65536")
        integer(self.slack, "planner.slack", 1, ring // 2)
        integer(self.max_expansions, "planner.max_expansions", 100)
        integer(self.clear_steps, "planner.clear_steps", 1)
        integer(self.max_backoff, "planner.max_backoff", 1)

    @property
    def leg_width(self) -> int:
        """Cells a robot's leg holds at most: a plan spans at most the ring."""
        return self.ring


@dataclass
class Pibt:
    """PIBT, every robot one step at a time (heural.planning.pibt, heural.sim.motion.stepwise): fleets of hundreds.
    python -m heural.run planner=pibt layout=movingai layout.map=warehouse-10-20-10-2-1.map fleet=800 ..."""

    # The planner (astar | pibt); it names the motion part that moves the robots (heural.sim.setup.MOTIONS).
    name: str = "pibt"
    # LaCAM*'s swap where two robots meet head on before a dead end (bool; false: PIBT as published).
    swap: bool = True
    # Seed of PIBT's tie-breaks, the same in every episode (integer >= 0).
    seed: int = 0
    # Steps a robot on its way may come no nearer its goal than before on that leg before the episode
    # stops as stuck (integer >= 1).
    stuck_bound: int = STUCK_BOUND

    def __post_init__(self):
        one_of(self.name, "planner.name", ("pibt",))
        integer(self.stuck_bound, "planner.stuck_bound", 1)
        boolean(self.swap, "planner.swap")
        integer(self.seed, "planner.seed", 0, (1 << 63) - 1)

    @property
    def leg_width(self) -> int:
        """Cells a robot's leg starts with room for: it grows a step at a time (heural.sim.episode.fleet widens it)."""
        return AStar.ring


# The planners by name, for an option file of a user's own that names its planner without its schema.
PLANNERS = {"astar": AStar, "pibt": Pibt}
