"""The reservation table: which robot stands on which cell at which step.

Vertex entries live in a ring of `ring` time slots: slot `t % ring` of a cell holds the
absolute step it was written for and the robot, so an entry is valid only when its tag
equals `t` and old entries never need clearing. Edge (swap) conflicts are read off the
same entries: robot k blocks the move u -> v over t -> t + 1 when k stands on v at t and
on u at t + 1. A robot at the end of its plan *holds* its cell from `hold_from` on,
indefinitely, and `last[c]` keeps the last step any plan reserves cell c, so that a
robot parks only where nobody will pass later (the goal-hold rule).
"""

import numpy as np
from numba import njit

NO_HOLD = np.iinfo(np.int32).max


class ReservationTable:
    """Vertex entries per (step, cell), holds of parked robots, and each cell's last reservation."""

    def __init__(self, n_cells: int, ring: int = 1024):
        if ring & (ring - 1):
            raise ValueError(f"ring must be a power of two, got {ring}")
        self.ring = ring
        # Packed so that a numba call takes two arrays, not five: res = (tag, robot) per
        # (slot, cell); cells = (hold_from, hold_robot, last) per cell.
        self.res = np.full((2, ring, n_cells), -1, dtype=np.int32)
        self.cells = np.full((3, n_cells), -1, dtype=np.int32)
        self.cells[0] = NO_HOLD
        self.tag, self.robot = self.res
        self.hold_from, self.hold_robot, self.last = self.cells

    def reserve(self, robot: int, t0: int, path: np.ndarray, undoable: bool = False) -> tuple | None:
        """Reserve `path[k]` for `robot` at step `t0 + k`: it leaves its hold on `path[0]` and
        then holds its last cell. With `undoable`, returns what `undo` needs to take it back."""
        token = None
        if undoable:
            start, goal = int(path[0]), int(path[-1])
            token = (robot, t0, path, self.last[path].copy(), self.cells[:, start].copy(),
                     self.cells[:, goal].copy())
        _reserve(self.res, self.cells, robot, t0, path)
        return token

    def undo(self, token: tuple) -> None:
        """Take back a reservation, the latest not yet undone (undo in reverse order)."""
        robot, t0, path, last, start_cells, goal_cells = token
        _unreserve(self.res, robot, t0, path)
        self.last[path] = last
        self.cells[:, int(path[-1])] = goal_cells
        self.cells[:, int(path[0])] = start_cells

    def hold(self, robot: int, cell: int, t: int) -> None:
        self.hold_from[cell] = t
        self.hold_robot[cell] = robot

    def vertex_blocked(self, cell: int, t: int, robot: int) -> bool:
        """Whether another robot stands on `cell` at step `t` (by plan or by hold)."""
        return bool(_vertex_blocked(self.res, self.cells, _NONE_MOVABLE, ALWAYS, cell, t, robot))

    def edge_blocked(self, u: int, v: int, t: int, robot: int) -> bool:
        """Whether the move u -> v over t -> t + 1 swaps cells with another robot."""
        return bool(_edge_blocked(self.res, u, v, t, robot))


_NONE_MOVABLE = np.zeros(1, dtype=np.bool_)
# `movable_until` for a search that respects every hold.
ALWAYS = np.iinfo(np.int32).max


@njit(cache=True)
def _reserve(res, cells, robot, t0, path):
    """Release the robot's hold on path[0], write the path's entries, hold path[-1]."""
    start = path[0]
    if cells[1, start] == robot:
        cells[0, start] = NO_HOLD
        cells[1, start] = -1
    mask = res.shape[1] - 1
    for k in range(path.shape[0]):
        c = path[k]
        t = t0 + k
        res[0, t & mask, c] = t
        res[1, t & mask, c] = robot
        if t > cells[2, c]:
            cells[2, c] = t
    cells[0, path[-1]] = t0 + path.shape[0] - 1
    cells[1, path[-1]] = robot


@njit(cache=True)
def _unreserve(res, robot, t0, path):
    mask = res.shape[1] - 1
    for k in range(path.shape[0]):
        c = path[k]
        t = t0 + k
        if res[0, t & mask, c] == t and res[1, t & mask, c] == robot:
            res[0, t & mask, c] = -1
            res[1, t & mask, c] = -1


@njit(cache=True, inline="always")
def _vertex_blocked(res, cells, movable, movable_until, cell, t, robot):
    """Another robot's plan or hold covers (cell, t). A hold of a robot flagged in `movable`
    counts only up to step `movable_until`: after that, the robot can have been sent aside."""
    s = t & (res.shape[1] - 1)
    if res[0, s, cell] == t and res[1, s, cell] != robot:
        return True
    k = cells[1, cell]
    if k >= 0 and k != robot and cells[0, cell] <= t:
        if not (t > movable_until and movable[k]):
            return True
    return False


@njit(cache=True, inline="always")
def _edge_blocked(res, u, v, t, robot):
    mask = res.shape[1] - 1
    s = t & mask
    if res[0, s, v] != t:
        return False
    k = res[1, s, v]
    if k == robot:
        return False
    s1 = (t + 1) & mask
    return res[0, s1, u] == t + 1 and res[1, s1, u] == k
