"""Completion estimates and `select_robot` (the paper's robot-selection heuristic, SPEC section 4).

Every robot j is summarised by where and when it will be free after everything it was
already given (`free_at`, `end_cell`, `end_soc`). A task (o, d) given to j starts at
`t_exec = max(now, free_at)` from `end_cell` and ends `d(end, o) + d(o, d)` steps later,
unless the trip would leave j below the charging threshold: then j first goes to the dock
where it can start charging earliest, charges to `charge_to`, and starts from the dock.
All of it is estimated with the static distance `d`, for every (task, robot) pair at once.
"""

from dataclasses import dataclass

import numpy as np
from numba import njit

from heural.sim.battery import SOC_EPS, Battery


@dataclass(frozen=True)
class Estimates:
    """Per (task i, robot j): when j would start and finish task i, from where, and at what SOC."""

    t_exec: np.ndarray      # int64 [K, N]
    completion: np.ndarray  # int64 [K, N]
    start: np.ndarray       # int64 [K, N]: the cell j starts the task from (its end cell or a dock)
    trto: np.ndarray        # int64 [K, N]: d(start, o)
    end_soc: np.ndarray     # float64 [K, N]: SOC when the task is delivered
    dock: np.ndarray        # int64 [K, N]: dock index of the charging detour, -1 for none

    def select_robot(self, i: int) -> int:
        """The robot that finishes task i earliest; ties go to the lower robot id."""
        return int(np.argmin(self.completion[i]))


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

    def estimate(self, origins, dests, now: int, free_at, end_cell, end_soc, dock_free_at) -> Estimates:
        """Estimates for tasks (origins[i], dests[i]) and robots summarised by the three arrays."""
        origins = np.asarray(origins, dtype=np.int64)
        rows, row_of = self.distances.rows_for(origins)
        carry = self.distances.pairs(origins, np.asarray(dests, dtype=np.int64))
        ints = np.empty((5, len(origins), len(end_cell)), dtype=np.int64)
        end_soc_out = np.empty(ints.shape[1:])
        _estimate(rows, row_of, origins, carry, self.dock_rows, now, free_at, end_cell, end_soc,
                  dock_free_at, self.docks, self.charging, self._bat, ints, end_soc_out)
        return Estimates(ints[0], ints[1], ints[2], ints[3], end_soc_out, ints[4])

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
    rate, per_step, threshold, charge_to = bat[0], bat[1], bat[2], bat[3]
    n_tasks, n_robots = ints.shape[1], ints.shape[2]
    to_dock = np.empty(dock_rows.shape[0], dtype=np.int64)
    for j in range(n_robots):
        t_avail = max(now, free_at[j])
        k = -1
        for i in range(n_tasks):
            to_origin = np.int64(rows[row_of[i], end_cell[j]])
            trip = to_origin + carry[i]
            soc = end_soc[j] - trip * rate
            if charging and soc < threshold - SOC_EPS:
                if k < 0:
                    for d in range(to_dock.shape[0]):
                        to_dock[d] = dock_rows[d, end_cell[j]]
                    k = _best_dock(to_dock, t_avail, dock_free_at)
                    begin = max(t_avail, dock_free_at[k]) + to_dock[k]
                    at_dock = max(0.0, end_soc[j] - to_dock[k] * rate)
                    charged = begin + max(0, int(np.ceil((charge_to - at_dock) / per_step - 1e-9)))
                from_dock = dock_rows[k, origins[i]]
                trip = from_dock + carry[i]
                ints[0, i, j] = charged
                ints[2, i, j] = docks[k]
                ints[3, i, j] = from_dock
                ints[4, i, j] = k
                end_soc_out[i, j] = charge_to - trip * rate
            else:
                ints[0, i, j] = t_avail
                ints[2, i, j] = end_cell[j]
                ints[3, i, j] = to_origin
                ints[4, i, j] = -1
                end_soc_out[i, j] = soc
            ints[1, i, j] = ints[0, i, j] + trip
