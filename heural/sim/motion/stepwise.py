"""Moving robots one step at a time with a step-wise solver (PIBT): the motion of `planner=pibt`.

Space-time A* (heural.sim.motion.traffic) plans a leg whole when it starts; a step-wise solver
(heural.planning.solver.Solver) gives every robot its next step only, from where all stand
and where each is going. So the warehouse steps every second while a robot is under way
(`next_step`, `move`), and a robot's arrival is an event found when it happens. A leg is the
path the robot has really taken so far, growing in the fleet's leg buffer by a cell a step,
so positions and SOC reach the recorder and the observation as with A* (`Fleet.at`). The
rules the solver knows nothing of are kept here, A*'s wherever they apply:

- **Goals.** A cell is the goal of one robot at a time, its owner, heading there or fixed on
  it. A robot whose goal another owns queues for it (heural.sim.motion.queues, A*'s goal queues),
  parked where it stands, and the first in the queue is woken when the owner arrives (or when
  it stops loading or unloading there).
  Two robots with one goal would push each other off it in turn, and a robot aimed at a
  fixed robot's cell waits beside it with ever higher priority, a wall in an aisle.
- **Docks.** As with A*, only the head of a dock's queue heads there, once the robot before
  it has charged; by the `reserve` dock rule the robot next after it heads for the dock's
  approach, if nobody owns it, and waits there; the others wait where they are.
- **Parking.** Idle and waiting robots get their own cell as goal at every step, so one
  pushed aside stays where it lands. Charging robots, and robots loading or unloading
  (`service_steps`), are fixed.
- **Moves.** A leg's moves count in its robot's SOC and in the episode's moves and waits when
  it ends, as with A*; a parked robot pushed aside pays for its move at once, and an idle one
  is free, for select_robot, where it lands.
- **Flat.** A robot whose charge is spent (`battery`, with `charging`) is fixed: its only move is
  to stay, and nobody pushes it. One that runs flat on its leg ends it where it stands, its goal
  kept as its intent; the loop strands it there (heural.sim.episode.loop) until its rescue. A
  parked robot pushed onto its last move's charge strands where it lands, its intent (if it
  waits) kept: else an idle one could stand flat in the way for ever.
- **Stuck.** A solver always finds a step, so a robot is stuck when it has come no nearer its
  goal than before on its leg for `stuck_bound` steps.

A robot that sets off is re-anchored in the dispatch summary on the end it can reach at
best, d away (`leg_end`), as A* re-anchors on the planned end.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from heural.planning.planner import Leg
from heural.sim.episode import fleet as _fleet, metrics as _metrics
from heural.sim.episode.fleet import CHARGING, IDLE, NONE, STATE_NAMES, TASK_LEGS, TO_DOCK, Fleet
from heural.sim.episode.ledger import Ledger
from heural.sim.episode.metrics import EpisodeMetrics
from heural.sim.motion.protocol import MotionSetup, Stuck
from heural.sim.episode import loop
from heural.sim.episode.events import UNLOGGED
from heural.sim.motion.queues import Queues, Queuing, approaches, dock_goal
from heural.sim.episode.schedule import Schedule


class Stepwise(Queuing):
    """Goal ownership, parking and progress of one episode over its goal and dock queues, moved by the setup's solver.

    Per robot: the cell it owns (`goal`: its leg's goal, or where it stays fixed), the step of its
    arrival event once found (`arrive_at`), and on its leg the least distance to its goal so far
    (`nearest`) and when (`since`). Who owns each cell (`owner`) follows from `goal`.
    """

    ARRAYS = ("goal", "arrive_at", "nearest", "since")
    # Robots move a step at a time while any is on a leg: the loop stops for `next_step` and `move`.
    MOVES_BETWEEN_EVENTS = True
    PARTS = ("fleet", "ledger", "schedule", "metrics", "queues")
    HELD = ("solver",)

    def __init__(self, setup: MotionSetup, fleet: Fleet, ledger: Ledger, schedule: Schedule, metrics: EpisodeMetrics):
        p = setup.params
        self.setup, self.distances, self.xy = setup, setup.distances, setup.layout.grid.xy
        self.stuck_bound, self.service_steps = p.planner.stuck_bound, p.service_steps
        self.battery, self.charging = p.battery, p.charging
        # % a move, 0 without a battery: a robot whose charge is spent is fixed (module docstring, Flat).
        self.rate = p.battery.discharge_per_move if p.charging else 0.0
        self.fleet, self.ledger, self.schedule, self.metrics = fleet, ledger, schedule, metrics
        self.log = UNLOGGED
        self.solver = setup.solver.fork()
        self.solver.reset(fleet.cell, p.planner.seed)
        for name in self.ARRAYS:
            setattr(self, name, np.full(fleet.n, NONE, dtype=np.int64))
        self.queues = Queues(fleet.n, setup.layout.grid.n_free, len(setup.layout.docks))
        # Each dock's approach cell by the `reserve` dock rule (heural.sim.motion.queues, approaches).
        self.approach = approaches(setup)
        self.rebuild()

    def rebuild(self) -> None:
        """Each cell's owner from the robots' goals, and a step's arrays of its own; unwatched."""
        self.owner = np.full(self.setup.layout.grid.n_free, NONE, dtype=np.int64)
        owners = np.flatnonzero(self.goal != NONE)
        self.owner[self.goal[owners]] = owners
        self._scratch = _scratch(self.fleet.n)
        self.log = UNLOGGED

    # ----------------------------------------------------------------- legs
    def advance(self, *args) -> tuple:
        """The episode's compiled loop as it is: a step-wise leg grows step by step, in Python (`start_leg`)."""
        return loop.advance(*args)

    def start_leg(self, j: int, state: int, goal: int, t: int) -> bool:
        """Robot j heads for `goal` in `state` from step t, once nobody else owns it or queues before j."""
        f = self.fleet
        f.head_for(j, state)
        self._release(j, t)
        if self.rate and f.cell[j] != goal and _spent(0, f.soc[j], self.rate):
            # Flat where it stands, it can neither go nor wait its turn: it strands, its queues keeping it.
            _fleet.cut(f.intent_state, f.intent_goal, j, state, goal)
            self._strand(j, t)
            return False
        to = self._dock_goal(j, goal, t) if state == TO_DOCK else goal
        if to == NONE or not self._may_go(j, goal, to):
            if self.rate and _fleet._moves_left(f.soc[j], self.rate) < self.distances.d(int(f.cell[j]), goal):
                # Too little charge to reach the goal and a turn to wait: an obstacle that cannot make way.
                _fleet.cut(f.intent_state, f.intent_goal, j, state, goal)
                self._strand(j, t)
                return False
            f.wait(j, state, goal, t)
            return False
        goal = to
        cell = int(f.cell[j])
        self.metrics.waited(f.set_off(j, Leg(j, t, np.array([cell], dtype=np.int32)), t))
        self.goal[j], self.owner[goal] = goal, j
        self.arrive_at[j], self.nearest[j], self.since[j] = NONE, self.distances.d(cell, goal), t
        if cell == goal:
            self._arrive(j, t)
        return True

    def leg_end(self, j: int) -> tuple[int, int]:
        """(step, moves) at the end of j's leg at best: d more moves from where it stands, then its service."""
        t, cell, moves = self.fleet.leg_end(j)
        if self.arrive_at[j] != NONE:
            return int(self.arrive_at[j]), moves
        left = self.distances.d(cell, int(self.goal[j]))
        return t + left + self._service(j), moves + left

    def place(self, j: int, cell: int, t: int) -> None:
        """Nothing to hold: where a parked robot stands is the fleet's `cell`."""

    def leave_dock(self, k: int) -> int:
        """The head of dock k's queue has charged: it gives up the dock; returns the next robot in the queue, or NONE.

        Docks are never task stations (heural.sim.world.layout), so nobody queues for a dock's cell
        but through its dock queue.
        """
        j = self.queues.first_at_dock(k)
        self.owner[self.goal[j]] = NONE
        self.goal[j] = NONE
        return super().leave_dock(k)

    # ----------------------------------------------------------------- stepping
    def next_step(self, t: int, event: int) -> int:
        """t + 1 while any robot is on a leg (it must be moved, or its arrival found); else the next event's step."""
        return t + 1 if self.fleet.leg_len.any() else event

    def move(self, t: int, until: int) -> None:
        """Every robot one solver step on, from step t to `until` = t + 1, if any is on a leg."""
        f = self.fleet
        pos, goal, fixed, listed = self._scratch
        if not _situation(f.leg_len, f.leg_cells, f.leg_moves, f.cell, f.state, f.soc, self.rate, self.arrive_at,
                          self.goal, pos, goal, fixed):
            return
        nxt = self.solver.step(pos, goal, fixed)
        f.follow(nxt)
        rows, index = self.distances.rows_for(goal)
        pushed, arrived, done, stuck = _moved(nxt, pos, goal, f.leg_len, self.arrive_at, rows, index, until,
                                              self.stuck_bound, self.nearest, self.since, listed)
        if pushed:
            self._pushed(listed[0, :pushed], nxt, until)
        if stuck != NONE:
            self._stuck(stuck, until)
        for j in listed[1, :arrived].tolist():
            self._arrive(j, until)
        for j in listed[2, :done].tolist():
            self._release(j, until)
        if self.rate:
            for j in listed[0, :_flat(f.leg_len, f.leg_moves, f.soc, self.rate, self.arrive_at, listed[0])].tolist():
                self._run_flat(j, until)

    # ----------------------------------------------------------------- the rules
    def _dock_goal(self, j: int, dock: int, t: int) -> int:
        """Where j, booked on the dock on cell `dock`, heads now: the dock, its approach, or NONE (it waits)."""
        q, f = self.queues, self.fleet
        return int(dock_goal(q.dock_first, q.dock_next, self.approach, f.waiting, self.schedule.due, f.dock_of[j], j,
                             f.cell[j], dock, t))

    def _may_go(self, j: int, goal: int, to: int) -> bool:
        """Whether j heads for `to` now: nobody else owning `goal` or queuing for it before j (if another
        robot stands in its way, j joins the goal's queue). `to` is `goal`, or by the `reserve` rule the
        approach of j's dock, taken only while nobody owns it or queues for it."""
        queues = self.queues
        if to != goal:
            return self.owner[to] == NONE and queues.first_for(to) == NONE
        first = queues.first_for(goal)
        if self.owner[goal] != NONE or first not in (NONE, j):
            queues.queue_for(goal, j)
            return False
        queues.claim(goal)
        return True

    def _service(self, j: int) -> int:
        """Steps robot j stays on its goal once there: loading or unloading on a task leg."""
        return self.service_steps if self.fleet.state[j] in TASK_LEGS else 0

    def _arrive(self, j: int, t: int) -> None:
        """j stands on its goal at step t: its event comes after its service, fixed there till then.
        Its goal is free at once unless it stays fixed on it (service, or charging on a dock)."""
        service = self._service(j)
        self.arrive_at[j] = t + service
        self.schedule.at(t + service, j)
        if not service and self.fleet.state[j] != TO_DOCK:
            self._release(j, t)

    def _release(self, j: int, t: int) -> None:
        """j no longer owns its goal: the first robot queued for that cell may try at step t."""
        cell = int(self.goal[j])
        if cell == NONE:
            return
        self.goal[j] = self.owner[cell] = NONE
        self.wake(self.queues.first_for(cell), t)

    def _run_flat(self, j: int, t: int) -> None:
        """j's charge ran out on its leg at step t: the leg ends where it stands (its event now), its goal
        given up and kept as its intent."""
        f = self.fleet
        _fleet.cut(f.intent_state, f.intent_goal, j, int(f.state[j]), int(self.goal[j]))
        self._release(j, t)
        self.arrive_at[j] = t
        self.schedule.at(t, j)

    def _pushed(self, rows: np.ndarray, nxt: np.ndarray, t: int) -> None:
        """Parked robots `rows` were pushed onto their `nxt` cells at step t: they stay there, and pay the
        move (as EpisodeMetrics.moved counts one move each); the idle ones are free where they landed.
        One pushed onto its last move's charge strands there. By the `reserve` dock rule an idle one
        pushed below `threshold + reserve` has an event at t, at which it goes to charge
        (heural.sim.episode.loop, `_on_event`): pushes cost charge, and an idle robot has no event of
        its own to notice it by."""
        f = self.fleet
        self.metrics.pushed(rows.size, f.pushed(rows, nxt, self.charging, self.battery.discharge_per_move))
        self.ledger.pushed(rows[f.state[rows] == IDLE], f.cell, f.soc)
        if self.rate:
            for j in rows.tolist():
                if _spent(0, f.soc[j], self.rate):
                    self._strand(j, t)
        if self.charging and self.battery.reserves:
            idle = rows[f.state[rows] == IDLE]
            for j in idle[f.soc[idle] < self.battery.charge_below].tolist():
                self.schedule.at(t, j)

    def _strand(self, j: int, t: int) -> None:
        """Parked robot j, with no move's charge left at step t (pushed onto its last, or told to set off
        with none), strands where it stands until its rescue (as the loop strands a robot whose leg ran
        flat); a waiting one's wait ends there."""
        f, steps = self.fleet, self.battery.rescue_steps
        self.metrics.waited(_fleet.stop_waiting(f.waiting, f.wait_since, j, t))
        _fleet.strand(f.state, j)
        _metrics.stranded(self.metrics.counts, steps)
        self.schedule.at(t + steps, j)

    def _stuck(self, j: int, t: int) -> None:
        (x, y), (gx, gy) = self.xy[self.fleet.leg_cells[j, self.fleet.leg_len[j] - 1]], self.xy[self.goal[j]]
        raise Stuck(f"step {t}: robot {j} at ({x}, {y}) has been no nearer its goal ({gx}, {gy}) than d = {self.nearest[j]} "
                    f"for {t - self.since[j]} steps ({STATE_NAMES[self.fleet.state[j]]})")


def _scratch(n: int) -> tuple:
    """A step's arrays, not state: the solver's pos, goal and fixed, and _moved's three robot lists."""
    return (np.zeros(n, dtype=np.int32), np.zeros(n, dtype=np.int32), np.zeros(n, dtype=np.bool_),
            np.zeros((3, n), dtype=np.int64))


@njit(cache=True)
def _situation(leg_len, leg_cells, leg_moves, cell, state, soc, rate, arrive_at, owned, pos, goal, fixed):
    """The solver's input: where each robot stands (a leg's last cell is now), its goal (its own cell
    unless it travels) and whether it is fixed (charging, on its goal for its service, or with its
    charge spent at `rate`, 0 for no battery); whether any robot is on a leg."""
    moving = False
    for j in range(cell.shape[0]):
        on_leg = leg_len[j] > 0
        pos[j] = leg_cells[j, leg_len[j] - 1] if on_leg else cell[j]
        travelling = on_leg and arrive_at[j] == NONE
        goal[j] = owned[j] if travelling else pos[j]
        moves = leg_moves[j, leg_len[j] - 1] if on_leg else 0
        fixed[j] = (on_leg and not travelling) or state[j] == CHARGING or (rate > 0 and _spent(moves, soc[j], rate))
        moving = moving or on_leg
    return moving


@njit(cache=True)
def _spent(moves, soc, rate):
    """Whether `moves` moves from `soc` leave no move's charge."""
    return moves >= _fleet._moves_left(soc, rate)


@njit(cache=True)
def _flat(leg_len, leg_moves, soc, rate, arrive_at, out):
    """The robots still travelling whose charge their leg has spent, into `out`; returns how many."""
    n = 0
    for j in range(leg_len.shape[0]):
        if leg_len[j] and arrive_at[j] == NONE and _spent(leg_moves[j, leg_len[j] - 1], soc[j], rate):
            out[n] = j
            n += 1
    return n


@njit(cache=True)
def _moved(nxt, pos, goal, leg_len, arrive_at, rows, index, t, stuck_bound, nearest, since, listed):
    """After a step to t, in `listed`: the parked robots pushed off their cells, the travelling ones on
    their goals, and those whose service ends; each travelling robot's progress noted. Returns the
    three counts and the first robot that has come no nearer its goal for over `stuck_bound` steps."""
    counts = np.zeros(3, dtype=np.int64)
    stuck = NONE
    for j in range(nxt.shape[0]):
        if leg_len[j] == 0:
            kind = 0 if nxt[j] != pos[j] else -1
        elif arrive_at[j] == NONE:
            d = rows[index[j], nxt[j]]
            if d < nearest[j]:
                nearest[j], since[j] = d, t
            elif t - since[j] > stuck_bound and stuck == NONE:
                stuck = j
            kind = 1 if nxt[j] == goal[j] else -1
        else:
            kind = 2 if arrive_at[j] == t else -1
        if kind >= 0:
            listed[kind, counts[kind]] = j
            counts[kind] += 1
    return counts[0], counts[1], counts[2], stuck
