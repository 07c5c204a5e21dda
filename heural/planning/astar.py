"""Space-time A* over states (cell, t), compiled with numba.

The search knows nothing of robots: it asks the reservation table whether a state or a
move is blocked. Every action (a move or a wait) costs one step, so g = t - t0 and each
state is pushed at most once. The heuristic is `h = max(d(cell, goal), earliest - t)`,
where `earliest` is the first step the robot may park on its goal (after the last
reservation of that cell): it stays admissible and consistent, and it stops the search
from flooding the space-time cone while it waits for a goal to clear. The open list is a
bucket per f value; ties on f go to the state pushed last: no randomness.

Most searches push a few hundred states, so their scratch space is kept small enough to stay
in cache: the states pushed live in one array of nodes (each with its parent node, from which
the path is read back), and the set of (g, cell) already pushed is a small open-addressing
index of node numbers, cleared at the start of each search. A search that outgrows it moves to
a dense (g, cell) table of stamps, as large as the ring, where a state counts as seen when its
stamp is that search's: nothing needs clearing there either.
"""

import numpy as np
from numba import njit

from heural.planning.reservation import ALWAYS, _edge_blocked, _vertex_blocked

# d(cell, goal) where no path joins them: the distance rows' sentinel (heural.sim.world.distances).
UNREACHABLE = 65535
# The small seen-state index: 2^10 slots (4 KiB), for up to 512 states.
_INDEX_BITS = 10
_INDEX_STATES = 1 << (_INDEX_BITS - 1)
_MARK_MAX = int(np.iinfo(np.int32).max)
# Fibonacci hashing's multiplier (2^64 / golden ratio), as a signed 64-bit integer.
_GOLDEN = -7046029254386353131
# Columns of `nodes`: the next node in its bucket, the node it was pushed from, its cell and g.
_NEXT, _PARENT, _CELL, _G = 0, 1, 2, 3


class SearchSpace:
    """Scratch buffers for space-time A*, allocated once per map and reused by every search."""

    def __init__(self, n_cells: int, ring: int, max_expansions: int):
        # Each expansion pushes at most 5 states.
        self.nodes = np.zeros((5 * max_expansions + 8, 4), dtype=np.int32)
        self.index = np.full(1 << _INDEX_BITS, -1, dtype=np.int32)
        # The dense table's stamps, and the stamp of the last search that moved to it.
        self.seen = np.zeros((ring, n_cells), dtype=np.int32)
        self.mark = np.zeros(1, dtype=np.int32)
        # The first node per f bucket, f - f0 being at most 2 x the horizon.
        self.buckets = np.zeros(2 * ring + 2, dtype=np.int32)
        self.path = np.zeros(ring, dtype=np.int32)
        self.max_expansions = max_expansions


@njit(cache=True, inline="always")
def _find(index, nodes, g, cell):
    """The small index's slot for state (g, cell): where its node number is, or the empty slot
    (-1) it would take; linear probing from its Fibonacci hash."""
    mask = (1 << _INDEX_BITS) - 1
    s = (((np.int64(g) << 32) | np.int64(cell)) * _GOLDEN >> (64 - _INDEX_BITS)) & mask
    while True:
        n = index[s]
        if n < 0 or (nodes[n, _CELL] == cell and nodes[n, _G] == g):
            return s
        s = (s + 1) & mask


@njit(cache=True)
def _to_dense(seen, mark, nodes, n_nodes):
    """Move a search's first `n_nodes` states to the dense table under a fresh stamp; returns it."""
    mark[0] += 1
    if mark[0] == _MARK_MAX:
        seen[:] = 0
        mark[0] = 1
    for n in range(n_nodes):
        seen[nodes[n, _G], nodes[n, _CELL]] = mark[0]
    return mark[0]


@njit(cache=True)
def space_time_astar(neighbors, h, stamp, owner, base, cells, movable, movable_until, robot, start, goal,
                     t0, horizon, max_expansions, nodes, index, seen, mark, buckets, path):
    """Shortest collision-free path from `start` at step `t0` to a safe stop on `goal`.

    `h[c]` is d(c, goal); `stamp`, `owner`, `base` and `cells` are the ReservationTable's. The
    robot may stop on `goal` only at a step after `last[goal]`
    and only if no other robot holds it, so that it can stay there indefinitely. Holds of
    robots flagged in `movable` count only up to step `movable_until` (ALWAYS: they always
    count): the caller uses that to plan through parked robots it will then send aside,
    giving them a few steps to clear the way. `nodes`, `index`, `seen`, `mark`, `buckets` and
    `path` are a SearchSpace's. Returns the number of cells written to `path` (the cell at t0, t0 + 1,
    ...), -1 if there is no path within `horizon` steps, -2 if the search gave up after
    `max_expansions` expansions.
    """
    k = cells[1, goal]
    if k >= 0 and k != robot and not (movable[k] and movable_until < ALWAYS):
        return -1
    if h[start] == UNREACHABLE:
        return -1
    earliest = max(t0, cells[2, goal] + 1)
    f0 = max(np.int64(h[start]), np.int64(earliest - t0))
    index[:] = -1
    nodes[0, _NEXT], nodes[0, _PARENT], nodes[0, _CELL], nodes[0, _G] = -1, -1, start, 0
    index[_find(index, nodes, 0, start)] = 0
    n_nodes = 1
    dense = 0  # the dense table's stamp once the search has moved there
    # Open list: one LIFO stack per f (f never drops along a path, h being consistent), so
    # ties go to the state pushed last, the deepest one. Buckets above `top` are unused yet.
    buckets[0] = 0
    top = 0
    fb = 0
    expansions = 0
    while True:
        while fb <= top and buckets[fb] < 0:
            fb += 1
        if fb > top:
            return -1
        node = buckets[fb]
        buckets[fb] = nodes[node, _NEXT]
        cell = nodes[node, _CELL]
        g = nodes[node, _G]
        t = t0 + g
        if cell == goal and t >= earliest:
            for i in range(g, -1, -1):
                path[i] = nodes[node, _CELL]
                node = nodes[node, _PARENT]
            return g + 1
        expansions += 1
        if expansions > max_expansions:
            return -2
        g1 = g + 1
        if g1 > horizon:
            continue
        if not dense and n_nodes + 5 > _INDEX_STATES:
            dense = _to_dense(seen, mark, nodes, n_nodes)
        for m in range(5):
            v = cell if m == 4 else neighbors[cell, m]
            if v < 0 or h[v] == UNREACHABLE:
                continue
            if dense:
                if seen[g1, v] == dense:
                    continue
            else:
                s = _find(index, nodes, g1, v)
                if index[s] >= 0:
                    continue
            if _vertex_blocked(stamp, owner, base, cells, movable, movable_until, v, t + 1, robot):
                continue
            if v != cell and _edge_blocked(stamp, owner, base, cells, cell, v, t, robot):
                continue
            if dense:
                seen[g1, v] = dense
            else:
                index[s] = n_nodes
            b = g1 + max(np.int64(h[v]), np.int64(earliest - t - 1)) - f0
            while top < b:
                top += 1
                buckets[top] = -1
            nodes[n_nodes, _NEXT], nodes[n_nodes, _PARENT], nodes[n_nodes, _CELL], nodes[n_nodes, _G] = (
                buckets[b], node, v, g1)
            buckets[b] = n_nodes
            n_nodes += 1
