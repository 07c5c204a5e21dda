"""The reservation table: which robot stands on which cell at which step.

Vertex entries live in a ring of `ring` time slots: slot `t % ring` of a cell holds a stamp of
the absolute step it was written for, and the robot, so an entry is valid only when its stamp
is `base + t` and old entries never need clearing. Edge (swap) conflicts are read off the
same entries: robot k blocks the move u -> v over t -> t + 1 when k stands on v at t and on u
at t + 1. A robot at the end of its plan *holds* its cell from `hold_from` on, indefinitely,
and `last[c]` keeps the last step any plan reserves cell c, so that a robot parks only where
nobody will pass later (the goal-hold rule). No valid entry of cell c lies after `last[c]`
(undo takes entries back with it), so a look-up past it needs no read of the ring.

Every query and every new entry is at a step no earlier than now, and everything reserved
from now on belongs to a plan still under way. So the table of a running episode is
determined by the per-cell arrays (`cells`) and the plans under way: `rebuilt` makes an
independent table from exactly these, which is what forking or restoring an episode needs,
without copying the ring. Rings are recycled through a pool, and each table stamps its
entries with a `base` of its own (a fresh generation in the high 32 bits), so a recycled
ring's old entries are never valid and nothing needs clearing.

Three questions to the table are shared by the planner and the simulator's compiled leg start
(heural.sim.motion.traffic): who holds a goal and cannot move (`held_by`), a leg extended by a
service on its goal (`extended`), and how much of a path a robot follows on the charge it has,
stopping only on a cell it may hold from then on (`last_stop`: a stopped robot must be in no
plan's way, and plans already made are not revised).
"""

import itertools
import weakref

import numpy as np
from numba import njit

NO_HOLD = np.iinfo(np.int32).max
# `movable_until` for a search that respects every hold.
ALWAYS = np.iinfo(np.int32).max

_generations = itertools.count(1)
# Free (stamp, owner) ring pairs by (ring, n_cells), handed back when their table is collected.
_pool: dict[tuple[int, int], list[tuple[np.ndarray, np.ndarray]]] = {}


def _acquire(ring: int, n_cells: int) -> tuple[np.ndarray, np.ndarray]:
    free = _pool.setdefault((ring, n_cells), [])
    if free:
        return free.pop()
    # Zeroed pages cost nothing until written, and stamp 0 is never valid (bases start at 2^32).
    return np.zeros((ring, n_cells), dtype=np.int64), np.zeros((ring, n_cells), dtype=np.int32)


class ReservationTable:
    """Vertex entries per (step, cell), holds of parked robots, and each cell's last reservation."""

    def __init__(self, n_cells: int, ring: int, cells: np.ndarray | None = None):
        """An empty table over `n_cells` cells, or (`rebuilt`) one with a copy of another's per-cell arrays."""
        if ring & (ring - 1):
            raise ValueError(f"ring must be a power of two, got {ring}")
        self.ring = ring
        self.base = next(_generations) << 32
        self.stamp, self.owner = _acquire(ring, n_cells)
        weakref.finalize(self, _pool[(ring, n_cells)].append, (self.stamp, self.owner))
        # Packed so that a numba call takes one array, not three: (hold_from, hold_robot, last) per cell.
        if cells is None:
            cells = np.full((3, n_cells), -1, dtype=np.int32)
            cells[0] = NO_HOLD
        else:
            cells = cells.copy()
        self.cells = cells
        self.hold_from, self.hold_robot, self.last = self.cells

    @classmethod
    def rebuilt(cls, cells: np.ndarray, ring: int, t0: np.ndarray, lengths: np.ndarray,
                paths: np.ndarray) -> "ReservationTable":
        """A table with per-cell arrays `cells` and the plans under way: robot j's `paths[j, :lengths[j]]`
        from step t0[j] (none where lengths[j] is 0): the same answers as the table it was taken from,
        for every step from now on."""
        table = cls(cells.shape[1], ring, cells)
        _write_plans(table.stamp, table.owner, table.base, t0, lengths, paths)
        return table

    def reserve(self, robot: int, t0: int, path: np.ndarray, undoable: bool = False) -> tuple | None:
        """Reserve `path[k]` for `robot` at step `t0 + k`: it leaves its hold on `path[0]` and
        then holds its last cell. With `undoable`, returns what `undo` needs to take it back."""
        token = None
        if undoable:
            start, goal = int(path[0]), int(path[-1])
            token = (robot, t0, path, self.last[path].copy(), self.cells[:, start].copy(),
                     self.cells[:, goal].copy())
        _reserve(self.stamp, self.owner, self.base, self.cells, robot, t0, path)
        return token

    def undo(self, token: tuple) -> None:
        """Take back a reservation, the latest not yet undone (undo in reverse order)."""
        robot, t0, path, last, start_cells, goal_cells = token
        _unreserve(self.stamp, self.owner, self.base, robot, t0, path)
        self.last[path] = last
        self.cells[:, int(path[-1])] = goal_cells
        self.cells[:, int(path[0])] = start_cells

    def valid(self) -> np.ndarray:
        """bool [ring, n_cells]: the ring entries that belong to this table (its generation)."""
        return (self.stamp >> 32) == (self.base >> 32)

    def hold(self, robot: int, cell: int, t: int) -> None:
        self.hold_from[cell] = t
        self.hold_robot[cell] = robot

    def vertex_blocked(self, cell: int, t: int, robot: int) -> bool:
        """Whether another robot stands on `cell` at step `t` (by plan or by hold)."""
        return bool(_vertex_blocked(self.stamp, self.owner, self.base, self.cells, _NONE_MOVABLE, ALWAYS,
                                    cell, t, robot))

    def edge_blocked(self, u: int, v: int, t: int, robot: int) -> bool:
        """Whether the move u -> v over t -> t + 1 swaps cells with another robot."""
        return bool(_edge_blocked(self.stamp, self.owner, self.base, self.cells, u, v, t, robot))


_NONE_MOVABLE = np.zeros(1, dtype=np.bool_)


@njit(cache=True)
def _write(stamp, owner, base, robot, t0, path):
    mask = stamp.shape[0] - 1
    for k in range(path.shape[0]):
        t = t0 + k
        stamp[t & mask, path[k]] = base + t
        owner[t & mask, path[k]] = robot


@njit(cache=True)
def _write_plans(stamp, owner, base, t0, lengths, paths):
    """`_write` of every robot's plan, robot j's being paths[j, :lengths[j]] from step t0[j]."""
    for j in range(lengths.shape[0]):
        if lengths[j]:
            _write(stamp, owner, base, j, t0[j], paths[j, :lengths[j]])


@njit(cache=True)
def _reserve(stamp, owner, base, cells, robot, t0, path):
    """Release the robot's hold on path[0], write the path's entries, hold path[-1]."""
    start = path[0]
    if cells[1, start] == robot:
        cells[0, start] = NO_HOLD
        cells[1, start] = -1
    _write(stamp, owner, base, robot, t0, path)
    for k in range(path.shape[0]):
        if t0 + k > cells[2, path[k]]:
            cells[2, path[k]] = t0 + k
    cells[0, path[-1]] = t0 + path.shape[0] - 1
    cells[1, path[-1]] = robot


@njit(cache=True)
def _unreserve(stamp, owner, base, robot, t0, path):
    mask = stamp.shape[0] - 1
    for k in range(path.shape[0]):
        c = path[k]
        t = t0 + k
        if stamp[t & mask, c] == base + t and owner[t & mask, c] == robot:
            stamp[t & mask, c] = 0


@njit(cache=True, inline="always")
def _vertex_blocked(stamp, owner, base, cells, movable, movable_until, cell, t, robot):
    """Another robot's plan or hold covers (cell, t). A hold of a robot flagged in `movable`
    counts only up to step `movable_until`: after that, the robot can have been sent aside.

    No plan reserves `cell` after `last[cell]`, so past it the ring is not read: most cells
    have no plan ahead, and the per-cell arrays stay in cache where the ring does not."""
    if t <= cells[2, cell]:
        s = t & (stamp.shape[0] - 1)
        if stamp[s, cell] == base + t and owner[s, cell] != robot:
            return True
    k = cells[1, cell]
    if k >= 0 and k != robot and cells[0, cell] <= t:
        if not (t > movable_until and movable[k]):
            return True
    return False


@njit(cache=True, inline="always")
def _edge_blocked(stamp, owner, base, cells, u, v, t, robot):
    """Another robot stands on v at t and on u at t + 1 (read only where a plan reserves v at t)."""
    if t > cells[2, v]:
        return False
    mask = stamp.shape[0] - 1
    s = t & mask
    if stamp[s, v] != base + t:
        return False
    k = owner[s, v]
    if k == robot:
        return False
    s1 = (t + 1) & mask
    return stamp[s1, u] == base + t + 1 and owner[s1, u] == k


@njit(cache=True)
def last_stop(stamp, owner, base, cells, robot, t0, path, moves):
    """How much of `path` (from step t0, not reserved) a robot with `moves` moves left can follow: all of
    it if the path makes no more moves; else up to the latest step before its (moves + 1)-th move at
    whose cell it may stay from then on, there being no other robot's plan on that cell later and no
    other robot's hold on it (a stopped robot would stand in their way). At worst that is its start,
    which it holds: the length 1."""
    n = path.shape[0]
    made, k = 0, 0
    while k + 1 < n and (path[k + 1] == path[k] or made < moves):
        made += path[k + 1] != path[k]
        k += 1
    if k == n - 1:
        return n
    mask = stamp.shape[0] - 1
    while k > 0:
        c, t = path[k], t0 + k
        safe = cells[1, c] < 0 or cells[1, c] == robot
        for s in range(t + 1, min(np.int64(cells[2, c]), t + mask) + 1):
            if not safe:
                break
            safe = not (stamp[s & mask, c] == base + s and owner[s & mask, c] != robot)
        if safe:
            break
        k -= 1
    return k + 1


@njit(cache=True)
def held_by(cells, movable, robot, goal):
    """The robot that holds `goal` and cannot be moved (on its way there, or charging on it), or -1:
    then no plan to `goal` can succeed until it moves (`cells` the table's per-cell arrays)."""
    holder = cells[1, goal]
    if holder >= 0 and holder != robot and not movable[holder]:
        return holder
    return -1


@njit(cache=True)
def extended(stamp, owner, base, cells, robot, t0, path, steps):
    """The path (from step t0) with the robot staying `steps` more steps on its goal, those reserved
    (`Planner.extend`)."""
    n = path.shape[0]
    out = np.empty(n + steps, dtype=path.dtype)
    out[:n] = path
    out[n:] = path[n - 1]
    _reserve(stamp, owner, base, cells, robot, t0 + n - 1, out[n - 1:])
    return out
