"""The dispatch bookkeeping: when and where each robot will be free, and each dock's bookings.

Every robot j is summarised for `select_robot` by `(free_at, end_cell, end_soc)` after
everything it was given (heural.sim.rules.dispatch). The summary is set from the estimate when a
task is assigned, and re-anchored (`reanchor`) on the real plan when a leg is planned or a
charge begins, since a plan may be longer than `d`: the queue of tasks still waiting for
the robot is then folded onto that real end. `dock_free_at[k]` is when dock k's last booked
charge ends. The ledger alone writes these arrays; the other parts ask it by the rule, and the
compiled decision and loop (heural.sim.episode.decision, loop) by this module's kernels (`assign`, `free`,
`book_dock`, `top_up_dock`, `reanchor`).
"""

import numpy as np
from numba import njit

from heural.sim.rules.battery import SOC_EPS
from heural.sim.rules.dispatch import RESERVE, TOP_UP, Dispatcher, Estimates, _after_moves, _begin, _best_dock, _charge_steps, _fold
from heural.sim.episode.fleet import CHARGING, TO_DOCK, TO_ORIGIN
from heural.sim.episode import parts
from heural.sim.episode.parts import Part


# The rows of `Ledger.ints` and of `Ledger.floats`.
FREE_AT, END_CELL = range(2)
END_SOC = 0


class Ledger(Part):
    """`free_at`, `end_cell`, `end_soc` per robot and `dock_free_at` per dock, with the rules that move them."""

    # The per-robot summary is two blocks, its int64 and its float64 rows (heural.sim.episode.parts, ROWS).
    ARRAYS = ("ints", "floats", "dock_free_at")
    ROWS = {"ints": ("free_at", "end_cell"), "floats": ("end_soc",)}

    def __init__(self, dispatcher: Dispatcher, cell: np.ndarray, soc: np.ndarray):
        self.dispatcher = dispatcher
        self.ints = np.stack([np.zeros(len(cell), dtype=np.int64), cell.astype(np.int64)])
        self.floats = soc.astype(np.float64)[None].copy()
        parts.set_rows(self)
        self.dock_free_at = np.zeros(len(dispatcher.docks), dtype=np.int64)

    def estimate(self, origins, dests, carry, now: int) -> Estimates:
        """select_robot's estimates for tasks (origins[i], dests[i]), d(o, d) = carry[i], and every robot,
        as things stand now (the destinations do not enter: the robot's end cell is dests[i] after it)."""
        return self.dispatcher.estimate(origins, carry, now, self.free_at, self.end_cell, self.end_soc,
                                        self.dock_free_at)

    def aside(self, j: int, t: int, cell: int) -> None:
        """Idle robot j was sent aside: it is free where its aside leg ends, at step t on `cell`."""
        self.free_at[j], self.end_cell[j] = t, cell

    def pushed(self, rows: np.ndarray, cells: np.ndarray, socs: np.ndarray) -> None:
        """Idle robots `rows` were pushed aside: each is free where it landed, cells[j] with socs[j]."""
        self.end_cell[rows], self.end_soc[rows] = cells[rows], socs[rows]


@njit(cache=True)
def assign(ints, floats, j, completion, dest, end_soc):
    """Robot j was given a task it completes at step `completion` on `dest` with `end_soc`: it is free after it."""
    ints[FREE_AT, j], ints[END_CELL, j], floats[END_SOC, j] = completion, dest, end_soc


@njit(cache=True)
def free(free_at, end_cell, end_soc, j, t, cell, soc):
    """Robot j is free from step t, on `cell` with `soc`."""
    free_at[j], end_cell[j], end_soc[j] = t, cell, soc


@njit(cache=True)
def book_dock(dock_rows, dock_free_at, cell, soc, t, bat, k=-1):
    """Book the dock where a robot on `cell` with `soc`, free at t, starts charging earliest (or dock k):
    (dock index, the step its charge ends). Its charge begins as the dock rule has it
    (heural.sim.rules.dispatch, `_begin`): `d(cell, dock)` steps after the later of t and the dock's
    last booking (`queue`), or at the later of its arrival and that booking's end (`reserve`)."""
    if k < 0:
        k = _best_dock(dock_rows[:, cell], t, dock_free_at, bat[RESERVE])
    dist = dock_rows[k, cell]
    begin = _begin(t, dock_free_at[k], dist, bat[RESERVE])
    dock_free_at[k] = begin + _charge_steps(_after_moves(soc, dist, bat[0]), bat[3], bat[1])
    return k, dock_free_at[k]


@njit(cache=True)
def top_up_dock(dock_rows, dock_free_at, cell, soc, t, bat):
    """Where a robot left with nothing to do on `cell` at t tops up (opportunistic charging): below
    `Battery.top_up`, the nearest dock (then the lower index) where its charge would begin as it
    arrives, booked by nobody then; -1 above it, or if every dock is booked past its arrival. Only a
    free dock, so that a top-up never makes a robot that needs a charge wait. It is asked once, as the
    robot runs out of work (heural.sim.episode.loop, `_next_job`): an idle robot has no event of its own."""
    best = -1
    if soc >= bat[TOP_UP] - SOC_EPS:
        return best
    for k in range(dock_rows.shape[0]):
        dist = dock_rows[k, cell]
        if _begin(t, dock_free_at[k], dist, bat[RESERVE]) == t + dist and (best < 0 or dist < dock_rows[best, cell]):
            best = k
    return best


@njit(cache=True)
def docked(dock_free_at, k, booked_end, end):
    """A robot plugged into dock k: its charge, booked to end at `booked_end`, ends at `end` (the `reserve`
    rule's bookings, kept to what happens). If it was the dock's last booking, the dock is booked until
    `end`; if it came late, the bookings after it on that dock are as late, and the dock's end moves
    with them. Traffic makes a trip longer than `d`, so without this a late dock looks free early and
    draws robots from docks that really are."""
    if dock_free_at[k] == booked_end:
        dock_free_at[k] = end
    elif end > booked_end:
        dock_free_at[k] += end - booked_end


@njit(cache=True)
def reanchor(state, charge_end, cell, dock_of, task, soc, queue, queue_len, docks, t_end, moves, origin, dest, carry,
             rows, row_of, dock_rows, dock_free_at, charging, bat, free_at, end_cell, end_soc, j):
    """Re-anchor robot j's summary on its leg (ending at step t_end after `moves` moves) or charge, then
    fold its queue onto it (rows[row_of[i]]: the distances to its i-th queued task's origin).

    select_robot compares robots by these figures; a leg that just got planned knows its real end,
    which may be later than the estimate made when the task was assigned. A robot on its way to a
    dock, or queuing for one, is free when its booked charge ends."""
    st = state[j]
    if st == CHARGING:
        t, end, end_charge = charge_end[j], cell[j], bat[3]
    elif st == TO_DOCK:
        t, end, end_charge = charge_end[j], docks[dock_of[j]], bat[3]
    else:
        k = task[j]
        t, end, end_charge = t_end, dest[k], _after_moves(soc[j], moves, bat[0])
        if st == TO_ORIGIN:
            # carry[k] = d(origin, destination): the loaded part of the task.
            t, end_charge = t + carry[k], _after_moves(end_charge, carry[k], bat[0])
    m = queue_len[j]
    if m:
        q = queue[j, :m]
        t, end, end_charge = _fold(rows, row_of, origin[q], carry[q], dest[q], dock_rows, t, end, end_charge,
                                   dock_free_at, docks, charging, bat)
    free_at[j], end_cell[j], end_soc[j] = t, end, end_charge
