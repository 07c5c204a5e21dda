"""Plans one leg at a time against everything already planned (docs/model.md, The planners).

`Planner.plan` is the only way a robot gets a path: space-time A* against the reservation
table. If parked robots stand in the way (idle robots, and robots waiting after a failed
plan, are movable; robots on their way somewhere and charging robots are not), the leg is
planned through them, giving them `clear_steps` steps to leave, and reserved; then each
of them is planned aside against it, to the nearest cell where it may stay, in passes
until all have moved (one parked in a dead end can leave only once the one at its mouth
has). A blocker whose way out is held by other parked robots pushes them aside in turn,
up to `push_depth` deep. If some cannot move, everything is taken back and tried again
with the blockers spread out, then with the blockers sent aside before the leg is
planned; if that fails too, the robot waits. The caller (the simulator) owns robot
states and the episode's reservation table; the planner holds only what a map needs (its
neighbours, distances, docks and the search's scratch space), so it is built once per map
and serves every episode, and every fork of one, in turn.
"""

from typing import NamedTuple

import numpy as np
from numba import njit

from heural.planning.astar import UNREACHABLE, SearchSpace, space_time_astar
from heural.planning.reservation import ALWAYS, ReservationTable, _reserve, extended, held_by, last_stop
from heural.planning.settings import AStar


class Leg:
    """A planned path: `cells[k]` is where the robot stands at step `t0 + k` (a plain class with
    slots: one is made for every search, on the simulator's hot path)."""

    __slots__ = ("robot", "t0", "cells")

    def __init__(self, robot: int, t0: int, cells: np.ndarray):
        self.robot, self.t0, self.cells = robot, t0, cells

    def __repr__(self) -> str:
        return f"Leg(robot={self.robot}, t0={self.t0}, cells={self.cells.tolist()})"

    @property
    def t_end(self) -> int:
        return self.t0 + len(self.cells) - 1

    @property
    def moves(self) -> int:
        """Steps on which the robot changes cell (the rest are waits)."""
        return int(np.count_nonzero(self.cells[1:] != self.cells[:-1]))


class PlanResult(NamedTuple):
    """The planned leg (None if the robot must wait and replan) and the robots sent aside for it.

    `blocked_by` names the robot that holds the goal and cannot be moved (it is on its way
    there, or charging on it), so the caller knows when trying again makes sense.
    """

    leg: Leg | None
    asides: tuple[Leg, ...] | list[Leg] = ()
    blocked_by: int = -1


class _Moves:
    """The reservations made to clear the way for one leg, to be taken back together (`budget`: plan_around's)."""

    def __init__(self, table: ReservationTable, movable: np.ndarray, budget: np.ndarray | None):
        self.table = table
        self.movable = movable
        self.budget = budget
        self.tokens: list[tuple] = []
        self.asides: list[Leg] = []

    def reserve(self, leg: Leg, aside: bool) -> None:
        """Reserve `leg`; a robot sent aside is no longer movable (it must not be pushed twice)."""
        self.tokens.append(self.table.reserve(leg.robot, leg.t0, leg.cells, undoable=True))
        if aside:
            self.asides.append(leg)
            self.movable[leg.robot] = False

    def fits(self, leg: Leg) -> bool:
        """Whether the leg's robot has the charge for its moves."""
        return self.budget is None or leg.moves <= self.budget[leg.robot]

    def within_charge(self, leg: Leg, avoid: np.ndarray, mark: int) -> Leg | None:
        """The aside, or its part up to where the robot may stop on its charge (`last_stop`; it strands
        there) unless that is its start or a cell marked in `avoid` (the legs being cleared)."""
        if self.fits(leg):
            return leg
        tb = self.table
        n = int(last_stop(tb.stamp, tb.owner, tb.base, tb.cells, leg.robot, leg.t0, leg.cells, self.budget[leg.robot]))
        if n == 1 or avoid[leg.cells[n - 1]] == mark:
            return None
        return Leg(leg.robot, leg.t0, leg.cells[:n])

    def mark(self) -> tuple[int, int]:
        return len(self.tokens), len(self.asides)

    def rollback(self, to: tuple[int, int] = (0, 0)) -> None:
        """Take back everything reserved since `to` (a `mark`), newest first."""
        tokens, asides = to
        for token in reversed(self.tokens[tokens:]):
            self.table.undo(token)
        for leg in self.asides[asides:]:
            self.movable[leg.robot] = True
        del self.tokens[tokens:], self.asides[asides:]


class Planner:
    """Space-time A* for every leg against a reservation table, and moving robots aside, with the
    `planner=astar` option's settings."""

    def __init__(self, neighbors: np.ndarray, distances, docks: np.ndarray, settings: AStar, *,
                 aside_tries: int = 4, push_depth: int = 2):
        n = neighbors.shape[0]
        self.neighbors = neighbors
        self.distances = distances
        self.ring = settings.ring
        self.space = SearchSpace(n, settings.ring, settings.max_expansions)
        self.slack = settings.slack
        self.clear_steps = settings.clear_steps
        self.aside_tries = aside_tries
        self.push_depth = push_depth
        self.is_dock = np.zeros(n, dtype=np.bool_)
        self.is_dock[docks] = True
        self._queue = np.zeros(n, dtype=np.int32)
        self._visited = np.zeros(n, dtype=np.int32)
        self._bfs_mark = 0
        self._avoid = np.zeros(n, dtype=np.int32)
        self._avoid_mark = 0

    def new_table(self) -> ReservationTable:
        """An empty reservation table for an episode on this map."""
        return ReservationTable(self.neighbors.shape[0], self.ring)

    def plan(self, tb: ReservationTable, robot: int, start: int, goal: int, t0: int,
             movable: np.ndarray) -> PlanResult:
        """Plan `robot` from `start` at step `t0` to a safe stop on `goal`, against table `tb`.

        `movable[k]` says robot k is parked and may be sent aside; a robot sent aside is
        cleared in it. On success the leg and the asides are reserved; on failure nothing
        has changed (the robot keeps holding `start`). The first two steps (`held_by`, then the
        search with its reservation) are also what a compiled caller runs itself before it calls
        `plan_around`.
        """
        holder = int(held_by(tb.cells, movable, robot, goal))
        if holder >= 0:
            return PlanResult(None, blocked_by=holder)
        leg = self._search(tb, robot, start, goal, t0, movable, ALWAYS, reserve=True)
        if leg is not None:
            return PlanResult(leg)
        return self.plan_around(tb, robot, start, goal, t0, movable)

    def plan_around(self, tb: ReservationTable, robot: int, start: int, goal: int, t0: int,
                    movable: np.ndarray, budget: np.ndarray | None = None) -> PlanResult:
        """`plan` once the plain search has failed: plan through the parked robots and send them aside
        (the module docstring), or nothing (and then nothing has changed). With a battery (`budget[k]`
        the moves robot k has charge for, else None) a leg beyond it ends where the robot can stop
        (`last_stop`, as leg_start.start_leg cuts a plain leg), one that would not leave its start with
        charge left is no plan, and robots go aside as far as their charge takes them (stranding there,
        off the legs being cleared)."""
        # Through parked robots: if they were what blocked the way, the path is close to
        # free and quick to find, so this search gets a quarter of the budget.
        probe = self._search(tb, robot, start, goal, t0, movable, t0 + self.clear_steps,
                             self.space.max_expansions // 4)
        if probe is None:
            return PlanResult(None)
        if budget is not None:
            n = int(last_stop(tb.stamp, tb.owner, tb.base, tb.cells, robot, t0, probe.cells, budget[robot]))
            if n == 1 < len(probe.cells) and budget[robot]:
                return PlanResult(None)
            probe = Leg(robot, t0, probe.cells[:n])
        blockers = self._blockers(tb, probe, movable)
        moves = _Moves(tb, movable, budget)
        for spread in (False, True) if len(blockers) > 1 else (False,):
            if self._clear_way(probe, blockers, moves, spread):
                return PlanResult(probe, moves.asides)
        leg = self._make_room_first(probe, blockers, moves)
        if leg is None:
            return PlanResult(None)
        return PlanResult(leg, moves.asides)

    def _clear_way(self, leg: Leg, blockers: list[tuple[int, int]], moves: _Moves, spread: bool) -> bool:
        """Reserve `leg` and send its blockers aside; take it all back if some cannot go.

        Each blocker goes to the nearest free cell; with `spread`, the i-th of B blockers (in
        the order the leg meets them) skips its B - 1 - i nearest, so that robots leaving a
        dead end one after another do not wall each other in.
        """
        self._avoid_cells(leg)
        moves.reserve(leg, aside=False)
        if self._send_all_aside(blockers, leg.t0, moves, leg.robot, spread, depth=0):
            return True
        moves.rollback()
        return False

    def _make_room_first(self, probe: Leg, blockers: list[tuple[int, int]], moves: _Moves) -> Leg | None:
        """Send the blockers aside off the probe's cells first, then plan the leg after them.

        The leg reserved first keeps its shortest timing, and a blocker beyond it may then have
        no time to get out of the way (two robots in a row in front of a turn); planned after
        them, the leg waits until they have passed.
        """
        self._avoid_cells(probe)
        if not self._send_all_aside(blockers, probe.t0, moves, -1, True, depth=0):
            return None
        start, goal = int(probe.cells[0]), int(probe.cells[-1])
        leg = self._search(moves.table, probe.robot, start, goal, probe.t0, moves.movable, ALWAYS)
        if leg is None or not moves.fits(leg):
            moves.rollback()
            return None
        moves.table.reserve(probe.robot, probe.t0, leg.cells)
        return leg

    def _avoid_cells(self, leg: Leg) -> None:
        """From now until the next call, no robot is sent aside onto a cell of `leg`."""
        self._avoid_mark += 1
        self._avoid[leg.cells] = self._avoid_mark

    def _send_all_aside(self, blockers, t0: int, moves: _Moves, through: int, spread: bool, depth: int) -> bool:
        """Send every blocker aside, in passes until none is left; False (and all taken back
        since the call) if a pass moves nobody."""
        start = moves.mark()
        waiting = list(enumerate(blockers))
        while waiting:
            # A blocker may already have been pushed aside by another one.
            left = [(i, (k, cell)) for i, (k, cell) in waiting if moves.movable[k]
                    and not self._send_aside(k, cell, t0, moves, through, len(blockers) - 1 - i if spread else 0, depth)]
            if len(left) == len(waiting):
                moves.rollback(start)
                return False
            waiting = left
        return True

    def _send_aside(self, k: int, cell: int, t0: int, moves: _Moves, through: int, skip: int, depth: int) -> bool:
        """Send parked robot k to one of the nearest cells (past the `skip` nearest) that nobody
        holds, off the legs being cleared and not a dock; robot `through`'s cells may be
        crossed in time, its plan being reserved. If other parked robots hold k's way out,
        k plans through them and pushes them aside in turn, up to `push_depth` deep."""
        for push in (False, True) if depth < self.push_depth else (False,):
            for target in self._aside_targets(moves.table, k, cell, through, skip, push, moves.movable):
                if not push:
                    leg = self._search(moves.table, k, cell, int(target), t0, moves.movable, ALWAYS)
                    leg = leg and moves.within_charge(leg, self._avoid, self._avoid_mark)
                    if leg is not None:
                        moves.reserve(leg, aside=True)
                        return True
                    continue
                leg = self._search(moves.table, k, cell, int(target), t0, moves.movable, t0 + self.clear_steps,
                                   self.space.max_expansions // 4)
                leg = leg and moves.within_charge(leg, self._avoid, self._avoid_mark)
                if leg is None:
                    continue
                start, avoided = moves.mark(), self._avoid[leg.cells]
                self._avoid[leg.cells] = self._avoid_mark
                moves.reserve(leg, aside=True)
                if self._send_all_aside(self._blockers(moves.table, leg, moves.movable), t0, moves, k, False,
                                        depth + 1):
                    return True
                moves.rollback(start)
                self._avoid[leg.cells] = avoided
        return False

    def _aside_targets(self, tb: ReservationTable, k: int, cell: int, through: int, skip: int, push: bool,
                       movable) -> np.ndarray:
        """Where robot k may go aside, nearest first, past the `skip` nearest (if there are more)."""
        self._bfs_mark += 1
        candidates = _aside_candidates(self.neighbors, cell, k, through, push, movable, self.is_dock,
                                       tb.hold_robot, self.aside_tries + skip, self._queue,
                                       self._visited, self._bfs_mark, self._avoid, self._avoid_mark)
        return candidates[min(skip, max(len(candidates) - 1, 0)):]

    def extend(self, tb: ReservationTable, leg: Leg, steps: int) -> Leg:
        """`leg` with the robot staying `steps` more steps on its goal (loading or unloading).

        Safe right after `plan`: the goal-hold rule already keeps every other plan off the
        goal from `leg.t_end` on.
        """
        return Leg(leg.robot, leg.t0, extended(tb.stamp, tb.owner, tb.base, tb.cells, leg.robot, leg.t0, leg.cells,
                                               steps))

    def _search(self, tb, robot, start, goal, t0, movable, movable_until, budget=None,
                reserve: bool = False) -> Leg | None:
        """Space-time A* for `robot`; with `reserve`, the path found is reserved too (in the same
        compiled call: this is the common case, once per leg)."""
        sp = self.space
        n = _plan_leg(self.neighbors, self.distances.row(goal), tb.stamp, tb.owner, tb.base, tb.cells, movable,
                      movable_until, robot, start, goal, t0, self.slack, budget or sp.max_expansions, sp.nodes,
                      sp.index, sp.seen, sp.mark, sp.buckets, sp.path, reserve)
        if n < 0:
            return None
        return Leg(robot, t0, sp.path[:n].copy())

    @staticmethod
    def _blockers(tb: ReservationTable, leg: Leg, movable: np.ndarray) -> list[tuple[int, int]]:
        """(robot, cell) of the parked robots whose cell the leg enters, in the order it does."""
        owners = tb.hold_robot[leg.cells]
        times = leg.t0 + np.arange(len(leg.cells))
        hit = (owners >= 0) & (owners != leg.robot) & (tb.hold_from[leg.cells] <= times)
        found: list[tuple[int, int]] = []
        for k, cell in zip(owners[hit], leg.cells[hit]):
            if movable[k] and all(k != other for other, _ in found):
                found.append((int(k), int(cell)))
        return found


@njit(cache=True)
def _plan_leg(neighbors, h, stamp, owner, base, cells, movable, movable_until, robot, start, goal, t0, slack,
              max_expansions, nodes, index, seen, mark, buckets, path, reserve):
    """space_time_astar within `slack` steps beyond max(d(start, goal), earliest arrival - t0)
    (at most the ring), and with `reserve` the reservation of the path it found: one compiled
    call per search, since each argument a call passes costs the same as a few expansions."""
    if h[start] == UNREACHABLE:
        return -1
    earliest = max(t0, cells[2, goal] + 1)
    horizon = min(max(np.int64(h[start]), earliest - t0) + slack, stamp.shape[0] - 1)
    n = space_time_astar(neighbors, h, stamp, owner, base, cells, movable, movable_until, robot, start, goal,
                         t0, horizon, max_expansions, nodes, index, seen, mark, buckets, path)
    if reserve and n > 0:
        _reserve(stamp, owner, base, cells, robot, t0, path[:n])
    return n


@njit(cache=True)
def _aside_candidates(neighbors, start, robot, through, push, movable, is_dock, hold_robot, want, queue,
                      visited, mark, avoid, avoid_mark):
    """Breadth-first from `start` through cells held by nobody, by `robot` or by `through`
    (with `push`, by movable robots too): the first `want` cells that nobody holds, not docks
    nor marked in `avoid`. (Space-time A* then arrives on one only after the last plan
    that crosses it.)"""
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
            if v < 0 or visited[v] == mark:
                continue
            k = hold_robot[v]
            if k < 0 or k == robot or k == through or (push and movable[k]):
                visited[v] = mark
                queue[tail] = v
                tail += 1
    return out[:found]
