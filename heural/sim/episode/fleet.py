"""The fleet: every robot's state as arrays, one row per robot j (POGEMA's lesson).

A robot is described by a few fields that only make sense together. `state` is what it is
doing (`RobotState`, the names the MCAP record uses); `waiting` says it holds its cell until
it may plan its next leg, the one `intent` names; a robot on a leg has that leg's cells in
its row of the leg buffer. The legal combinations, outside a call into the simulator, are
tabled in heural.sim.episode.states (`Fleet.violations` checks them). The fleet alone writes
these fields: the other parts ask it by the rule (`head_for`, `set_off`, `send_aside`,
`begin_charge`, `strand`, ...). Parked robots (idle ones, and waiting ones, with a move's
charge left) are the ones the planner may send aside: `movable` derives them, so no flag can drift.

Legs are kept in a buffer as wide as the longest leg a plan can have (it widens for a longer
one, such as a step-wise planner's leg, which grows by a cell a step: `follow`), with the
cumulative moves along each, so where every robot stands at a step, and its SOC, is one
vectorised look-up, and copying the fleet is copying arrays. Each robot's queue of tasks
assigned and not yet started is a row of another such buffer (`queue`, `queue_len`).
"""

import numpy as np
from numba import njit

from heural.planning.planner import Leg
from heural.sim.rules import battery as _battery
from heural.sim.episode import parts
from heural.sim.episode.parts import Part
from heural.sim.episode.states import (CHARGING, IDLE, STATE_NAMES, TASK_LEGS, TO_DEST, TO_DOCK,  # noqa: F401
                                       TO_ORIGIN, ASIDE, STRANDED, RobotState, violations)

NONE = -1

# Per-robot fields, each a row of one block per dtype (so a compiled call takes three arrays, not
# fourteen: numba unboxes each argument): name -> initial value. The rows' numbers are named below.
INTS = {
    "cell": NONE,                        # where the robot stands, or where its current leg started
    "state": IDLE, "task": NONE,         # task: the one it carries out, or NONE
    "intent_state": NONE, "intent_goal": NONE,
    "wait_since": NONE,                  # step it began to wait
    "charge_start": 0, "charge_end": 0,  # charge_end: when its booked charge ends (TO_DOCK) or ends (CHARGING)
    "dock_of": NONE, "leg_t0": 0,
    "leg_len": 0,                        # cells of its current leg; 0: no leg
    "queue_len": 0,                      # tasks in its queue
}
CELL, STATE, TASK, INTENT_STATE, INTENT_GOAL, WAIT_SINCE, CHARGE_START, CHARGE_END, DOCK_OF, LEG_T0, LEG_LEN, \
    QUEUE_LEN = range(len(INTS))
FLOATS = {"soc": 100.0}    # SOC where it stands (at the start of its leg, or of its charge)
FLAGS = {"waiting": False}
SOC = WAITING = 0          # their rows
# Room for queued tasks a robot's row starts with; it widens for more (`queue_room`).
_QUEUE_WIDTH = 4
# The battery rule's compiled twins (heural.sim.rules.battery writes each once).
_after_moves, _moves_left, _after_charging = (njit(cache=True)(f) for f in (_battery.after_moves, _battery.moves_left,
                                                                             _battery.after_charging))


class Fleet(Part):
    """Every robot's fields (module docstring), their queues of assigned tasks, and their legs."""

    ARRAYS = ("ints", "floats", "flags", "leg_cells", "leg_moves", "queue")
    ROWS = {"ints": tuple(INTS), "floats": tuple(FLOATS), "flags": tuple(FLAGS)}

    def __init__(self, n: int, leg_width: int, cell: np.ndarray, soc: np.ndarray):
        """n robots, idle on `cell` with `soc`; legs of up to `leg_width` cells fit without widening."""
        self.n = n
        self.rows = np.arange(n)
        self.ints, self.floats, self.flags = (np.repeat(np.array(list(fields.values()), dtype=dtype)[:, None], n, axis=1)
                                              for fields, dtype in ((INTS, np.int64), (FLOATS, np.float64), (FLAGS, bool)))
        parts.set_rows(self)
        self.cell[:], self.soc[:] = cell, soc
        self.leg_cells = np.zeros((n, leg_width), dtype=np.int32)
        self.leg_moves = np.zeros((n, leg_width), dtype=np.int32)
        # Tasks assigned to robot j and not yet started, in order: queue[j, :queue_len[j]].
        self.queue = np.full((n, _QUEUE_WIDTH), NONE, dtype=np.int64)

    # ----------------------------------------------------------------- tasks
    def queue_room(self, j: int) -> None:
        """Robot j's queue has room for one more task (widened if it had not): `enqueue` needs it."""
        m = int(self.queue_len[j])
        if m == self.queue.shape[1]:
            self.queue = np.pad(self.queue, ((0, 0), (0, m)), constant_values=NONE)

    # ----------------------------------------------------------------- what a robot does
    def head_for(self, j: int, state: int) -> None:
        """Robot j is to head for a goal in `state` (it sets off, or waits for its turn)."""
        head_for(self.state, j, state)

    def set_off(self, j: int, leg: Leg, t: int) -> int:
        """Robot j sets off along `leg` at step t, towards its goal: returns the steps it waited first."""
        self.room(len(leg.cells))
        return int(set_off(self.waiting, self.wait_since, self.intent_state, self.intent_goal, self.leg_t0,
                           self.leg_len, self.leg_cells, self.leg_moves, j, leg.t0, leg.cells, t))

    def send_aside(self, j: int, leg: Leg, t: int) -> int:
        """The planner sends parked robot j along `leg` from step t; a waiting robot resumes its intent
        afterwards. Returns the steps it waited."""
        if not self.waiting[j]:
            self.intent_state[j] = self.intent_goal[j] = NONE
        waited = self._stop_waiting(j, t)
        self.state[j] = ASIDE
        self._start_leg(j, leg)
        return waited

    def pushed(self, rows: np.ndarray, cells: np.ndarray, charging: bool, rate: float) -> int:
        """Parked robots `rows` were pushed one move onto cells[j], where they stay: the moves their SOC did not cover."""
        return _push(rows, cells, self.cell, self.soc, charging, rate)

    # ----------------------------------------------------------------- legs
    def _start_leg(self, j: int, leg: Leg) -> None:
        """Robot j follows `leg` from its first step on."""
        self.room(len(leg.cells))
        begin_leg(self.leg_t0, self.leg_len, self.leg_cells, self.leg_moves, j, leg.t0, leg.cells)

    def room(self, cells: int) -> None:
        """The leg buffer holds legs of `cells` cells (widened if it did not); a compiled caller
        is given legs that fit (a plan spans at most the width it starts with, heural.planning.settings)."""
        if cells > self.leg_cells.shape[1]:
            self._widen(cells)

    def follow(self, cells: np.ndarray) -> None:
        """Every robot on a leg stands on `cells[j]` one step after its leg's last: the leg grows by that cell."""
        if self.n and int(self.leg_len.max()) >= self.leg_cells.shape[1]:
            self._widen(2 * self.leg_cells.shape[1])
        _follow(cells, self.leg_len, self.leg_cells, self.leg_moves)

    def _widen(self, width: int) -> None:
        grow = ((0, 0), (0, width - self.leg_cells.shape[1]))
        self.leg_cells, self.leg_moves = np.pad(self.leg_cells, grow), np.pad(self.leg_moves, grow)

    def leg_end(self, j: int) -> tuple[int, int, int]:
        """(step, cell, moves) at the end of robot j's current leg."""
        m = int(self.leg_len[j])
        return int(self.leg_t0[j]) + m - 1, int(self.leg_cells[j, m - 1]), int(self.leg_moves[j, m - 1])

    def moves_until(self, j: int, t: int) -> int:
        """Moves robot j made on its current leg from its start up to step t."""
        k = min(max(t - int(self.leg_t0[j]), 0), int(self.leg_len[j]) - 1)
        return int(self.leg_moves[j, k])

    def legs(self) -> list[tuple[int, int, np.ndarray]]:
        """(robot, t0, cells) of every leg under way (the episode's end counts what each did)."""
        cells, t0 = self.leg_cells, self.leg_t0.tolist()
        return [(j, t0[j], cells[j, :m]) for j, m in enumerate(self.leg_len.tolist()) if m]

    def at(self, steps: np.ndarray, battery, charging: bool) -> tuple[np.ndarray, np.ndarray]:
        """(cells int64 [T, N], SOC float64 [T, N]): where each robot stands at each of `steps`, and
        its SOC, counting its leg's moves or its charge so far (SOC stays put without charging).

        Steps must be no earlier than the start of the robots' current legs or charges.
        """
        steps = np.asarray(steps, dtype=np.int64)
        cells = np.empty((len(steps), self.n), dtype=np.int64)
        socs = np.empty((len(steps), self.n))
        _at(steps, self.leg_t0, self.leg_len, self.leg_cells, self.leg_moves, self.cell, self.soc,
            (self.state == CHARGING) & ~self.waiting, self.charge_start, charging,
            battery.discharge_per_move, battery.charge_per_step, battery.charge_to, cells, socs)
        return cells, socs

    # ----------------------------------------------------------------- waiting; who may be moved; invariants
    def wait(self, j: int, state: int, goal: int, t: int) -> None:
        """Robot j holds its cell from step t (or from when it began to wait) until it may head for `goal` in `state`."""
        wait(self.waiting, self.wait_since, self.intent_state, self.intent_goal, j, state, goal, t)

    def _stop_waiting(self, j: int, t: int) -> int:
        """Robot j sets off at step t: the steps it waited (0 if it was not waiting)."""
        return int(stop_waiting(self.waiting, self.wait_since, j, t))

    def movable(self, planning: int, rate: float) -> np.ndarray:
        """Parked robots the planner may send aside while `planning` plans: idle or waiting, a move left at `rate`."""
        return _movable(self.state, self.waiting, self.soc, rate, planning)

    def violations(self) -> list[str]:
        """The robots whose fields break the table of legal combinations (heural.sim.episode.states), one line each."""
        return violations(self)


@njit(cache=True)
def enqueue(queue, queue_len, j, task):
    """Robot j was given `task`: it joins the end of j's queue (which has room: `Fleet.queue_room`)."""
    queue[j, queue_len[j]] = task
    queue_len[j] += 1


@njit(cache=True)
def take_task(queue, queue_len, task, j):
    """Robot j starts the first task of its queue: it carries it out from now; returns it."""
    m, first = queue_len[j], queue[j, 0]
    queue[j, :m - 1] = queue[j, 1:m].copy()
    queue_len[j] = m - 1
    task[j] = first
    return first


@njit(cache=True)
def deliver(task, j):
    """Robot j delivered its task."""
    task[j] = NONE


@njit(cache=True)
def stand_idle(state, intent_state, intent_goal, j):
    """Robot j has nothing to do: idle, with no intent."""
    state[j], intent_state[j], intent_goal[j] = IDLE, NONE, NONE


@njit(cache=True)
def book_dock(dock_of, charge_end, j, k, end):
    """Robot j booked dock k for a charge that ends at step `end`."""
    dock_of[j], charge_end[j] = k, end


@njit(cache=True)
def begin_charge(state, charge_start, charge_end, j, t, end):
    """Robot j, on its dock, charges from step t to step `end`."""
    state[j], charge_start[j], charge_end[j] = CHARGING, t, end


@njit(cache=True)
def charged(soc, state, intent_state, intent_goal, j, charge_to):
    """Robot j's charge ended at `charge_to`: it is idle on its dock."""
    soc[j] = charge_to
    stand_idle(state, intent_state, intent_goal, j)


@njit(cache=True)
def end_leg(cell, leg_len, leg_cells, leg_moves, j):
    """Robot j stands on its leg's last cell, leg done; returns (moves, steps) of the leg."""
    m = leg_len[j]
    cell[j] = leg_cells[j, m - 1]
    leg_len[j] = 0
    return leg_moves[j, m - 1], m - 1


@njit(cache=True)
def spent(soc, j, left):
    """Robot j stands at the end of its leg with SOC `left` (what the leg's moves left it)."""
    soc[j] = left


@njit(cache=True)
def head_for(state, j, s):
    """Robot j is to head for a goal in RobotState `s`."""
    state[j] = s


@njit(cache=True)
def wait(waiting, wait_since, intent_state, intent_goal, j, state, goal, t):
    """Robot j holds its cell from step t (or from when it began to wait) until it may head for `goal` in `state`."""
    if not waiting[j]:
        wait_since[j] = t
    waiting[j] = True
    intent_state[j], intent_goal[j] = state, goal


@njit(cache=True)
def stop_waiting(waiting, wait_since, j, t):
    """Robot j sets off at step t: the steps it waited (0 if it was not waiting)."""
    waited = t - wait_since[j] if waiting[j] else 0
    waiting[j] = False
    return waited


@njit(cache=True)
def begin_leg(leg_t0, leg_len, leg_cells, leg_moves, j, t0, path):
    """Robot j follows `path` from step t0 on (it fits the leg buffer: `Fleet.room`)."""
    leg_t0[j], leg_len[j] = t0, path.shape[0]
    _store(path, leg_cells[j], leg_moves[j])


@njit(cache=True)
def set_off(waiting, wait_since, intent_state, intent_goal, leg_t0, leg_len, leg_cells, leg_moves, j, t0, path, t):
    """Robot j sets off along `path` (from step t0) at step t, towards its goal: returns the steps it waited."""
    waited = stop_waiting(waiting, wait_since, j, t)
    intent_state[j] = intent_goal[j] = NONE
    begin_leg(leg_t0, leg_len, leg_cells, leg_moves, j, t0, path)
    return waited


@njit(cache=True)
def _store(path, cells, moves):
    """Write a leg's cells into a robot's row, with the moves made up to each step."""
    cells[0], moves[0] = path[0], 0
    for k in range(1, path.shape[0]):
        cells[k] = path[k]
        moves[k] = moves[k - 1] + (path[k] != path[k - 1])


@njit(cache=True)
def _follow(cells, leg_len, leg_cells, leg_moves):
    for j in range(leg_len.shape[0]):
        k = leg_len[j]
        if k > 0:
            leg_cells[j, k] = cells[j]
            leg_moves[j, k] = leg_moves[j, k - 1] + (cells[j] != leg_cells[j, k - 1])
            leg_len[j] = k + 1


@njit(cache=True)
def _movable(state, waiting, soc, rate, planning):
    movable = np.empty(state.shape[0], dtype=np.bool_)
    for j in range(state.shape[0]):
        movable[j] = (waiting[j] or state[j] == IDLE) and (rate == 0 or _moves_left(soc[j], rate) > 0)
    movable[planning] = False
    return movable


@njit(cache=True)
def cut(intent_state, intent_goal, j, s, goal):
    """Robot j's leg in RobotState s ends short of `goal`, where its charge runs out: the goal stays its intent."""
    intent_state[j], intent_goal[j] = s, goal


@njit(cache=True)
def strand(state, j):
    """Robot j ran flat where it stands: a fixed obstacle, its intent (the leg it resumes) kept."""
    state[j] = STRANDED


@njit(cache=True)
def rescued(soc, j, level):
    """Robot j was charged in place to `level` (its rescue)."""
    soc[j] = max(soc[j], level)


@njit(cache=True)
def _at(steps, leg_t0, leg_len, leg_cells, leg_moves, cell, soc, on_dock, charge_start, charging, rate,
        per_step, charge_to, cells, socs):
    """Fleet.at's kernel: cell and SOC of every robot at every step."""
    for i in range(steps.shape[0]):
        t = steps[i]
        for j in range(cell.shape[0]):
            if leg_len[j] > 0:
                k = min(max(t - leg_t0[j], 0), leg_len[j] - 1)
                cells[i, j] = leg_cells[j, k]
                socs[i, j] = _after_moves(soc[j], leg_moves[j, k], rate) if charging else soc[j]
            else:
                cells[i, j] = cell[j]
                on = charging and on_dock[j]
                socs[i, j] = _after_charging(soc[j], t - charge_start[j], per_step, charge_to) if on else soc[j]


@njit(cache=True)
def _push(rows, nxt, cell, soc, charging, rate):
    """A push (heural.sim.motion.stepwise, Moves): robots `rows` stand on nxt[j], one move on; returns how many
    of those moves their SOC did not cover."""
    empty = 0
    for j in rows:
        cell[j] = nxt[j]
        if charging:
            empty += max(0, 1 - _moves_left(soc[j], rate))
            soc[j] = _after_moves(soc[j], 1, rate)
    return empty
