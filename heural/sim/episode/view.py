"""What a policy sees when a decision is due: the `DecisionView` protocol and the warehouse's view.

A view is built once per decision and is all that a policy, the agent's observation and the
reward shaping read: the LA's slots with their tasks, the robots' dispatch summaries and
where they stand, and `select_robot`'s estimates for every (slot, robot) pair. It is valid
until the decision is taken. A look-ahead policy may also `fork` the episode from it.

It holds what an online allocator knows at the decision and nothing of how many tasks the
episode has: the stream's length is unknown until it ends (docs/choices.md, "No knowledge of
the episode's length"), and a test fails if a view offers it again.
"""

from dataclasses import dataclass
from functools import cached_property
from typing import Callable, Protocol

import numpy as np

from heural.sim.rules.dispatch import Estimates
from heural.sim.world.grid import Grid
from heural.sim.rules.params import SimParams


@dataclass(frozen=True, eq=False)
class Robots:
    """Every robot now: where it stands and its SOC, and when, where and at what SOC it will be free."""

    cell: np.ndarray      # int64 [N]
    xy: np.ndarray        # int64 [N, 2]
    soc: np.ndarray       # float64 [N]
    free_at: np.ndarray   # int64 [N]
    end_cell: np.ndarray  # int64 [N]
    end_soc: np.ndarray   # float64 [N]


class DecisionView(Protocol):
    """The interface policies are written against (heural.policies.base.Policy.choose)."""

    t: int
    number: int
    slots: np.ndarray
    t_stamp: np.ndarray
    la_size: int
    origin: np.ndarray
    dest: np.ndarray
    estimates: Estimates
    params: SimParams
    grid: Grid

    @property
    def origin_xy(self) -> np.ndarray: ...

    @property
    def dest_xy(self) -> np.ndarray: ...

    @property
    def robots(self) -> Robots: ...

    def fork(self, information: str = "full", sampler=None): ...


@dataclass(frozen=True, eq=False)
class WarehouseView:
    """A decision of a `heural.sim.episode.warehouse.Warehouse` (the DecisionView it builds).

    Slots are the LA in entry order, padded with copies of the oldest task (the paper's rule),
    so slot i is what action i picks. `robots` and the slots' coordinates are computed on
    first use, as a rule needs neither.
    """

    t: int                  # the step of the decision
    number: int             # decisions taken before this one in the episode
    slots: np.ndarray       # int64 [K]: the task id of each slot
    t_stamp: np.ndarray     # int64 [K]: when each slot's task entered the LA
    la_size: int            # real tasks in the LA; slots from here on are copies of slot 0
    origin: np.ndarray      # int64 [K]: free-cell index of each slot's origin
    dest: np.ndarray        # int64 [K]
    estimates: Estimates    # [K, N]: select_robot's estimates
    params: SimParams
    grid: Grid              # the floor: width, height, and (x, y) of every free cell
    _robots: Callable[[], Robots]
    _fork: Callable[..., object] | None = None

    @classmethod
    def of(cls, **fields) -> "WarehouseView":
        """The view with these fields, made without the frozen dataclass's setattr per field (the
        simulator makes one per decision)."""
        view = object.__new__(cls)
        view.__dict__.update(fields)
        return view

    @cached_property
    def origin_xy(self) -> np.ndarray:
        """int [K, 2]: (x, y) of each slot's origin."""
        return self.grid.xy[self.origin]

    @cached_property
    def dest_xy(self) -> np.ndarray:
        return self.grid.xy[self.dest]

    @cached_property
    def robots(self) -> Robots:
        return self._robots()

    def fork(self, information: str = "full", sampler=None):
        """An independent copy of the episode at this decision (heural.sim.episode.warehouse.Warehouse.fork)."""
        if self._fork is None:
            raise RuntimeError("this view's episode cannot be forked")
        return self._fork(information, sampler)
