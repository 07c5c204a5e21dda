"""`EventLog`: what happens in an episode, written as rows of a numpy array that observers drain.

The simulator writes each event as one row of a preallocated structured array (`ROW`), at the
cost of one row assignment, instead of calling every observer: a plan's cells and a decision's
LA and probabilities go to flat buffers the row points into. The log grows by doubling when
full. At every `advance` (every step before `until` is final) the log hands its observer
(`heural.sim.episode.observer.Observer`) the rows logged since the last one as one `Events` block
and starts empty again, so an observer such as the MCAP recorder builds its messages in
bulk (it keeps the blocks as bytes, `Events.packed`, and joins them, `joined`). The arrays
are plain numbers, so a compiled simulator can write them as well.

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

    def _row(self) -> int:
        """The index of the next row, growing the array when it is full."""
        i = self.n
        if i == len(self.rows):
            self.rows = _grown(self.rows, i + 1)
        self.n = i + 1
        return i

    def task(self, t: int, task: int, kind: int, robot: int) -> None:
        """Task `task` had event `kind` (a TASK_EVENTS code) at step t; `robot` is -1 until it is assigned."""
        self.n = int(task_row(self.table(1), self.n, t, task, kind, robot))

    def table(self, room: int) -> np.ndarray:
        """The rows as an int64 table [rows, fields] (`joined`), with room for `room` more rows past
        `n`: what compiled code writes task rows into (`task_row`), moving `n` on itself."""
        if self.n + room > len(self.rows):
            self.rows = _grown(self.rows, self.n + room)
        return self.rows.view(np.int64).reshape(-1, _WIDTH)

    def plan(self, leg, state: int) -> None:
        """A leg was planned (heural.planning.planner.Leg) for a robot in RobotState `state`: its cells are copied."""
        lo = self.n_ints
        self.ints, self.n_ints = _put(self.ints, lo, leg.cells)
        i = self._row()
        self.rows[i] = (leg.t0, PLAN, -1, leg.robot, state, 0, lo, self.n_ints, 0, -1, 0.0, 0.0, 0.0, 0.0)

    def decision(self, decision, probs) -> None:
        """A decision was taken (heural.sim.episode.warehouse.Decision); `probs` is the policy's, or None."""
        lo, plo = self.n_ints, self.n_floats
        self.ints, self.n_ints = _put(self.ints, lo, decision.la)
        phi = -1
        if probs is not None:
            self.floats, self.n_floats = _put(self.floats, plo, probs)
            phi = self.n_floats
        cost, i = decision.cost, self._row()
        self.rows[i] = (decision.t, DECISION, decision.task, decision.robot, 0, decision.action, lo, self.n_ints,
                        plo, phi, cost.trto, cost.ttgt, cost.penalty, cost.total)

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

    n = 0

    def table(self, room: int) -> np.ndarray:
        """No room: compiled code is told the episode is unwatched and writes no row."""
        return _NO_ROWS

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
_PHI = ROW.names.index("phi")


@njit(cache=True)
def task_row(table, n, t, task, kind, robot):
    """Row n of `table` (`EventLog.table`) is task `task`'s event `kind` at step t; returns n + 1."""
    table[n, :] = 0
    table[n, 0], table[n, 1], table[n, 2], table[n, 3] = t, kind, task, robot
    table[n, _PHI] = -1
    return n + 1
