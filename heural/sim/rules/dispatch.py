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

from heural.sim.rules import battery as _battery
from heural.sim.rules.battery import Battery

# The battery rule's compiled twins (heural.sim.rules.battery writes each once).
_after_moves = njit(cache=True)(_battery.after_moves)
_charge_steps = njit(cache=True)(_battery.charge_steps)
_needs_charge = njit(cache=True)(_battery.needs_charge)
# The rows of `Dispatcher.bat` that say whether docks are reserved ahead (the `reserve` dock rule), how
# long a robot that ran flat stands stranded (`Battery.rescue_steps`), and below what SOC an idle robot
# tops up (`Battery.top_up`, 0 for never).
RESERVE, RESCUE, TOP_UP = 4, 5, 6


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
        # dock_rows[k, cell] = d(cell, dock k), stored cell by cell (a transposed view): the distances
        # from one cell to every dock, which `_best_dock` scans, are adjacent in memory.
        self.dock_rows = np.stack([distances.row(int(k)) for k in self.docks], axis=1).astype(np.int64).T
        self.battery = battery
        self.charging = charging
        # The battery's figures as one array for the kernels: (discharge_per_move, charge_per_step, the SOC
        # a trip must end above (the threshold, plus the reserve rule's margin), charge_to, 1 if docks are
        # reserved ahead else 0, rescue_steps, top_up).
        self.bat = np.array([battery.discharge_per_move, battery.charge_per_step, battery.charge_below,
                             battery.charge_to, float(battery.reserves), battery.rescue_steps, battery.top_up])

    def estimate(self, origins, carry, now: int, free_at, end_cell, end_soc, dock_free_at) -> Estimates:
        """Estimates for tasks from origins[i] with d(o, d) carry[i], and robots summarised by the three arrays."""
        rows, row_of = self.distances.rows_for(origins)
        ints = np.empty((5, len(origins), len(end_cell)), dtype=np.int64)
        end_soc_out = np.empty(ints.shape[1:])
        _estimate(rows, row_of, origins, carry, self.dock_rows, now, free_at, end_cell, end_soc,
                  dock_free_at, self.docks, self.charging, self.bat, ints, end_soc_out)
        return Estimates(ints[0], ints[1], ints[2], ints[3], end_soc_out, ints[4], carry)

    def fold(self, origins, dests, carry, t: int, cell: int, soc: float, dock_free_at) -> tuple[int, int, float]:
        """(free time, end cell, end SOC) of a robot free at `t` on `cell` with `soc` once it has done
        tasks (origins[i], dests[i]) with d(o, d) carry[i] in order, each estimated as `estimate` would."""
        rows, row_of = self.distances.rows_for(origins)
        t, cell, soc = _fold(rows, row_of, origins, carry, dests, self.dock_rows, t, cell, soc, dock_free_at,
                             self.docks, self.charging, self.bat)
        return int(t), int(cell), float(soc)

    def nearest_dock(self, cell: int, t_avail: int, dock_free_at) -> int:
        """The dock index where a robot at `cell`, free at `t_avail`, starts charging earliest."""
        return int(_best_dock(self.dock_rows[:, cell], t_avail, dock_free_at, self.bat[RESERVE]))


@njit(cache=True)
def _begin(t_avail, dock_free, to_dock, reserve):
    """The step a robot free at `t_avail`, `to_dock` moves from a dock booked until `dock_free`, starts
    charging there. By the `queue` rule it sets off once the robot booked before it has charged, so
    its trip comes after the later of the two; by the `reserve` rule it sets off at once and waits
    beside the dock, so its trip overlaps the charge before it, and it steps on the step after the
    robot before it has charged (heural.sim.rules.battery, DOCK_RULES)."""
    if reserve:
        return max(t_avail + to_dock, dock_free + 1)
    return max(t_avail, dock_free) + to_dock


@njit(cache=True)
def _best_dock(to_dock, t_avail, dock_free_at, reserve):
    """The dock where charging starts earliest (`_begin`), then the nearest, then the lowest index."""
    best = 0
    best_begin = _begin(t_avail, dock_free_at[0], to_dock[0], reserve)
    for k in range(1, to_dock.shape[0]):
        begin = _begin(t_avail, dock_free_at[k], to_dock[k], reserve)
        if begin < best_begin or (begin == best_begin and to_dock[k] < to_dock[best]):
            best, best_begin = k, begin
    return best


@njit(cache=True)
def _booking(dock_rows, cell, t_avail, soc, dock_free_at, bat):
    """(dock k, the step its charge ends) of the charging detour of a robot free at `t_avail` on `cell` with `soc`.

    It does not depend on the task, so `_estimate` books it once per robot, and only for a
    robot some task would take below the threshold.
    """
    to_dock = dock_rows[:, cell]
    k = _best_dock(to_dock, t_avail, dock_free_at, bat[RESERVE])
    begin = _begin(t_avail, dock_free_at[k], to_dock[k], bat[RESERVE])
    return k, begin + _charge_steps(_after_moves(soc, to_dock[k], bat[0]), bat[3], bat[1])


@njit(cache=True)
def _estimate(rows, row_of, origins, carry, dock_rows, now, free_at, end_cell, end_soc,
              dock_free_at, docks, charging, bat, ints, end_soc_out):
    """Fill ints = (t_exec, completion, start, trto, dock) and end_soc_out, each [K, N].

    `rows[row_of[i]]` holds the distances from every cell to origins[i]; `dock_rows[k]` to dock k.
    Task i outside, robot j inside: each output row is written in order and d(., o_i) is one row.
    """
    rate, threshold, charge_to = bat[0], bat[2], bat[3]
    n = end_cell.shape[0]
    booked = np.full(n if charging else 0, -1, dtype=np.int64)
    charged = np.empty_like(booked)
    t_exec, completion, start, trto, dock = ints[0], ints[1], ints[2], ints[3], ints[4]
    for i in range(ints.shape[1]):
        row = rows[row_of[i]]
        o, carry_i = origins[i], carry[i]
        for j in range(n):
            cell, soc = end_cell[j], end_soc[j]
            t_avail = max(now, free_at[j])
            to_origin = np.int64(row[cell])
            trip = to_origin + carry_i
            if charging and _needs_charge(soc, trip, rate, threshold):
                if booked[j] < 0:
                    booked[j], charged[j] = _booking(dock_rows, cell, t_avail, soc, dock_free_at, bat)
                k = booked[j]
                from_dock = dock_rows[k, o]
                trip = from_dock + carry_i
                t_exec[i, j] = charged[j]
                start[i, j] = docks[k]
                trto[i, j] = from_dock
                dock[i, j] = k
                end_soc_out[i, j] = _after_moves(charge_to, trip, rate)
            else:
                t_exec[i, j] = t_avail
                start[i, j] = cell
                trto[i, j] = to_origin
                dock[i, j] = -1
                end_soc_out[i, j] = _after_moves(soc, trip, rate)
            completion[i, j] = t_exec[i, j] + trip


@njit(cache=True)
def _fold(rows, row_of, origins, carry, dests, dock_rows, t, cell, soc, dock_free_at, docks, charging, bat):
    """(free time, cell, SOC) after a robot free at `t` on `cell` with `soc` does tasks i in order."""
    ints = np.empty((5, 1, 1), dtype=np.int64)
    end_soc_out = np.empty((1, 1))
    free_at = np.empty(1, dtype=np.int64)
    end_cell = np.empty(1, dtype=np.int64)
    end_soc = np.empty(1)
    for i in range(origins.shape[0]):
        free_at[0], end_cell[0], end_soc[0] = t, cell, soc
        _estimate(rows, row_of[i:i + 1], origins[i:i + 1], carry[i:i + 1], dock_rows, t, free_at, end_cell,
                  end_soc, dock_free_at, docks, charging, bat, ints, end_soc_out)
        t, cell, soc = ints[1, 0, 0], dests[i], end_soc_out[0, 0]
    return t, cell, soc
