"""What `Warehouse` asks of the part that moves its robots: the `Motion` protocol, and `Stuck`.

The warehouse owns the tasks, the batteries and the decisions; a motion part owns how robots
get from cell to cell and the rules around it (who may head for a goal, the dock queues,
waiting, giving up). Two implement it: `heural.sim.motion.traffic.Traffic` plans each leg whole with
space-time A* when it starts (the paper's set-ups), and `heural.sim.motion.stepwise.Stepwise` moves
every robot one step at a time with a step-wise solver such as PIBT (fleets of hundreds).
`Setup.motion` picks one by the run's `planner`; a third planner is a new class that keeps
this protocol, built as `Motion(setup, fleet, ledger, schedule, metrics)` over the episode's
parts (heural.sim.episode.warehouse), and writes its plans to the episode's event log, its `log` attribute.
It is an episode part (heural.sim.episode.parts): it declares its state, which the warehouse forks,
saves and restores with the rest, and it keeps the goal and dock queues in a
`heural.sim.motion.queues.Queues`, as both motions do.
It sees the run's `heural.sim.setup.Setup` as a `MotionSetup`: the setup module imports the
motions to pick one, so they name only what they read of it, and the imports run one way.

How the warehouse drives it, step by step: robots' events come from the `schedule` (the
motion schedules each robot's arrival, found when it is planned or when it happens); at each
event the warehouse may start a robot's next leg (`start_leg`); when nothing more happens at
step t it asks for the next step (`next_step`), has the log's observer take the steps up to it,
then lets the robots move there (`move`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Protocol

if TYPE_CHECKING:
    from heural.planning.planner import Planner
    from heural.planning.solver import Solver
    from heural.sim.world.distances import DistanceTable
    from heural.sim.world.layout import Layout
    from heural.sim.rules.params import SimParams


class Stuck(RuntimeError):
    """A robot could not get on towards its goal for longer than the configured bound (docs/model.md, The planners)."""


class Motion(Protocol):
    """The interface `Warehouse` moves robots through (module docstring)."""

    log: object

    def advance(self, *args) -> tuple:
        """heural.sim.episode.loop.advance(*args): the motion may do in the same compiled call what of it is compiled."""

    def place(self, j: int, cell: int, t: int) -> None:
        """Robot j stands on `cell` from step t on (episode start)."""

    def start_leg(self, j: int, state: int, goal: int, t: int) -> bool:
        """Robot j heads for `goal` in RobotState `state` from step t, when the queues let it;
        whether it set off (if not, it waits, parked, until woken)."""

    def leg_end(self, j: int) -> tuple[int, int]:
        """(step, moves) at the end of robot j's leg under way: as planned, or as expected from where it stands."""

    def wake(self, j: int, t: int) -> None:
        """Let waiting robot j try its leg again at step t (NONE: nobody)."""

    def join_dock(self, k: int, j: int) -> None:
        """Robot j queues for dock k (it heads there when it is the queue's head)."""

    def leave_dock(self, k: int) -> int:
        """The head of dock k's queue has charged and leaves it; returns the next robot in it, or NONE."""

    def next_step(self, t: int, event: int) -> int:
        """The step after t at which robots must next be looked at, given the next event's step (NONE: none)."""

    def move(self, t: int, until: int) -> None:
        """Robots move on from step t to step `until` (the observer has taken the steps before it)."""


class MotionSetup(Protocol):
    """What a motion reads of the run's `Setup`, shared by every episode and fork (module docstring)."""

    @property
    def layout(self) -> Layout: ...

    @property
    def distances(self) -> DistanceTable: ...

    @property
    def params(self) -> SimParams: ...

    @property
    def planner(self) -> Planner:
        """Space-time A*'s planner, which `Traffic` plans every leg with."""

    @property
    def solver(self) -> Solver:
        """The step-wise solver with no robots yet, which each `Stepwise` episode forks."""
