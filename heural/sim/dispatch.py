"""Completion estimates and `select_robot` (the paper's robot-selection heuristic, docs/model.md, select_robot).

Every robot j is summarised by where and when it will be free after everything it was
already given (`free_at`, `end_cell`, `end_soc`). A task (o, d) given to j starts at
`t_exec = max(now, free_at)` from `end_cell` and ends `d(end, o) + d(o, d)` steps later,
unless the trip would leave j below the charging threshold: then j first goes to the dock
where it can start charging earliest, charges to `charge_to`, and starts from the dock.
All of it is estimated with the static distance `d`, for every (task, robot) pair at once.
"""

from typing import NamedTuple

import numpy as np
from numba import njit

from heural.sim import battery as _battery
from heural.sim.battery import Battery

# The battery rule's compiled twins (heural.sim.battery writes each once).
_after_moves = njit(cache=True)(_battery.after_moves)
_charge_steps = njit(cache=True)(_battery.charge_steps)
_needs_charge = njit(cache=True)(_battery.needs_charge)


class Estimates(NamedTuple):
    """Per (task i, robot j): when j would start and finish task i, from where, and at what SOC
    (a named tuple: one is made per decision)."""

    t_exec: np.ndarray      # int64 [K, N]
    completion: np.ndarray  # int64 [K, N]
    start: np.ndarray       # int64 [K, N]: the cell j starts the task from (its end cell or a dock)
    trto: np.ndarray        # int64 [K, N]: d(start, o)
    end_soc: np.ndarray     # float64 [K, N]: SOC when the task is delivered
    dock: np.ndarray        # int64 [K, N]: dock index of the charging detour, -1 for none
    carry: np.ndarray       # int64 [K]: d(o, d), the loaded part of each task

    def select_robot(self, i: int) -> int:
        """The robot that finishes task i earliest; ties go to the lower robot id."""
        return int(self.completion[i].argmin())


class Dispatcher:
    """Static data the estimates need: distances, docks, battery."""

    def __init__(self, distances, docks: np.ndarray, battery: Battery, charging: bool):
        self.distances = distances
        self.docks = np.asarray(docks, dtype=np.int64)
        self.dock_rows = np.stack([distances.row(int(k)) for k in self.docks]).astype(np.int64)
        self.battery = battery
        self.charging = charging
        self._bat = np.array([battery.discharge_per_move, battery.charge_per_step,
                              battery.threshold, battery.charge_to])

    def estimate(self, origins, carry, now: int, free_at, end_cell, end_soc, dock_free_at) -> Estimates:
        """Estimates for tasks from origins[i] with d(o, d) carry[i], and robots summarised by the three arrays."""
        rows, row_of = self.distances.rows_for(origins)
        ints = np.empty((5, len(origins), len(end_cell)), dtype=np.int64)
        end_soc_out = np.empty(ints.shape[1:])
        _estimate(rows, row_of, origins, carry, self.dock_rows, now, free_at, end_cell, end_soc,
                  dock_free_at, self.docks, self.charging, self._bat, ints, end_soc_out)
        return Estimates(ints[0], ints[1], ints[2], ints[3], end_soc_out, ints[4], carry)

    def fold(self, origins, dests, carry, t: int, cell: int, soc: float, dock_free_at) -> tuple[int, int, float]:
        """(free time, end cell, end SOC) of a robot free at `t` on `cell` with `soc` once it has done
        tasks (origins[i], dests[i]) with d(o, d) carry[i] in order, each estimated as `estimate` would."""
        rows, row_of = self.distances.rows_for(origins)
        t, cell, soc = _fold(rows, row_of, origins, carry, dests, self.dock_rows, t, cell, soc, dock_free_at,
                             self.docks, self.charging, self._bat)
        return int(t), int(cell), float(soc)

    def nearest_dock(self, cell: int, t_avail: int, dock_free_at) -> int:
        """The dock index where a robot at `cell`, free at `t_avail`, starts charging earliest."""
        return int(_best_dock(self.dock_rows[:, cell], t_avail, dock_free_at))


@njit(cache=True)
def _best_dock(to_dock, t_avail, dock_free_at):
    """The dock where charging starts earliest, then the nearest, then the lowest index.

    A robot sets off for a dock only once the robot before it in that dock's queue has
    charged (see Warehouse._go_charge), so it starts charging `d(cell, dock)` steps after
    the later of its own free time and the dock's.
    """
    best = 0
    best_begin = max(t_avail, dock_free_at[0]) + to_dock[0]
    for k in range(1, to_dock.shape[0]):
        begin = max(t_avail, dock_free_at[k]) + to_dock[k]
        if begin < best_begin or (begin == best_begin and to_dock[k] < to_dock[best]):
            best, best_begin = k, begin
    return best


@njit(cache=True)
def _estimate(rows, row_of, origins, carry, dock_rows, now, free_at, end_cell, end_soc,
              dock_free_at, docks, charging, bat, ints, end_soc_out):
    """Fill ints = (t_exec, completion, start, trto, dock) and end_soc_out, each [K, N].

    `rows[row_of[i]]` holds the distances from every cell to origins[i]; `dock_rows[k]` to dock k.
    """
    to_dock = np.empty(dock_rows.shape[0], dtype=np.int64)
    for j in range(ints.shape[2]):
        _column(rows, row_of, origins, carry, dock_rows, max(now, free_at[j]), end_cell[j], end_soc[j],
                dock_free_at, docks, charging, bat, ints, end_soc_out, j, to_dock)


@njit(cache=True)
def _column(rows, row_of, origins, carry, dock_rows, t_avail, cell, soc, dock_free_at, docks, charging,
            bat, ints, end_soc_out, j, to_dock):
    """Column j of `_estimate`: a robot free at `t_avail` on `cell` with `soc`, against every task."""
    rate, per_step, threshold, charge_to = bat[0], bat[1], bat[2], bat[3]
    k = -1
    charged = 0
    for i in range(ints.shape[1]):
        to_origin = np.int64(rows[row_of[i], cell])
        trip = to_origin + carry[i]
        if charging and _needs_charge(soc, trip, rate, threshold):
            if k < 0:
                for d in range(to_dock.shape[0]):
                    to_dock[d] = dock_rows[d, cell]
                k = _best_dock(to_dock, t_avail, dock_free_at)
                begin = max(t_avail, dock_free_at[k]) + to_dock[k]
                charged = begin + _charge_steps(_after_moves(soc, to_dock[k], rate), charge_to, per_step)
            from_dock = dock_rows[k, origins[i]]
            trip = from_dock + carry[i]
            ints[0, i, j] = charged
            ints[2, i, j] = docks[k]
            ints[3, i, j] = from_dock
            ints[4, i, j] = k
            end_soc_out[i, j] = _after_moves(charge_to, trip, rate)
        else:
            ints[0, i, j] = t_avail
            ints[2, i, j] = cell
            ints[3, i, j] = to_origin
            ints[4, i, j] = -1
            end_soc_out[i, j] = _after_moves(soc, trip, rate)
        ints[1, i, j] = ints[0, i, j] + trip


@njit(cache=True)
def _fold(rows, row_of, origins, carry, dests, dock_rows, t, cell, soc, dock_free_at, docks, charging, bat):
    """(free time, cell, SOC) after a robot free at `t` on `cell` with `soc` does tasks i in order."""
    ints = np.empty((5, 1, 1), dtype=np.int64)
    end_soc_out = np.empty((1, 1))
    to_dock = np.empty(dock_rows.shape[0], dtype=np.int64)
    for i in range(origins.shape[0]):
        _column(rows, row_of[i:i + 1], origins[i:i + 1], carry[i:i + 1], dock_rows, t, cell, soc,
                dock_free_at, docks, charging, bat, ints, end_soc_out, 0, to_dock)
        t, cell, soc = ints[1, 0, 0], dests[i], end_soc_out[0, 0]
    return t, cell, soc
