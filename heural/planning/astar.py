"""Space-time A* over states (cell, t), compiled with numba.

The search knows nothing of robots: it asks the reservation table whether a state or a
move is blocked. Every action (a move or a wait) costs one step, so g = t - t0 and each
state is pushed at most once. The heuristic is `h = max(d(cell, goal), earliest - t)`,
where `earliest` is the first step the robot may park on its goal (after the last
reservation of that cell): it stays admissible and consistent, and it stops the search
from flooding the space-time cone while it waits for a goal to clear. Ties on f go to
the deeper state, then to the heap's fixed order: no randomness.
"""

import numpy as np
from numba import njit

from heural.planning.reservation import ALWAYS, _edge_blocked, _vertex_blocked

UNREACHABLE = 65535
_G_BITS = 20
_G_MAX = (1 << _G_BITS) - 1


class SearchSpace:
    """Scratch buffers for space-time A*, allocated once per map and reused by every search."""

    def __init__(self, n_cells: int, ring: int, max_expansions: int):
        # (seen stamp, parent cell) per (relative step, cell); (key, cell, t) per heap entry.
        self.scratch = np.zeros((2, ring, n_cells), dtype=np.int32)
        self.heap = np.zeros((3, 5 * max_expansions + 8), dtype=np.int64)
        self.path = np.zeros(ring, dtype=np.int32)
        self.max_expansions = max_expansions
        self.mark = 0

    def next_mark(self) -> int:
        """A fresh stamp: states seen by earlier searches then count as unseen, with no clearing."""
        self.mark += 1
        if self.mark == np.iinfo(np.int32).max:
            self.scratch[0] = 0
            self.mark = 1
        return self.mark


@njit(cache=True, inline="always")
def _push(heap, size, key, cell, t):
    i = size
    while i > 0:
        p = (i - 1) >> 1
        if heap[0, p] <= key:
            break
        heap[0, i] = heap[0, p]
        heap[1, i] = heap[1, p]
        heap[2, i] = heap[2, p]
        i = p
    heap[0, i] = key
    heap[1, i] = cell
    heap[2, i] = t
    return size + 1


@njit(cache=True, inline="always")
def _pop(heap, size):
    size -= 1
    key = heap[0, size]
    cell = heap[1, size]
    t = heap[2, size]
    i = 0
    while True:
        c = 2 * i + 1
        if c >= size:
            break
        if c + 1 < size and heap[0, c + 1] < heap[0, c]:
            c += 1
        if heap[0, c] >= key:
            break
        heap[0, i] = heap[0, c]
        heap[1, i] = heap[1, c]
        heap[2, i] = heap[2, c]
        i = c
    heap[0, i] = key
    heap[1, i] = cell
    heap[2, i] = t
    return size


@njit(cache=True)
def space_time_astar(neighbors, h, res, cells, movable, movable_until, robot, start, goal,
                     t0, horizon, max_expansions, mark, scratch, heap, path):
    """Shortest collision-free path from `start` at step `t0` to a safe stop on `goal`.

    `h[c]` is d(c, goal); `res` and `cells` are the ReservationTable's packed arrays. The
    robot may stop on `goal` only at a step after `last[goal]`
    and only if no other robot holds it, so that it can stay there indefinitely. Holds of
    robots flagged in `movable` count only up to step `movable_until` (ALWAYS: they always
    count): the caller uses that to plan through parked robots it will then send aside,
    giving them a few steps to clear the way. Returns the number of cells
    written to `path` (the cell at t0, t0 + 1, ...), -1 if there is no path within
    `horizon` steps, -2 if the search gave up after `max_expansions` expansions.
    """
    k = cells[1, goal]
    if k >= 0 and k != robot and not (movable[k] and movable_until < ALWAYS):
        return -1
    if h[start] == UNREACHABLE:
        return -1
    seen = scratch[0]
    parent = scratch[1]
    earliest = max(t0, cells[2, goal] + 1)
    f0 = max(np.int64(h[start]), np.int64(earliest - t0))
    seen[0, start] = mark
    size = _push(heap, 0, (f0 << _G_BITS) | _G_MAX, start, t0)
    expansions = 0
    while size > 0:
        cell = heap[1, 0]
        t = heap[2, 0]
        size = _pop(heap, size)
        if cell == goal and t >= earliest:
            n = t - t0 + 1
            c = cell
            for g in range(n - 1, -1, -1):
                path[g] = c
                c = parent[g, c]
            return n
        expansions += 1
        if expansions > max_expansions:
            return -2
        g1 = t + 1 - t0
        if g1 > horizon:
            continue
        for m in range(5):
            v = cell if m == 4 else neighbors[cell, m]
            if v < 0 or h[v] == UNREACHABLE or seen[g1, v] == mark:
                continue
            if _vertex_blocked(res, cells, movable, movable_until, v, t + 1, robot):
                continue
            if v != cell and _edge_blocked(res, cell, v, t, robot):
                continue
            seen[g1, v] = mark
            parent[g1, v] = cell
            f = g1 + max(np.int64(h[v]), np.int64(earliest - t - 1))
            size = _push(heap, size, (f << _G_BITS) | (_G_MAX - g1), v, t + 1)
    return -1
