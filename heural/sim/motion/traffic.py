"""Traffic: who may plan a leg when, the reservation table the legs share, waiting, and giving up.

The planner (heural.planning, built once per map) finds paths; this part holds the rules
around it that belong to an episode, and moves robots by them (`start_leg`): a robot that
gets a plan follows it, the parked robots it sends aside follow theirs, and a robot that
does not waits where it stands, where others may move it aside, until it is woken or its
retry comes. The rules:

- **Goal and dock queues** (heural.sim.motion.queues, which PIBT shares): a robot may plan to a goal
  only when nobody queues before it, and to a dock only at the head of the dock's queue; by the
  `reserve` dock rule the robot next after the head plans to the dock's approach, if nobody holds
  it, and waits there (a waiting robot may be sent aside, to let the robot on the dock out). A
  robot that finds its goal taken by a robot that cannot move starts the goal's queue; a
  robot plans its way there once it heads it, and leaves the queue when it gets a plan.
- **Back-off.** A robot whose plans keep failing tries again after 1, 2, 4, ... steps since
  its first failure, at most `max_backoff` (a failed search is the dearest thing the
  planner does), and not before the robot holding its goal can move; one that fails for
  more than `stuck_bound` steps stops the episode with `Stuck`.

The table is episode state: its per-cell arrays (`cells`) are saved, and a fork's or a
restored episode's table is rebuilt from them and the fleet's legs (heural.planning.reservation).
Its `advance` runs the episode's compiled loop with the common leg start (heural.sim.motion.leg_start)
in the same call, so a leg that sets off (or a robot that waits for its turn) costs no round trip to
Python.
This is the `heural.sim.motion.protocol.Motion` of `planner=astar`: legs are planned whole, so robots move along them between events without
being looked at.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from heural.planning.planner import Leg, PlanResult
from heural.planning.reservation import ReservationTable
from heural.sim.episode import events as _events, fleet as _fleet, loop as _loop, metrics as _metrics
from heural.sim.episode.fleet import ASIDE, NONE, STATE_NAMES, TO_DEST, TO_DOCK, TO_ORIGIN, Fleet
from heural.sim.episode.ledger import Ledger
from heural.sim.episode.metrics import EpisodeMetrics
from heural.sim.motion.protocol import MotionSetup, Stuck
from heural.sim.episode.events import UNLOGGED
from heural.sim.motion.leg_start import BLOCKED, SET_OFF, WAITS, got_leg, moves_left, start_leg
from heural.sim.motion import queues as _queues
from heural.sim.motion.queues import Queues, Queuing, approaches
from heural.sim.episode.schedule import Schedule


class Traffic(Queuing):
    """The reservation table and the back-off of one episode, over its goal and dock queues.

    It moves the episode's robots (`fleet`), schedules their next events (`schedule`),
    counts their waiting (`metrics`), and logs every plan (`log`); an idle robot it
    sends aside is free, in the `ledger`, where its aside ends.
    """

    ARRAYS = ("fail_since",)
    FROZEN = ("cells",)
    # Between events robots only follow their planned legs: the loop need not stop for `move`.
    MOVES_BETWEEN_EVENTS = False
    PARTS = ("fleet", "ledger", "schedule", "metrics", "queues")

    def __init__(self, setup: MotionSetup, fleet: Fleet, ledger: Ledger, schedule: Schedule, metrics: EpisodeMetrics):
        p = setup.params
        self.setup, self.planner, self.xy = setup, setup.planner, setup.layout.grid.xy
        self.max_backoff, self.stuck_bound = p.planner.max_backoff, p.planner.stuck_bound
        self.service_steps = p.service_steps
        # % a move, 0 without a battery: a robot plans only the moves its charge covers (`start_leg`).
        self.rate = p.battery.discharge_per_move if p.charging else 0.0
        self.fleet, self.ledger, self.schedule, self.metrics = fleet, ledger, schedule, metrics
        self.log = UNLOGGED
        self.table = self.planner.new_table()
        # The table's per-cell arrays: its state that the legs under way do not hold. A fork shares
        # them until `rebuild` gives its table a copy.
        self.cells = self.table.cells
        self.queues = Queues(fleet.n, setup.layout.grid.n_free, len(setup.layout.docks))
        # Each dock's approach cell by the `reserve` dock rule (heural.sim.motion.queues, approaches).
        self.approach = approaches(setup)
        # Per robot: the step its plans began to fail, NONE while they do not.
        self.fail_since = np.full(fleet.n, NONE, dtype=np.int64)
        # What the compiled leg start in `advance` found for the leg it left to `start_leg`, if any.
        self._found = None

    def rebuild(self) -> None:
        """The table from its per-cell arrays and the fleet's legs; a fork or a restore starts unwatched."""
        f = self.fleet
        self.table = ReservationTable.rebuilt(self.cells, self.table.ring, f.leg_t0, f.leg_len, f.leg_cells)
        self.cells = self.table.cells
        self.log = UNLOGGED
        self._found = None

    # ----------------------------------------------------------------- moving robots
    def advance(self, *args) -> tuple:
        """heural.sim.episode.loop.advance(*args), with the common leg starts in the same compiled call
        (`advance`, below: one call, and one unboxing of the arguments, for the loop and its legs); a
        leg start it leaves to Python (`START_LEG`) goes on from what it found (`start_leg`)."""
        q, tb, sp = self.queues, self.table, self.planner.space
        *stop, found, value = advance(
            *args, q.goal_first, q.goal_next, q.goal_of, q.dock_first, q.dock_last, q.dock_next, self.approach,
            self.fail_since,
            tb.stamp, tb.owner, tb.base,
            tb.cells, self.planner.slack, sp.max_expansions, sp.nodes, sp.index, sp.seen, sp.mark, sp.buckets, sp.path,
            self.service_steps)
        self._found = None if found == NONE else (int(found), int(value))
        return tuple(stop)

    def start_leg(self, j: int, state: int, goal: int, t: int) -> bool:
        """Robot j heads for `goal` in `state` at step t, when its turn in the queues comes; whether it
        got a plan (if not, it waits and tries again).

        One compiled call (`start_leg`, below) takes the common case to its end: j's turn, the
        plain search and the leg set off; `advance` may have made it already (what it found). What it
        leaves (the goal's holder cannot move, or the plain search failed) goes on here: the planner's
        way around parked robots, the asides, the back-off.
        """
        f, q, tb, sp = self.fleet, self.queues, self.table, self.planner.space
        found, self._found = self._found, None
        near = self.planner.distances.row(int(self.approach[f.dock_of[j]])) if state == TO_DOCK and self.approach.size \
            else EMPTY_ROW
        status, value = found if found is not None else start_leg(
            f.ints, f.floats, f.flags, f.leg_cells, f.leg_moves, q.goal_first, q.goal_next, q.goal_of, q.dock_first,
            q.dock_next, self.approach, self.schedule.due, self.fail_since, self.planner.neighbors,
            self.planner.distances.row(goal), near, tb.stamp, tb.owner, tb.base, tb.cells, self.planner.slack,
            sp.max_expansions, sp.nodes, sp.index, sp.seen, sp.mark, sp.buckets, sp.path, j, state, goal, t,
            self.service_steps, self.rate)
        if status == SET_OFF:
            self._set_off(j, state, t, value)
            return True
        if status == WAITS:
            return False
        start = int(f.cell[j])
        budget = moves_left(f.soc, self.rate) if self.rate else None
        result = PlanResult(None, blocked_by=value) if status == BLOCKED else \
            self.planner.plan_around(tb, j, start, goal, t, f.movable(j, self.rate), budget)
        if result.leg is None and result.blocked_by >= 0 and q.first_for(goal) == NONE:
            q.queue_for(goal, j)
        for aside in result.asides:
            self._begin_aside(aside, t)
        if result.leg is None:
            self._fail(j, state, goal, result.blocked_by, t)
            return False
        f.room(len(result.leg.cells) + self.service_steps)
        self._set_off(j, state, t, got_leg(
            f.waiting, f.wait_since, f.intent_state, f.intent_goal, f.leg_t0, f.leg_len, f.leg_cells, f.leg_moves,
            q.goal_first, q.goal_next, q.goal_of, self.schedule.due, self.fail_since, tb.stamp, tb.owner, tb.base,
            tb.cells, j, state, goal, start, t, result.leg.cells, self.service_steps))
        return True

    def _set_off(self, j: int, state: int, t: int, waited: int) -> None:
        """j set off at step t after waiting `waited` steps: they are counted, and its leg is logged."""
        self.metrics.waited(waited)
        if self.log is not UNLOGGED:
            f = self.fleet
            self.log.plan(Leg(j, t, f.leg_cells[j, :f.leg_len[j]]), state)

    def join_dock(self, k: int, j: int) -> None:
        """Robot j queues for dock k, unless the compiled `advance` queued it already and left its leg's
        start to Python (what it found is then kept for `start_leg`)."""
        if self._found is None:
            super().join_dock(k, j)

    def leg_end(self, j: int) -> tuple[int, int]:
        """(step, moves) at the end of robot j's planned leg."""
        t, _, moves = self.fleet.leg_end(j)
        return t, moves

    def next_step(self, t: int, event: int) -> int:
        """The next event's step: between events robots only follow their planned legs."""
        return event

    def move(self, t: int, until: int) -> None:
        """Nothing to do: where a robot stands at any step is on its planned leg."""

    def _fail(self, j: int, state: int, goal: int, blocked_by: int, t: int) -> None:
        """No path now: wait, and try again after a back-off or once the goal's holder can move."""
        blocked_until = -1
        if blocked_by >= 0:
            f = self.fleet
            blocked_until = f.leg_end(blocked_by)[0] if f.leg_len[blocked_by] else int(f.charge_end[blocked_by])
        self._wait(j, state, goal, t, self.retry_at(j, state, goal, t, blocked_until))

    def _wait(self, j: int, state: int, goal: int, t: int, retry: int | None) -> None:
        """j holds its cell, where others may move it aside, until `retry` (or until woken)."""
        self.fleet.wait(j, state, goal, t)
        if retry is not None:
            self.schedule.at(retry, j)

    def _got_plan(self, j: int, waited: int) -> None:
        """j got a plan (its own, or one aside) after waiting `waited` steps: they are counted, and its
        back-off starts afresh."""
        self.metrics.waited(waited)
        self.fail_since[j] = NONE

    def _begin_aside(self, leg: Leg, t: int) -> None:
        """Robot k was sent aside by the planner; it resumes what it was waiting for afterwards."""
        f, k = self.fleet, leg.robot
        if not f.waiting[k]:
            self.ledger.aside(k, leg.t_end, leg.cells[-1])
        self._got_plan(k, f.send_aside(k, leg, t))
        self.log.plan(leg, ASIDE)
        self.schedule.at(leg.t_end, k)
        self.wake(self.queues.first_for(int(leg.cells[0])), t)

    # ----------------------------------------------------------------- the rules

    def place(self, j: int, cell: int, t: int) -> None:
        """Robot j stands on `cell` from step t on (episode start)."""
        self.table.hold(j, cell, t)

    def retry_at(self, j: int, state: int, goal: int, t: int, blocked_until: int) -> int:
        """When robot j, whose plan just failed, tries again (module docstring); raises Stuck past the bound.

        `blocked_until` is when the robot holding the goal can move (-1 if none does).
        """
        if self.fail_since[j] < 0:
            self.fail_since[j] = t
        elif t - self.fail_since[j] > self.stuck_bound:
            (x, y), (gx, gy) = self.xy[self.fleet.cell[j]], self.xy[goal]
            raise Stuck(f"step {t}: robot {j} at ({x}, {y}) found no path to ({gx}, {gy}) "
                        f"for {t - self.fail_since[j]} steps ({STATE_NAMES[state]})")
        waited = t - int(self.fail_since[j])
        return max(t + min(max(1, waited), self.max_backoff), blocked_until + 1)


# The distance row `start_leg` gets for a dock's approach when the robot is not heading for one.
EMPTY_ROW = np.empty(0, dtype=np.uint16)


@njit(cache=True)
def advance(f_ints, f_floats, f_flags, leg_cells, leg_moves, queue, l_ints, l_floats, dock_free_at, la_ints, la_bounds,
            due, counts, latencies, fixed, started, table, neighbors, docks, dock_rows, bat, charging, longest_trip, cap,
            between, rows, log_ints, n_rows, n_ints, t, outstanding, cont, j, got, t_end, moves, step, ctl, figures,
            reward, goal_first, goal_next, goal_of, dock_first, dock_last, dock_next, approach, fail_since, stamp, owner,
            base, cells, slack, max_expansions, nodes, index, seen, mark, buckets, path, service_steps):
    """heural.sim.episode.loop.advance with the common leg start (`start_leg`) in the same call
    (`Traffic.advance`), a dock's leg and its queue's turn included: the loop's arguments first, then
    start_leg's own. Returns the loop's result, then (status, value) of the compiled leg start it
    stopped after (NONE if it did not try).
    In a watched episode it also logs the plans of the legs it starts (`events.plan_row`, as
    `Traffic._set_off` does) and takes the next step itself (A*'s `next_step` is the next event),
    and stops for the observer's `move` (MOVE); when the log has too little room left for the next
    rule and plan, it stops where the loop did, and Python goes on as with an unwatched stop.
    The loop's `neighbors` and all-pairs `table` are the planner's: the setup builds both on one grid
    and one distance table, so `table[goal]` is `Planner.distances.row(goal)`."""
    watched = rows.shape[0] > 0
    while True:
        status, t, outstanding, n_rows, n_ints, j, a, b = _loop.advance(
            f_ints, f_floats, f_flags, leg_cells, leg_moves, queue, l_ints, l_floats, dock_free_at, la_ints, la_bounds,
            due, counts, latencies, fixed, started, table, neighbors, docks, dock_rows, bat, charging, longest_trip,
            cap, between, rows, log_ints, n_rows, n_ints, t, outstanding, cont, j, got, t_end, moves, step, ctl,
            figures, reward)
        if not table.shape[0] or watched and not _events.has_room(
                rows, n_rows, log_ints, n_ints, fixed.shape[1], la_ints.shape[1], f_ints.shape[1], leg_cells.shape[1]):
            return status, t, outstanding, n_rows, n_ints, j, a, b, NONE, 0
        if status == _loop.ADVANCE:
            # Only a watched loop stops for it: the next step is the next event's, then the observer's MOVE.
            step, cont = a, _loop.STEP
            continue
        if status == _loop.LEAVE_DOCK:
            # The dock's next robot is woken, as Warehouse._advance has the motion do (Queuing.leave_dock, wake).
            _queues.wake(f_flags[_fleet.WAITING], due, _queues.leave_dock(dock_first, dock_last, dock_next, a), t)
            cont = _loop.DOCK_LEFT
            continue
        if status == _loop.DOCK_LEG:
            # It joins the dock's queue and heads there; a leg start left to Python has joined (`Traffic.join_dock`).
            _queues.join_dock(dock_first, dock_last, dock_next, a, j)
            state, goal, done = TO_DOCK, docks[a], _loop.DOCK_DONE
        elif status == _loop.START_LEG:
            state, goal, done = a, b, _loop.LEG_DONE
        else:
            return status, t, outstanding, n_rows, n_ints, j, a, b, NONE, 0
        rate = bat[0] if charging else 0.0
        near_h = table[approach[f_ints[_fleet.DOCK_OF, j]]] if state == TO_DOCK and approach.shape[0] else table[goal]
        found, value = start_leg(f_ints, f_floats, f_flags, leg_cells, leg_moves, goal_first, goal_next, goal_of,
                                 dock_first, dock_next, approach, due, fail_since, neighbors, table[goal], near_h,
                                 stamp, owner, base, cells, slack, max_expansions, nodes, index, seen, mark, buckets,
                                 path, j, state, goal, t, service_steps, rate)
        if found != SET_OFF and found != WAITS:
            return status, t, outstanding, n_rows, n_ints, j, a, b, found, value
        got, t_end, moves = found == SET_OFF, 0, 0
        if got:
            _metrics.waited(counts, value)
            m = f_ints[_fleet.LEG_LEN, j]
            if watched:
                n_rows, n_ints = _events.plan_row(rows, n_rows, log_ints, n_ints, t, j, state, leg_cells[j, :m])
            if state == TO_ORIGIN or state == TO_DEST:
                t_end, moves = f_ints[_fleet.LEG_T0, j] + m - 1, leg_moves[j, m - 1]
        cont = done
