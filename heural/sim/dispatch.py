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

from heural.sim.battery import Battery


@dataclass(frozen=True)
class Estimates:
    """Per (LA slot i, robot j): when j would start and finish task i, from where, and at what SOC."""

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

    def estimate(self, origins, dests, now: int, free_at, end_cell, end_soc, dock_free_at) -> Estimates:
        """Estimates for tasks (origins[i], dests[i]) and robots summarised by the three arrays."""
        origins = np.asarray(origins, dtype=np.int64)
        dests = np.asarray(dests, dtype=np.int64)
        d = self.distances
        to_origin = np.stack([d.row(int(o))[end_cell] for o in origins]).astype(np.int64)
        carry = np.array([d.row(int(b))[a] for a, b in zip(origins, dests)], dtype=np.int64)
        t_avail = np.maximum(now, free_at)
        t_exec = np.broadcast_to(t_avail, to_origin.shape).copy()
        trip = to_origin + carry[:, None]
        start = np.broadcast_to(end_cell, to_origin.shape).astype(np.int64)
        trto = to_origin
        dock = np.full(to_origin.shape, -1, dtype=np.int64)
        bat = self.battery
        end_soc_est = end_soc[None, :] - trip * bat.discharge_per_move
        if self.charging:
            detour = end_soc_est < bat.threshold
            if detour.any():
                k, t_charged = self._charging_detour(t_avail, end_cell, end_soc, dock_free_at)
                dock_cells = self.docks[k]
                from_dock = self.dock_rows[k][:, origins].T
                t_exec = np.where(detour, t_charged[None, :], t_exec)
                start = np.where(detour, dock_cells[None, :], start)
                trto = np.where(detour, from_dock, trto)
                trip = np.where(detour, from_dock + carry[:, None], trip)
                dock = np.where(detour, k[None, :], dock)
                end_soc_est = np.where(detour, bat.charge_to - trip * bat.discharge_per_move, end_soc_est)
        return Estimates(t_exec, t_exec + trip, start, trto, end_soc_est, dock)

    def _charging_detour(self, t_avail, end_cell, end_soc, dock_free_at):
        """Per robot: the dock where it can start charging earliest, and when it is then full."""
        to_dock = self.dock_rows[:, end_cell]                        # [D, N]
        begin = np.maximum(t_avail[None, :] + to_dock, np.asarray(dock_free_at)[:, None])
        order = np.lexsort((np.arange(len(self.docks))[:, None].repeat(len(end_cell), 1), to_dock, begin), axis=0)
        k = order[0]
        cols = np.arange(len(end_cell))
        soc_at_dock = np.maximum(0.0, end_soc - to_dock[k, cols] * self.battery.discharge_per_move)
        steps = np.ceil((self.battery.charge_to - soc_at_dock) / self.battery.charge_per_step - 1e-9)
        return k, begin[k, cols] + np.maximum(steps, 0).astype(np.int64)

    def nearest_dock(self, cell: int, t_avail: int, dock_free_at) -> int:
        """The dock index where a robot at `cell`, free at `t_avail`, starts charging earliest."""
        k, _ = self._charging_detour(np.array([t_avail]), np.array([cell]), np.array([100.0]), dock_free_at)
        return int(k[0])
