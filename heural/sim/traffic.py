"""Traffic: who may plan a leg when, the reservation table the legs share, waiting, and giving up.

The planner (heural.planning, built once per map) finds paths; this part holds the rules
around it that belong to an episode, and moves robots by them (`start_leg`): a robot that
gets a plan follows it, the parked robots it sends aside follow theirs, and a robot that
does not waits where it stands, where others may move it aside, until it is woken or its
retry comes. The rules:

- **Goal queues.** A goal cell is a place to stop that only one robot can have: robots that
  found it taken by a robot that cannot move queue for it, and a robot may plan to a goal
  only when nobody queues before it, so that none is starved by robots that happen to plan
  at a better moment. When a robot leaves a cell, the first robot queued for it may try.
- **Dock queues.** Robots go to a dock in the order they booked it: only the head of a
  dock's queue plans its way there, the others wait where they are.
- **Back-off.** A robot whose plans keep failing tries again after 1, 2, 4, ... steps since
  its first failure, at most `max_backoff` (a failed search is the dearest thing the
  planner does), and not before the robot holding its goal can move; one that fails for
  more than `stuck_bound` steps stops the episode with `Stuck`.

The table is episode state, rebuilt from the fleet's legs when an episode is forked or
restored (heural.planning.reservation). This is the `heural.sim.motion.Motion` of
`planner=astar`: legs are planned whole, so robots move along them between events without
being looked at.
"""

from __future__ import annotations

from collections import deque

import numpy as np

from heural.planning.planner import Leg, PlanResult
from heural.planning.reservation import ReservationTable
from heural.sim.fleet import ASIDE, NONE, STATE_NAMES, TASK_LEGS, TO_DOCK, Fleet
from heural.sim.ledger import Ledger
from heural.sim.metrics import EpisodeMetrics
from heural.sim.motion import MotionSetup, Stuck
from heural.sim.events import UNLOGGED
from heural.sim.schedule import Schedule


class Traffic:
    """The reservation table, the goal and dock queues and the back-off of one episode.

    It moves the episode's robots (`fleet`), schedules their next events (`schedule`),
    counts their waiting (`metrics`), and logs every plan (`log`); an idle robot it
    sends aside is free, in the `ledger`, where its aside ends.
    """

    def __init__(self, setup: MotionSetup, fleet: Fleet, ledger: Ledger, schedule: Schedule, metrics: EpisodeMetrics):
        p = setup.params
        self.setup, self.planner, self.xy = setup, setup.planner, setup.layout.grid.xy
        self.max_backoff, self.stuck_bound = p.planner.max_backoff, p.planner.stuck_bound
        self.service_steps = p.service_steps
        self.fleet, self.ledger, self.schedule, self.metrics = fleet, ledger, schedule, metrics
        self.log = UNLOGGED
        self.table = self.planner.new_table()
        self.goal_queue: dict[int, deque] = {}
        self.dock_queue: list[deque] = [deque() for _ in setup.layout.docks]
        self.fail_since = np.full(fleet.n, NONE, dtype=np.int64)

    # ----------------------------------------------------------------- moving robots
    def start_leg(self, j: int, state: int, goal: int, t: int) -> bool:
        """Robot j heads for `goal` in `state` at step t, when its turn in the queues comes; whether it
        got a plan (if not, it waits and tries again)."""
        f = self.fleet
        f.state[j] = state
        if not self.may_plan(j, state, goal):
            self._wait(j, state, goal, t, retry=None)
            return False
        start = int(f.cell[j])
        result = self.plan(j, goal, t)
        for aside in result.asides:
            self._begin_aside(aside, t)
        leg = result.leg
        if leg is None:
            self._fail(j, state, goal, result.blocked_by, t)
            return False
        self.wake(self.claim(goal), t)
        if goal != start:
            self.wake(self.left(start), t)
        self._stop_waiting(j, t)
        f.intent_state[j] = f.intent_goal[j] = NONE
        if state in TASK_LEGS and self.service_steps:
            leg = self.extend(leg, self.service_steps)
        f.start_leg(j, leg)
        self.log.plan(leg, state)
        self.schedule.at(leg.t_end, j)
        return True

    def wake(self, j: int, t: int) -> None:
        """Let a waiting robot try its leg again at step t (NONE: nobody; a robot on its way aside tries on arrival)."""
        if j != NONE and self.fleet.waiting[j]:
            self.schedule.at(t, j)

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

    def _stop_waiting(self, j: int, t: int) -> None:
        """j got a plan (its own, or one aside): its wait, if any, is counted, and its back-off starts afresh."""
        self.metrics.wait_steps += self.fleet.stop_waiting(j, t)
        self.fail_since[j] = NONE

    def _begin_aside(self, leg: Leg, t: int) -> None:
        """Robot k was sent aside by the planner; it resumes what it was waiting for afterwards."""
        f, k = self.fleet, leg.robot
        if not f.waiting[k]:
            f.intent_state[k] = f.intent_goal[k] = NONE
            self.ledger.free_at[k], self.ledger.end_cell[k] = leg.t_end, leg.cells[-1]
        self._stop_waiting(k, t)
        f.state[k] = ASIDE
        f.start_leg(k, leg)
        self.log.plan(leg, ASIDE)
        self.schedule.at(leg.t_end, k)
        self.wake(self.left(int(leg.cells[0])), t)

    # ----------------------------------------------------------------- the rules

    def place(self, j: int, cell: int, t: int) -> None:
        """Robot j stands on `cell` from step t on (episode start)."""
        self.table.hold(j, cell, t)

    def may_plan(self, j: int, state: int, goal: int) -> bool:
        """Whether j is at the head of the queue for `goal` (and its dock's); if not, it joins the goal's."""
        waiters = self.goal_queue.get(goal)
        if (state == TO_DOCK and self.dock_queue[self.fleet.dock_of[j]][0] != j) or (waiters and waiters[0] != j):
            if waiters and j not in waiters:
                waiters.append(j)
            return False
        return True

    def plan(self, j: int, goal: int, t: int) -> PlanResult:
        """Plan robot j from its cell to `goal` at step t. If the goal's holder cannot move, j
        starts the goal's queue (when nobody queues for it yet)."""
        fleet = self.fleet
        result = self.planner.plan(self.table, j, int(fleet.cell[j]), goal, t, fleet.movable(j))
        if result.leg is None and result.blocked_by >= 0 and goal not in self.goal_queue:
            self.goal_queue[goal] = deque([j])
        return result

    def claim(self, goal: int) -> int:
        """The head of `goal`'s queue got a plan there: it leaves the queue; returns the next robot, or NONE."""
        waiters = self.goal_queue.get(goal)
        if not waiters:
            return NONE
        waiters.popleft()
        if waiters:
            return waiters[0]
        del self.goal_queue[goal]
        return NONE

    def extend(self, leg, steps: int):
        return self.planner.extend(self.table, leg, steps)

    def left(self, cell: int) -> int:
        """A robot just left `cell`: the first robot queued to stop there, or NONE."""
        waiters = self.goal_queue.get(cell)
        return waiters[0] if waiters else NONE

    def join_dock(self, k: int, j: int) -> None:
        self.dock_queue[k].append(j)

    def leave_dock(self, k: int) -> int:
        """The head of dock k's queue has charged; returns the next robot in it, or NONE."""
        queue = self.dock_queue[k]
        queue.popleft()
        return queue[0] if queue else NONE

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

    # ----------------------------------------------------------------- copies and saving
    def copy(self, fleet: Fleet, ledger: Ledger, schedule: Schedule, metrics: EpisodeMetrics) -> "Traffic":
        """An independent copy moving `fleet` (a copy of this one's fleet, as are the other parts), unwatched."""
        new = Traffic.__new__(Traffic)
        new.setup, new.planner, new.xy = self.setup, self.planner, self.xy
        new.max_backoff, new.stuck_bound, new.service_steps = self.max_backoff, self.stuck_bound, self.service_steps
        new.fleet, new.ledger, new.schedule, new.metrics = fleet, ledger, schedule, metrics
        new.log = UNLOGGED
        new.table = ReservationTable.rebuilt(self.table.cells, self.table.ring, fleet.legs())
        new.goal_queue = {goal: deque(q) for goal, q in self.goal_queue.items()}
        new.dock_queue = [deque(q) for q in self.dock_queue]
        new.fail_since = self.fail_since.copy()
        return new

    def state_dict(self) -> dict:
        """Everything but the ring, which the fleet's legs rebuild (heural.planning.reservation)."""
        return {"cells": self.table.cells.tolist(), "fail_since": self.fail_since.tolist(),
                "goal_queue": [[goal, list(q)] for goal, q in self.goal_queue.items()],
                "dock_queue": [list(q) for q in self.dock_queue]}

    def load_state_dict(self, state: dict) -> None:
        cells = np.asarray(state["cells"], dtype=np.int32)
        self.table = ReservationTable.rebuilt(cells, self.table.ring, self.fleet.legs())
        self.fail_since[:] = state["fail_since"]
        self.goal_queue = {int(goal): deque(q) for goal, q in state["goal_queue"]}
        self.dock_queue = [deque(q) for q in state["dock_queue"]]
