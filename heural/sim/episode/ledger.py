"""The dispatch bookkeeping: when and where each robot will be free, and each dock's bookings.

Every robot j is summarised for `select_robot` by `(free_at, end_cell, end_soc)` after
everything it was given (heural.sim.rules.dispatch). The summary is set from the estimate when a
task is assigned, and re-anchored (`reanchor`) on the real plan when a leg is planned or a
charge begins, since a plan may be longer than `d`: the queue of tasks still waiting for
the robot is then folded onto that real end. `dock_free_at[k]` is when dock k's last booked
charge ends. The ledger alone writes these arrays; the other parts ask it by the rule.
"""

import numpy as np

from heural.sim.rules.battery import Battery
from heural.sim.rules.dispatch import Dispatcher, Estimates
from heural.sim.episode.fleet import CHARGING, TO_DOCK, TO_ORIGIN
from heural.sim.episode.parts import Part


class Ledger(Part):
    """`free_at`, `end_cell`, `end_soc` per robot and `dock_free_at` per dock, with the rules that move them."""

    ARRAYS = ("free_at", "end_cell", "end_soc", "dock_free_at")

    def __init__(self, dispatcher: Dispatcher, cell: np.ndarray, soc: np.ndarray):
        self.dispatcher = dispatcher
        self.free_at = np.zeros(len(cell), dtype=np.int64)
        self.end_cell = cell.copy()
        self.end_soc = soc.copy()
        self.dock_free_at = np.zeros(len(dispatcher.docks), dtype=np.int64)

    def estimate(self, origins, dests, carry, now: int) -> Estimates:
        """select_robot's estimates for tasks (origins[i], dests[i]), d(o, d) = carry[i], and every robot,
        as things stand now (the destinations do not enter: the robot's end cell is dests[i] after it)."""
        return self.dispatcher.estimate(origins, carry, now, self.free_at, self.end_cell, self.end_soc,
                                        self.dock_free_at)

    def assign(self, j: int, est: Estimates, i: int, dest: int) -> None:
        """Robot j was given task i of `est` (whose destination is `dest`): it is free after it."""
        self.free_at[j] = est.completion[i, j]
        self.end_cell[j] = dest
        self.end_soc[j] = est.end_soc[i, j]

    def free(self, j: int, t: int, cell: int, soc: float) -> None:
        """Robot j is free from step t, on `cell` with `soc`."""
        self.free_at[j], self.end_cell[j], self.end_soc[j] = t, cell, soc

    def aside(self, j: int, t: int, cell: int) -> None:
        """Idle robot j was sent aside: it is free where its aside leg ends, at step t on `cell`."""
        self.free_at[j], self.end_cell[j] = t, cell

    def pushed(self, rows: np.ndarray, cells: np.ndarray, socs: np.ndarray) -> None:
        """Idle robots `rows` were pushed aside: each is free where it landed, cells[j] with socs[j]."""
        self.end_cell[rows], self.end_soc[rows] = cells[rows], socs[rows]

    def book_dock(self, cell: int, soc: float, t: int, battery: Battery) -> tuple[int, int]:
        """Book the dock where a robot on `cell` with `soc`, free at t, starts charging earliest.

        Returns (dock index, the step its charge ends). The robot sets off once the robot
        booked before it has charged, so its charge begins `d(cell, dock)` steps after the
        later of t and the dock's last booking.
        """
        k = self.dispatcher.nearest_dock(cell, t, self.dock_free_at)
        dist = int(self.dispatcher.dock_rows[k, cell])
        begin = max(t, int(self.dock_free_at[k])) + dist
        self.dock_free_at[k] = begin + battery.charge_steps(battery.after_moves(soc, dist))
        return k, int(self.dock_free_at[k])

    def reanchor(self, j: int, fleet, leg_end, tasks, docks, distances, battery: Battery) -> None:
        """Re-anchor robot j's summary on its leg or charge, then fold its queue onto it.

        select_robot compares robots by these figures; a leg that just got planned knows its
        real end, which may be later than the estimate made when the task was assigned.
        `leg_end(j)` is (step, moves) at the end of j's leg (heural.sim.motion.protocol.Motion.leg_end).
        A robot on its way to a dock, or queuing for one, is free when its booked charge ends.
        """
        st = int(fleet.state[j])
        if st == CHARGING:
            t, cell, soc = int(fleet.charge_end[j]), int(fleet.cell[j]), battery.charge_to
        elif st == TO_DOCK:
            t, cell, soc = int(fleet.charge_end[j]), int(docks[fleet.dock_of[j]]), battery.charge_to
        else:
            task = int(fleet.task[j])
            cell = int(tasks.dest[task])
            t, moves = leg_end(j)
            soc = battery.after_moves(fleet.soc[j], moves)
            if st == TO_ORIGIN:
                carry = distances.d(int(tasks.origin[task]), cell)
                t, soc = t + carry, battery.after_moves(soc, carry)
        if fleet.queue_len[j]:
            queue = fleet.queued(j)
            t, cell, soc = self.dispatcher.fold(tasks.origin[queue], tasks.dest[queue], tasks.carry[queue], t, cell, soc,
                                                self.dock_free_at)
        self.free(j, t, cell, soc)
