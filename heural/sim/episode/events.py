"""`EventLog`: what happens in an episode, written as rows of a numpy array that observers drain.

The simulator writes each event as one row of a preallocated structured array (`ROW`), at the
cost of one row assignment, instead of calling every observer: a plan's cells and a decision's
LA and probabilities go to flat buffers the row points into. The log grows by doubling when
full. At every `advance` (every step before `until` is final) the log hands its observer
(`heural.sim.episode.observer.Observer`) the rows logged since the last one as one `Events` block
and starts empty again, so an observer such as the MCAP recorder builds its messages in
bulk (it keeps the blocks as bytes, `Events.packed`, and joins them, `joined`). The arrays
are plain numbers, and each kind of row is written by one kernel (`task_row`, `plan_row`,
`decision_row`), which the compiled loop calls as well as this log's methods.

An unwatched episode (training, a rollout's fork) has `UNLOGGED`, which writes nothing.
"""

from typing import NamedTuple

import numpy as np
from numba import njit

# What a row is: a task event (the task's event names, in their codes' order), a plan or a decision.
TASK_EVENTS = ("arrived", "la_enter", "assigned", "picked", "delivered")
ARRIVED, LA_ENTER, ASSIGNED, PICKED, DELIVERED = range(len(TASK_EVENTS))
PLAN, DECISION = len(TASK_EVENTS), len(TASK_EVENTS) + 1

ROW = np.dtype([
    ("t", np.int64),         # the step: of the task event, the leg's first step, the decision
    ("kind", np.int64),      # a task event's code, PLAN or DECISION
    ("task", np.int64),      # the task (task events, decisions)
    ("robot", np.int64),     # the robot (-1 for a task not yet assigned)
    ("state", np.int64),     # a plan's RobotState
    ("action", np.int64),    # a decision's LA slot
    ("lo", np.int64),        # ints[lo:hi]: a plan's cells, a decision's LA task ids
    ("hi", np.int64),
    ("plo", np.int64),       # floats[plo:phi]: a decision's probabilities; phi < plo when it has none
    ("phi", np.int64),
    ("trto", np.float64),    # a decision's equation 1 figures
    ("ttgt", np.float64),
    ("penalty", np.float64),
    ("cost", np.float64),
])
# Every field is 8 bytes, so rows are also a plain int64 table (`joined`; the floats' bits copy unchanged).
_WIDTH = len(ROW.names)
_INTS = slice(ROW.names.index("lo"), ROW.names.index("hi") + 1)
_FLOATS = slice(ROW.names.index("plo"), ROW.names.index("phi") + 1)


class Events(NamedTuple):
    """The rows logged since the last drain, and the buffers they point into (valid during the call)."""

    rows: np.ndarray
    ints: np.ndarray
    floats: np.ndarray

    def packed(self) -> tuple[bytes, bytes, bytes]:
        """The block's arrays as bytes: the cheapest copy that outlives the log's buffers (`joined`)."""
        return self.rows.tobytes(), self.ints.tobytes(), self.floats.tobytes()


def joined(rows: list[bytes], ints: list[bytes], floats: list[bytes]) -> Events:
    """Blocks drained one after the other, each as its three arrays' bytes (`Events.packed`), as one
    block: each row's offsets moved to where its block's buffers land in the joined ones."""
    table = np.frombuffer(b"".join(rows), np.int64).reshape(-1, _WIDTH).copy()
    sizes = np.array([list(map(len, part)) for part in (rows, ints, floats)], np.int64).T // [ROW.itemsize, 8, 8]
    starts = np.cumsum(sizes, axis=0) - sizes
    table[:, _INTS] += np.repeat(starts[:, 1], sizes[:, 0])[:, None]
    table[:, _FLOATS] += np.repeat(starts[:, 2], sizes[:, 0])[:, None]
    return Events(table.view(ROW).reshape(-1), np.frombuffer(b"".join(ints), np.int64),
                  np.frombuffer(b"".join(floats), np.float64))


def _grown(array: np.ndarray, need: int) -> np.ndarray:
    """`array` copied into one twice as long (or longer, until `need` entries fit)."""
    size = len(array)
    while size < need:
        size *= 2
    new = np.empty(size, array.dtype)
    new[:len(array)] = array
    return new


def _put(buffer: np.ndarray, n: int, values) -> tuple[np.ndarray, int]:
    """`values` written into `buffer` from entry n on, grown if they do not fit: (the buffer, n + len(values))."""
    hi = n + len(values)
    if hi > len(buffer):
        buffer = _grown(buffer, hi)
    buffer[n:hi] = values
    return buffer, hi


class EventLog:
    """The event log of one watched episode, drained into `observer` at every advance and at the finish
    (an observer's own log of what it gathered, such as the recorder's batch, has none)."""

    def __init__(self, observer=None, rows: int = 1024, ints: int = 16384):
        self.observer = observer
        self.rows = np.zeros(rows, ROW)
        self.ints = np.zeros(ints, np.int64)
        self.floats = np.zeros(rows, np.float64)
        self.n = self.n_ints = self.n_floats = 0

    def task(self, t: int, task: int, kind: int, robot: int) -> None:
        """Task `task` had event `kind` (a TASK_EVENTS code) at step t; `robot` is -1 until it is assigned."""
        self.n = int(task_row(self.table(1), self.n, t, task, kind, robot))

    def table(self, room: int) -> np.ndarray:
        """The rows as an int64 table [rows, fields] (`joined`), with room for `room` more rows past
        `n`: what compiled code writes task rows into (`task_row`), moving `n` on itself."""
        if self.n + room > len(self.rows):
            self.rows = _grown(self.rows, self.n + room)
        return self.rows.view(np.int64).reshape(-1, _WIDTH)

    def ints_room(self, room: int) -> np.ndarray:
        """The buffer of plans' cells and decisions' LA ids, with room for `room` more past `n_ints`:
        what compiled code writes a plan's cells into (`plan_row`), moving `n_ints` on itself."""
        if self.n_ints + room > len(self.ints):
            self.ints = _grown(self.ints, self.n_ints + room)
        return self.ints

    def plan(self, leg, state: int) -> None:
        """A leg was planned (heural.planning.planner.Leg) for a robot in RobotState `state`: its cells are copied."""
        self.n, self.n_ints = (int(n) for n in plan_row(self.table(1), self.n, self.ints_room(len(leg.cells)),
                                                        self.n_ints, leg.t0, leg.robot, state, leg.cells))

    def decision(self, decision, probs) -> None:
        """A decision was taken (heural.sim.episode.warehouse.Decision); `probs` is the policy's, or None."""
        cost, la, i = decision.cost, np.asarray(decision.la, dtype=np.int64), self.n
        self.n, self.n_ints = (int(n) for n in decision_row(
            self.table(1), i, self.ints_room(len(la)), self.n_ints, decision.t, decision.task, decision.robot,
            decision.action, la, cost.trto, cost.ttgt, cost.penalty, cost.total))
        if probs is not None:
            plo = self.n_floats
            self.floats, self.n_floats = _put(self.floats, plo, probs)
            self.rows[i]["plo"], self.rows[i]["phi"] = plo, self.n_floats

    def drain(self) -> Events:
        """The rows logged since the last drain; the log starts empty again."""
        events = Events(self.rows[:self.n], self.ints[:self.n_ints], self.floats[:self.n_floats])
        self.n = self.n_ints = self.n_floats = 0
        return events

    def advance(self, wh, until: int) -> None:
        """The episode moves on to step `until`: the observer gets the events so far."""
        self.observer.advance(wh, self.drain(), until)

    def finish(self, wh) -> None:
        """The last task was delivered (the warehouse advanced past its step just before)."""
        self.observer.finish(wh)


class Unlogged:
    """The log of an unwatched episode: it writes nothing and has nobody to tell."""

    n = n_ints = 0

    def table(self, room: int) -> np.ndarray:
        """No room: compiled code is told the episode is unwatched and writes no row."""
        return _NO_ROWS

    def ints_room(self, room: int) -> np.ndarray:
        """No room, as `table`."""
        return _NO_INTS

    def task(self, t: int, task: int, kind: int, robot: int) -> None:
        """Nothing is logged."""

    def plan(self, leg, state: int) -> None:
        """Nothing is logged."""

    def decision(self, decision, probs) -> None:
        """Nothing is logged."""

    def advance(self, wh, until: int) -> None:
        """Nobody watches."""

    def finish(self, wh) -> None:
        """Nobody watches."""


UNLOGGED = Unlogged()
_NO_ROWS = np.zeros((0, _WIDTH), dtype=np.int64)
_NO_INTS = np.zeros(0, dtype=np.int64)
_STATE, _ACTION, _LO, _HI, _PHI, _TRTO = (ROW.names.index(name) for name in ("state", "action", "lo", "hi", "phi",
                                                                             "trto"))


@njit(cache=True)
def room(n_tasks, k, n):
    """The rows the episode loop may log between two of its stops, at most (heural.sim.episode.loop): each
    task's arrival and LA entry, the LA's own, a few per robot (its pick, delivery and plans), and a margin
    that also holds a decision's or a plan's own rows. A log hands compiled code a table with this much
    room (`EventLog.table`)."""
    return 2 * (n_tasks + k) + 8 * n + 64


@njit(cache=True)
def has_room(rows, n_rows, ints, n_ints, n_tasks, k, n, cells):
    """Whether a watched episode's log has `room` rows left and `cells` more ints, for a decision or a plan
    and the rows until the loop's next stop: if not, compiled code leaves that decision or plan to
    Python, which grows the log (`EventLog.table`, `ints_room`) before its next call."""
    return rows.shape[0] - n_rows >= room(n_tasks, k, n) and ints.shape[0] - n_ints >= cells


@njit(cache=True)
def task_row(table, n, t, task, kind, robot):
    """Row n of `table` (`EventLog.table`) is task `task`'s event `kind` at step t; returns n + 1. An unwatched
    episode's table has no rows: nothing is written, and n is returned."""
    if not table.shape[0]:
        return n
    if n == table.shape[0]:
        raise RuntimeError("the event log's table has no room left: the warehouse gives it too little")
    table[n, :] = 0
    table[n, 0], table[n, 1], table[n, 2], table[n, 3] = t, kind, task, robot
    table[n, _PHI] = -1
    return n + 1


@njit(cache=True)
def plan_row(table, n, ints, n_ints, t, robot, state, cells):
    """Row n of `table` is a plan: `robot`'s leg in RobotState `state` from step t over `cells`, which are
    copied into `ints` from n_ints on; returns (n + 1, n_ints + len(cells))."""
    hi = n_ints + cells.shape[0]
    ints[n_ints:hi] = cells
    table[n, :] = 0
    table[n, 0], table[n, 1], table[n, 2], table[n, 3], table[n, _STATE] = t, PLAN, -1, robot, state
    table[n, _LO], table[n, _HI], table[n, _PHI] = n_ints, hi, -1
    return n + 1, hi


@njit(cache=True)
def decision_row(table, n, ints, n_ints, t, task, robot, slot, la, trto, ttgt, penalty, cost):
    """Row n of `table` is a decision at step t: the task in LA `slot` to `robot`, of the LA's task ids `la`
    (copied into `ints` from n_ints on) and equation 1's figures, without probabilities (phi < plo; a
    policy's are set on the row afterwards, `EventLog.decision`); returns (n + 1, n_ints + len(la))."""
    hi = n_ints + la.shape[0]
    ints[n_ints:hi] = la
    table[n, :] = 0
    table[n, 0], table[n, 1], table[n, 2], table[n, 3], table[n, _ACTION] = t, DECISION, task, robot, slot
    table[n, _LO], table[n, _HI], table[n, _PHI] = n_ints, hi, -1
    # The figures' bits, as the structured row holds them (`joined`).
    figures = np.array([trto, ttgt, penalty, cost]).view(np.int64)
    table[n, _TRTO:_TRTO + 4] = figures
    return n + 1, hi
