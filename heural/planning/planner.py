"""Plans one leg at a time against everything already planned (SPEC section 5).

`Planner.plan` is the only way a robot gets a path: space-time A* against the reservation
table. If parked robots stand in the way (idle robots, and robots waiting after a failed
plan, are movable; robots on their way somewhere and charging robots are not), the leg is
planned through them, giving them `clear_steps` steps to leave, and reserved; then each
of them is planned aside against it, to the nearest cell where it may stay, in passes
until all have moved (one parked in a dead end can leave only once the one at its mouth
has). If some cannot move, everything is taken back and tried once more with the
blockers spread out; if that fails too, the robot waits. The caller (the
simulator) owns robot states; the planner owns the reservation table.
"""

from dataclasses import dataclass, field

import numpy as np
from numba import njit

from heural.planning.astar import UNREACHABLE, SearchSpace, space_time_astar
from heural.planning.reservation import ALWAYS, ReservationTable


@dataclass
class Leg:
    """A planned path: `cells[k]` is where the robot stands at step `t0 + k`."""

    robot: int
    t0: int
    cells: np.ndarray
    moves: int = field(init=False)

    def __post_init__(self):
        self.moves = int(np.count_nonzero(self.cells[1:] != self.cells[:-1]))

    @property
    def t_end(self) -> int:
        return self.t0 + len(self.cells) - 1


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

    def __init__(self, neighbors: np.ndarray, distances, docks: np.ndarray, *, ring: int = 1024,
                 slack: int = 64, max_expansions: int = 20_000, clear_steps: int = 2,
                 aside_tries: int = 4):
        n = neighbors.shape[0]
        self.neighbors = neighbors
        self.distances = distances
        self.table = ReservationTable(n, ring)
        self.space = SearchSpace(n, ring, max_expansions)
        self.slack = slack
        self.clear_steps = clear_steps
        self.aside_tries = aside_tries
        self.is_dock = np.zeros(n, dtype=np.bool_)
        self.is_dock[docks] = True
        self._queue = np.zeros(n, dtype=np.int32)
        self._avoid = np.zeros(n, dtype=np.int32)
        self._avoid_mark = 0
        self._visited = np.zeros(n, dtype=np.int32)
        self._bfs_mark = 0
        self.searches = 0

    def place(self, robot: int, cell: int, t: int) -> None:
        """Put an idle robot on `cell` at step `t` (episode start)."""
        self.table.hold(robot, cell, t)

    def plan(self, robot: int, start: int, goal: int, t0: int, movable: np.ndarray) -> PlanResult:
        """Plan `robot` from `start` at step `t0` to a safe stop on `goal`.

        `movable[k]` says robot k is parked and may be sent aside; a robot sent aside is
        cleared in it. On success the leg and the asides are reserved; on failure nothing
        has changed (the robot keeps holding `start`).
        """
        tb = self.table
        holder = int(tb.hold_robot[goal])
        if holder >= 0 and holder != robot and not movable[holder]:
            return PlanResult(None, blocked_by=holder)
        leg = self._search(robot, start, goal, t0, movable, ALWAYS)
        if leg is not None:
            tb.reserve(robot, t0, leg.cells)
            return PlanResult(leg)
        # Through parked robots: if they were what blocked the way, the path is close to
        # free and quick to find, so this search gets a quarter of the budget.
        leg = self._search(robot, start, goal, t0, movable, t0 + self.clear_steps, self.space.max_expansions // 4)
        if leg is None:
            return PlanResult(None)
        blockers = self._blockers(leg, movable)
        asides = self._clear_way(leg, blockers, movable, spread=False)
        if asides is None and len(blockers) > 1:
            asides = self._clear_way(leg, blockers, movable, spread=True)
        if asides is None:
            leg, asides = self._make_room_first(leg, blockers, movable)
        if leg is None:
            return PlanResult(None)
        for aside in asides:
            movable[aside.robot] = False
        return PlanResult(leg, asides)

    def _clear_way(self, leg: Leg, blockers: list[tuple[int, int]], movable: np.ndarray,
                   spread: bool) -> list[Leg] | None:
        """Reserve `leg` and send its blockers aside, in passes; undo it all if some cannot go.

        Each blocker goes to the nearest free cell; with `spread`, the i-th of B blockers (in
        the order the leg meets them) skips its B - 1 - i nearest, so that robots leaving a
        dead end one after another do not wall each other in.
        """
        self._avoid_cells(leg)
        undo = [self.table.reserve(leg.robot, leg.t0, leg.cells, undoable=True)]
        return self._send_all_aside(leg, blockers, movable, spread, undo, through=leg.robot)

    def _avoid_cells(self, leg: Leg) -> None:
        """No robot is sent aside onto a cell of `leg`."""
        self._avoid_mark += 1
        self._avoid[leg.cells] = self._avoid_mark

    def _make_room_first(self, probe: Leg, blockers: list[tuple[int, int]],
                         movable: np.ndarray) -> tuple[Leg | None, list[Leg]]:
        """Send the blockers aside off the probe's cells first, then plan the leg after them.

        The leg reserved first keeps its shortest timing, and a blocker beyond it may then have
        no time to get out of the way (two robots in a row in front of a turn); planned after
        them, the leg waits until they have passed.
        """
        self._avoid_cells(probe)
        undo: list[tuple] = []
        asides = self._send_all_aside(probe, blockers, movable, True, undo, through=-1)
        if asides is None:
            return None, []
        start, goal = int(probe.cells[0]), int(probe.cells[-1])
        leg = self._search(probe.robot, start, goal, probe.t0, movable, ALWAYS)
        if leg is None:
            for token in reversed(undo):
                self.table.undo(token)
            return None, []
        self.table.reserve(probe.robot, probe.t0, leg.cells)
        return leg, asides

    def _send_all_aside(self, leg: Leg, blockers, movable, spread: bool, undo: list, through: int) -> list[Leg] | None:
        """Send every blocker aside, in passes, reserving each; undo everything if some cannot go."""
        tb = self.table
        asides = []
        waiting = list(enumerate(blockers))
        while waiting:
            left = []
            for i, (k, cell) in waiting:
                skip = len(blockers) - 1 - i if spread else 0
                aside = self._send_aside(k, cell, leg.t0, movable, through, skip)
                if aside is None:
                    left.append((i, (k, cell)))
                else:
                    undo.append(tb.reserve(k, leg.t0, aside.cells, undoable=True))
                    asides.append(aside)
            if len(left) == len(waiting):
                for token in reversed(undo):
                    tb.undo(token)
                return None
            waiting = left
        return asides

    def extend(self, leg: Leg, steps: int) -> Leg:
        """`leg` with the robot staying `steps` more steps on its goal (loading or unloading).

        Safe right after `plan`: the goal-hold rule already keeps every other plan off the
        goal from `leg.t_end` on.
        """
        goal = leg.cells[-1]
        self.table.reserve(leg.robot, leg.t_end, np.full(steps + 1, goal, dtype=leg.cells.dtype))
        return Leg(leg.robot, leg.t0, np.concatenate([leg.cells, np.full(steps, goal, dtype=leg.cells.dtype)]))

    def _search(self, robot, start, goal, t0, movable, movable_until, budget=None) -> Leg | None:
        self.searches += 1
        h = self.distances.row(goal)
        if h[start] == UNREACHABLE:
            return None
        tb = self.table
        earliest = max(t0, int(tb.last[goal]) + 1)
        horizon = min(max(int(h[start]), earliest - t0) + self.slack, tb.ring - 1)
        sp = self.space
        n = space_time_astar(self.neighbors, h, tb.res, tb.cells, movable, movable_until, robot,
                             start, goal, t0, horizon, budget or sp.max_expansions, sp.next_mark(),
                             sp.scratch, sp.heap, sp.path)
        if n < 0:
            return None
        return Leg(robot, t0, sp.path[:n].copy())

    def _blockers(self, leg: Leg, movable: np.ndarray) -> list[tuple[int, int]]:
        """(robot, cell) of the parked robots whose cell the leg enters, in the order it does."""
        tb = self.table
        owners = tb.hold_robot[leg.cells]
        times = leg.t0 + np.arange(len(leg.cells))
        hit = (owners >= 0) & (owners != leg.robot) & (tb.hold_from[leg.cells] <= times)
        found: list[tuple[int, int]] = []
        for k, cell in zip(owners[hit], leg.cells[hit]):
            if movable[k] and all(k != other for other, _ in found):
                found.append((int(k), int(cell)))
        return found

    def _send_aside(self, k: int, cell: int, t0: int, movable: np.ndarray, through: int, skip: int) -> Leg | None:
        """A path for parked robot k to one of the nearest cells (past the `skip` nearest)
        that nobody holds, off the leg and not a dock; robot `through`'s cells may be crossed
        in time, as its plan is already reserved."""
        tb = self.table
        self._bfs_mark += 1
        candidates = _aside_candidates(self.neighbors, cell, k, through, self.is_dock, tb.hold_robot,
                                       self.aside_tries + skip, self._queue, self._visited,
                                       self._bfs_mark, self._avoid, self._avoid_mark)
        for target in candidates[min(skip, max(len(candidates) - 1, 0)):]:
            leg = self._search(k, cell, int(target), t0, movable, ALWAYS)
            if leg is not None:
                return leg
        return None


@njit(cache=True)
def _aside_candidates(neighbors, start, robot, through, is_dock, hold_robot, want, queue, visited, mark,
                      avoid, avoid_mark):
    """Breadth-first from `start` through cells held by nobody, by `robot` or by `through`:
    the first `want` cells that nobody holds, not docks nor marked in `avoid`. (Space-time
    A* then arrives on one only after the last plan that crosses it.)"""
    out = np.empty(want, dtype=np.int32)
    found = 0
    head = 0
    tail = 1
    queue[0] = start
    visited[start] = mark
    while head < tail and found < want:
        c = queue[head]
        head += 1
        if c != start and not is_dock[c] and avoid[c] != avoid_mark and hold_robot[c] < 0:
            out[found] = c
            found += 1
        for m in range(4):
            v = neighbors[c, m]
            if v >= 0 and visited[v] != mark and (hold_robot[v] < 0 or hold_robot[v] == robot
                                                  or hold_robot[v] == through):
                visited[v] = mark
                queue[tail] = v
                tail += 1
    return out[:found]
