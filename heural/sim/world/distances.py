"""Static shortest-path distances d(a, b) between free cells, looked up in O(1) (docs/model.md, The world).

d is the paper's "A* distance": the allocator's completion estimates, the charging check and
space-time A*'s heuristic all read it, so it is computed once per layout. While the all-pairs
table fits in `max_bytes` (uint16, n x n over free cells; about 65 MB for the 5,699-cell
Moving AI warehouse) it is built eagerly; beyond that, per-goal BFS rows are computed on
demand and kept in a least-recently-used cache of the same byte budget.
"""

from __future__ import annotations

from collections import OrderedDict

import numba
import numpy as np

from heural.errors import ConfigError
from heural.planning.astar import UNREACHABLE
from heural.sim.world.grid import Grid


@numba.njit(cache=True)
def bfs_row(neighbors, goal, out):
    """Fill `out[a]` with the number of moves from free cell a to `goal` (UNREACHABLE if none)."""
    out[:] = UNREACHABLE
    queue = np.empty(neighbors.shape[0], dtype=np.int32)
    queue[0] = goal
    out[goal] = 0
    head, tail = 0, 1
    while head < tail:
        cell = queue[head]
        head += 1
        step = out[cell] + 1
        for k in range(neighbors.shape[1]):
            nxt = neighbors[cell, k]
            if nxt >= 0 and out[nxt] == UNREACHABLE:
                out[nxt] = step
                queue[tail] = nxt
                tail += 1


@numba.njit(cache=True)
def bfs_rows(neighbors, goals):
    """rows[i] = d(., goals[i]), by breadth-first search: the distances of a map too large for the
    all-pairs table (which is then empty), for compiled callers (the episode loop)."""
    rows = np.empty((goals.shape[0], neighbors.shape[0]), dtype=np.uint16)
    for i in range(goals.shape[0]):
        bfs_row(neighbors, goals[i], rows[i])
    return rows


@numba.njit(cache=True)
def d_or_bfs(table, neighbors, a, goal):
    """d(a, goal): from the all-pairs table, or by breadth-first search where the table is empty."""
    if table.shape[0]:
        return np.int64(table[goal, a])
    return np.int64(bfs_rows(neighbors, np.array([goal]))[0, a])


@numba.njit(cache=True)
def _all_pairs(neighbors, table):
    for goal in range(neighbors.shape[0]):
        bfs_row(neighbors, goal, table[goal])


class DistanceTable:
    """d(a, b): static shortest-path length between free cells, O(1).

    The grid is undirected, so row(goal)[a] = d(a, goal) = d(goal, a). Rows are read-only
    views (never copies), so reading one in a hot loop costs nothing.
    """

    def __init__(self, grid: Grid, max_bytes: int = 512 * 2**20):
        self.grid = grid
        n = grid.n_free
        if n > UNREACHABLE:
            raise ConfigError(f"distances: the map has {n} free cells, uint16 distances allow at most {UNREACHABLE}")
        if n * n * 2 <= max_bytes:
            self._table = np.empty((n, n), dtype=np.uint16)
            _all_pairs(self.grid.neighbors, self._table)
            self._table.flags.writeable = False
        else:
            self._table = None
            self._rows: OrderedDict[int, np.ndarray] = OrderedDict()
            self._max_rows = max(1, max_bytes // (2 * n))

    @property
    def all_pairs(self) -> bool:
        return self._table is not None

    def row(self, goal: int) -> np.ndarray:
        """uint16 [n]: the distance from every free cell to `goal`."""
        if self._table is not None:
            return self._table[goal]
        goal = int(goal)
        row = self._rows.get(goal)
        if row is not None:
            self._rows.move_to_end(goal)
            return row
        if not 0 <= goal < self.grid.n_free:
            raise IndexError(f"distances: goal {goal} is not a free-cell index (0..{self.grid.n_free - 1})")
        row = np.empty(self.grid.n_free, dtype=np.uint16)
        bfs_row(self.grid.neighbors, goal, row)
        row.flags.writeable = False
        self._rows[goal] = row
        if len(self._rows) > self._max_rows:
            self._rows.popitem(last=False)
        return row

    def rows_for(self, goals: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(rows, index) with rows[index[i]] = row(goals[i]): for a numba kernel, without copies
        when the whole table is there."""
        if self._table is not None:
            return self._table, goals
        return np.stack([self.row(int(g)) for g in goals]), np.arange(len(goals))

    def pairs(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """int64 [len(a)]: d(a[i], b[i]) for each i."""
        if self._table is not None:
            return self._table[b, a].astype(np.int64)
        return np.array([self.row(int(y))[x] for x, y in zip(a, b)], dtype=np.int64)

    def diameter(self, cells: np.ndarray) -> int:
        """The largest distance between two of `cells` (a connected set of free cells)."""
        if self._table is not None:
            return int(self._table[np.ix_(cells, cells)].max())
        return max(int(self.row(int(c))[cells].max()) for c in cells)

    def d(self, a: int, b: int) -> int:
        if self._table is not None:
            return int(self._table[b, a])
        return int(self.row(b)[a])
