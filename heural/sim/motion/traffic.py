"""Traffic: who may plan a leg when, the reservation table the legs share, waiting, and giving up.

The planner (heural.planning, built once per map) finds paths; this part holds the rules
around it that belong to an episode, and moves robots by them (`start_leg`): a robot that
gets a plan follows it, the parked robots it sends aside follow theirs, and a robot that
does not waits where it stands, where others may move it aside, until it is woken or its
retry comes. The rules:

- **Goal and dock queues** (heural.sim.motion.queues, which PIBT shares): a robot may plan to a goal
  only when nobody queues before it, and to a dock only at the head of the dock's queue. A
  robot that finds its goal taken by a robot that cannot move starts the goal's queue; a
  robot plans its way there once it heads it, and leaves the queue when it gets a plan.
- **Back-off.** A robot whose plans keep failing tries again after 1, 2, 4, ... steps since
  its first failure, at most `max_backoff` (a failed search is the dearest thing the
  planner does), and not before the robot holding its goal can move; one that fails for
  more than `stuck_bound` steps stops the episode with `Stuck`.

The table is episode state: its per-cell arrays (`cells`) are saved, and a fork's or a
restored episode's table is rebuilt from them and the fleet's legs (heural.planning.reservation).
This is the `heural.sim.motion.protocol.Motion` of `planner=astar`: legs are planned whole, so robots move along them between events without
being looked at.
"""

from __future__ import annotations

import numpy as np

from heural.planning.planner import Leg, PlanResult
from heural.planning.reservation import ReservationTable
from heural.sim.episode.fleet import ASIDE, NONE, STATE_NAMES, TASK_LEGS, TO_DOCK, Fleet
from heural.sim.episode.ledger import Ledger
from heural.sim.episode.metrics import EpisodeMetrics
from heural.sim.motion.protocol import MotionSetup, Stuck
from heural.sim.episode.events import UNLOGGED
from heural.sim.motion.queues import Queues, Queuing
from heural.sim.episode.schedule import Schedule


class Traffic(Queuing):
    """The reservation table and the back-off of one episode, over its goal and dock queues.

    It moves the episode's robots (`fleet`), schedules their next events (`schedule`),
    counts their waiting (`metrics`), and logs every plan (`log`); an idle robot it
    sends aside is free, in the `ledger`, where its aside ends.
    """

    ARRAYS = ("fail_since",)
    FROZEN = ("cells",)
    PARTS = ("fleet", "ledger", "schedule", "metrics", "queues")

    def __init__(self, setup: MotionSetup, fleet: Fleet, ledger: Ledger, schedule: Schedule, metrics: EpisodeMetrics):
        p = setup.params
        self.setup, self.planner, self.xy = setup, setup.planner, setup.layout.grid.xy
        self.max_backoff, self.stuck_bound = p.planner.max_backoff, p.planner.stuck_bound
        self.service_steps = p.service_steps
        self.fleet, self.ledger, self.schedule, self.metrics = fleet, ledger, schedule, metrics
        self.log = UNLOGGED
        self.table = self.planner.new_table()
        # The table's per-cell arrays: its state that the legs under way do not hold. A fork shares
        # them until `rebuild` gives its table a copy.
        self.cells = self.table.cells
        self.queues = Queues(fleet.n, setup.layout.grid.n_free, len(setup.layout.docks))
        # Per robot: the step its plans began to fail, NONE while they do not.
        self.fail_since = np.full(fleet.n, NONE, dtype=np.int64)

    def rebuild(self) -> None:
        """The table from its per-cell arrays and the fleet's legs; a fork or a restore starts unwatched."""
        self.table = ReservationTable.rebuilt(self.cells, self.table.ring, self.fleet.legs())
        self.cells = self.table.cells
        self.log = UNLOGGED

    # ----------------------------------------------------------------- moving robots
    def start_leg(self, j: int, state: int, goal: int, t: int) -> bool:
        """Robot j heads for `goal` in `state` at step t, when its turn in the queues comes; whether it
        got a plan (if not, it waits and tries again)."""
        f = self.fleet
        f.head_for(j, state)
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
        # j leaves the goal's queue, and the cell it leaves may be the next robot's goal.
        self.wake(self.queues.claim(goal), t)
        if goal != start:
            self.wake(self.queues.first_for(start), t)
        if state in TASK_LEGS and self.service_steps:
            leg = self.extend(leg, self.service_steps)
        self._got_plan(j, f.set_off(j, leg, t))
        self.log.plan(leg, state)
        self.schedule.at(leg.t_end, j)
        return True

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

    def may_plan(self, j: int, state: int, goal: int) -> bool:
        """Whether j is at the head of the queue for `goal` (and its dock's); if not, it joins the goal's."""
        queues = self.queues
        first = queues.first_for(goal)
        if (state == TO_DOCK and queues.first_at_dock(self.fleet.dock_of[j]) != j) or first not in (NONE, j):
            if first != NONE:
                queues.queue_for(goal, j)
            return False
        return True

    def plan(self, j: int, goal: int, t: int) -> PlanResult:
        """Plan robot j from its cell to `goal` at step t. If the goal's holder cannot move, j
        starts the goal's queue (when nobody queues for it yet)."""
        fleet = self.fleet
        result = self.planner.plan(self.table, j, int(fleet.cell[j]), goal, t, fleet.movable(j))
        if result.leg is None and result.blocked_by >= 0 and self.queues.first_for(goal) == NONE:
            self.queues.queue_for(goal, j)
        return result

    def extend(self, leg, steps: int):
        return self.planner.extend(self.table, leg, steps)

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
