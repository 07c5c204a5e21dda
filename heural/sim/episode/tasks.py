"""An episode's tasks as arrays: when each arrives, its origin and destination cells, when it was started.

Task ids are row numbers, sorted by t_gen (a dataset's order). The arrays are read-only
during an episode but for `started` (`start`), so a fork shares them and copies `started`; a fork
that knows less of the future keeps fewer tasks (`keep`) or redraws those not yet in the
look-ahead (`redraw`).
"""

import numpy as np
from numba import njit

from heural.sim.episode import parts
from heural.sim.episode.parts import Part

NONE = -1


# The rows of `Tasks.fixed`.
T_GEN, ORIGIN, DEST, CARRY = range(4)


class Tasks(Part):
    """t_gen, origin and destination (free-cell indices) per task id, d(origin, destination), and the
    step each was started.

    The four read-only fields are the rows of one block, `fixed` (heural.sim.episode.parts, ROWS):
    t_gen (sorted), origin, dest and carry (d(origin, destination), the loaded part of the task),
    int64 [n] each; `started` is int64 [n]."""

    ARRAYS = ("started",)
    FROZEN = ("fixed",)
    ROWS = {"fixed": ("t_gen", "origin", "dest", "carry")}

    def __init__(self, t_gen, origin, dest, carry, started):
        self.fixed = np.stack([np.asarray(a, dtype=np.int64) for a in (t_gen, origin, dest, carry)])
        self.started = np.asarray(started, dtype=np.int64)
        parts.set_rows(self)

    @classmethod
    def of(cls, dataset, grid, distances) -> "Tasks":
        """The tasks of a `heural.sim.world.datasets.Dataset` on `grid`."""
        frame = dataset.tasks
        origin = grid.cell_of[frame["oy"].to_numpy(), frame["ox"].to_numpy()].astype(np.int64)
        dest = grid.cell_of[frame["dy"].to_numpy(), frame["dx"].to_numpy()].astype(np.int64)
        return cls(frame["t_gen"].to_numpy(np.int64), origin, dest, distances.pairs(origin, dest),
                   np.zeros(len(frame), dtype=np.int64))

    def __len__(self) -> int:
        return len(self.t_gen)

    def arrival(self, i: int) -> int:
        """The step task i arrives (its t_gen); NONE if there is no task i (i is past the last)."""
        return int(self.t_gen[i]) if i < len(self.t_gen) else NONE

    def arrived(self, t: int) -> int:
        """How many tasks have arrived by step t (t_gen <= t)."""
        return int(np.searchsorted(self.t_gen, t, side="right"))

    @classmethod
    def empty(cls) -> "Tasks":
        """No tasks: what a restored episode loads its tasks into."""
        return cls(*(np.zeros(0, dtype=np.int64) for _ in range(5)))

    def start(self, task: int, t: int) -> None:
        """`task` was started at step t."""
        start(self.started, task, t)

    def keep(self, n: int) -> None:
        """Only the first n tasks exist (a contiguous block, so compiled calls see one array type)."""
        self.fixed, self.started = self.fixed[:, :n].copy(), self.started[:n]
        parts.set_rows(self)

    def redraw(self, head: int, drawn, distances) -> None:
        """Replace the tasks from id `head` on by `drawn` = (t_gen, origin, dest), as many as it holds
        (sorted t_gen); they start no earlier than the last task kept, so t_gen stays sorted."""
        t_gen, origin, dest = drawn
        floor = self.t_gen[head - 1] if head else 0
        t_gen = np.concatenate([self.t_gen[:head], np.maximum(np.asarray(t_gen, dtype=np.int64), floor)])
        origin = np.concatenate([self.origin[:head], np.asarray(origin, dtype=np.int64)])
        dest = np.concatenate([self.dest[:head], np.asarray(dest, dtype=np.int64)])
        carry = np.concatenate([self.carry[:head], distances.pairs(origin[head:], dest[head:])])
        started = np.concatenate([self.started[:head], np.zeros(len(t_gen) - head, dtype=np.int64)])
        self.__init__(t_gen, origin, dest, carry, started)


@njit(cache=True)
def start(started, task, t):
    """`task` was started at step t."""
    started[task] = t


@njit(cache=True)
def arrival(t_gen, i):
    """The step task i arrives; NONE if there is no task i (i is past the last)."""
    return t_gen[i] if i < t_gen.shape[0] else NONE


@njit(cache=True)
def arrived(t_gen, t):
    """How many tasks have arrived by step t (t_gen <= t)."""
    return np.searchsorted(t_gen, t, side="right")
