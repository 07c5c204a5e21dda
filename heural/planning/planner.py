"""Plans one leg at a time against everything already planned (SPEC section 5).

`Planner.plan` is the only way a robot gets a path: space-time A* against the reservation
table; if that fails because parked robots block the way, those robots are sent aside
first (idle robots, and robots waiting after a failed plan, are movable; robots on their
way somewhere and charging robots are not), then the leg is planned again. The caller
(the simulator) owns robot states; the planner owns the reservation table.
"""

from dataclasses import dataclass, field

import numpy as np
from numba import njit

from heural.planning.astar import UNREACHABLE, SearchSpace, space_time_astar
from heural.planning.reservation import ReservationTable


@dataclass
class Leg:
    """A planned path: `cells[k]` is where the robot stands at step `t0 + k`."""

    robot: int
    t0: int
    cells: np.ndarray

    @property
    def t_end(self) -> int:
        return self.t0 + len(self.cells) - 1

    @property
    def moves(self) -> int:
        return int(np.count_nonzero(self.cells[1:] != self.cells[:-1]))


@dataclass
class PlanResult:
    """The planned leg (None if the robot must wait and replan) and the robots sent aside for it.

    `blocked_by` names the robot that holds the goal and cannot be moved (it is on its way
    there, or charging on it), so the caller knows when trying again makes sense.
    """

    leg: Leg | None
    asides: list[Leg] = field(default_factory=list)
    blocked_by: int = -1


class Planner:
    """Space-time A* for every leg, the reservation table they share, and moving robots aside."""

    def __init__(self, neighbors: np.ndarray, distances, n_robots: int, docks: np.ndarray, *,
                 ring: int = 1024, slack: int = 64, max_expansions: int = 200_000, aside_tries: int = 4):
        n = neighbors.shape[0]
        self.neighbors = neighbors
        self.distances = distances
        self.table = ReservationTable(n, ring)
        self.space = SearchSpace(n, ring, max_expansions)
        self.slack = slack
        self.aside_tries = aside_tries
        self.n_robots = n_robots
        self._on_path = np.zeros(n, dtype=np.int32)
        self._is_dock = np.zeros(n, dtype=np.bool_)
        self._is_dock[docks] = True
        self._bfs = np.zeros(n, dtype=np.int32)
        self._bfs_mark = np.zeros(n, dtype=np.int32)
        self._mark = 0
        self.calls = 0

    def place(self, robot: int, cell: int, t: int) -> None:
        """Put an idle robot on `cell` at step `t` (episode start)."""
        self.table.hold(robot, cell, t)

    def plan(self, robot: int, start: int, goal: int, t0: int, movable: np.ndarray) -> PlanResult:
        """Plan `robot` from `start` at step `t0` to a safe stop on `goal`.

        `movable[k]` says robot k is parked and may be sent aside; a robot sent aside is
        cleared in it. On success the leg is reserved; on failure nothing changes for
        `robot` (it keeps holding `start`), though robots may have been sent aside.
        """
        holder = int(self.table.hold_robot[goal])
        if holder >= 0 and holder != robot and not movable[holder]:
            return PlanResult(None, blocked_by=holder)
        leg = self._search(robot, start, goal, t0, movable, ignore_movable=False)
        if leg is not None:
            self._commit(leg)
            return PlanResult(leg)
        probe = self._search(robot, start, goal, t0, movable, ignore_movable=True)
        if probe is None:
            return PlanResult(None)
        asides = []
        for k in self._blockers(probe, movable):
            aside = self._send_aside(k, probe, t0, movable)
            if aside is not None:
                asides.append(aside)
        leg = self._search(robot, start, goal, t0, movable, ignore_movable=False)
        if leg is not None:
            self._commit(leg)
        return PlanResult(leg, asides)

    def _search(self, robot, start, goal, t0, movable, ignore_movable) -> Leg | None:
        self.calls += 1
        h = self.distances.row(goal)
        if h[start] == UNREACHABLE:
            return None
        tb = self.table
        earliest = max(t0, int(tb.last[goal]) + 1)
        horizon = min(max(int(h[start]), earliest - t0) + self.slack, tb.ring - 1)
        sp = self.space
        n = space_time_astar(self.neighbors, h, tb.res, tb.cells, movable, ignore_movable, robot,
                             start, goal, t0, horizon, sp.max_expansions, sp.next_mark(),
                             sp.scratch, sp.heap, sp.path)
        if n < 0:
            return None
        return Leg(robot, t0, sp.path[:n].copy())

    def _commit(self, leg: Leg) -> None:
        self.table.release(leg.robot, int(leg.cells[0]))
        self.table.reserve(leg.robot, leg.t0, leg.cells)

    def _blockers(self, probe: Leg, movable: np.ndarray) -> list[int]:
        """Movable robots whose parked cell the probe path enters at or after their hold."""
        tb = self.table
        owners = tb.hold_robot[probe.cells]
        times = probe.t0 + np.arange(len(probe.cells))
        hit = (owners >= 0) & (owners != probe.robot) & (tb.hold_from[probe.cells] <= times)
        seen: list[int] = []
        for k in owners[hit]:
            k = int(k)
            if movable[k] and k not in seen:
                seen.append(k)
        return seen

    def _send_aside(self, k: int, probe: Leg, t0: int, movable: np.ndarray) -> Leg | None:
        """Move parked robot k to the nearest cell, off the probe path and not a dock, where it may stay."""
        tb = self.table
        cell = int(np.flatnonzero(tb.hold_robot == k)[0])
        self._mark += 1
        self._on_path[probe.cells] = self._mark
        candidates = _aside_candidates(self.neighbors, cell, self._on_path, self._mark, self._is_dock,
                                       tb.hold_robot, tb.last, t0, self.aside_tries,
                                       self._bfs, self._bfs_mark, self._mark)
        for target in candidates:
            leg = self._search(k, cell, int(target), t0, movable, ignore_movable=False)
            if leg is not None and not np.any(self._on_path[leg.cells[-1:]] == self._mark):
                self._commit(leg)
                movable[k] = False
                return leg
        return None


@njit(cache=True)
def _aside_candidates(neighbors, start, on_path, mark, is_dock, hold_robot, last, t0, want, queue, visited, vmark):
    """Breadth-first from `start`: the first `want` cells off the path that nobody holds or will cross."""
    out = np.empty(want, dtype=np.int32)
    found = 0
    head = 0
    tail = 1
    queue[0] = start
    visited[start] = vmark
    while head < tail and found < want:
        c = queue[head]
        head += 1
        if c != start and on_path[c] != mark and not is_dock[c] and hold_robot[c] < 0 and last[c] < t0:
            out[found] = c
            found += 1
        for m in range(4):
            v = neighbors[c, m]
            if v >= 0 and visited[v] != vmark:
                visited[v] = vmark
                queue[tail] = v
                tail += 1
    return out[:found]
