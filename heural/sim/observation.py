"""The agent's observation of a decision (docs/model.md, The agent), as arrays for the network.

`tasks` [K, 6] has one row per LA slot in the order the policy chooses from, copies
included, so row i is what action i picks: ox/W, oy/H, dx/W, dy/H, d(o, d)/(W + H) and the
time the task has spent in the LA, (now - t_stamp)/time_scale. `robots` [max_robots, 3|4]
has x/W, y/H of the cell each robot stands on now, its wait until it is free,
max(free_at - now, 0)/time_scale, and SOC/100 when charging. The network is sized for
`max_robots`; a smaller fleet fills the first rows, and the rest are either masked out
(`absent="mask"`, robot_mask 0: left out of the robot sum) or, as the paper did, present
robots that are never worth waiting for (`absent="wait"`: mask 1, position 0, SOC 1 and
a wait of `ABSENT_WAIT`).

With `heuristic=True` each task row also gets what `select_robot` estimates for it (an
ablation beside the paper's observation): for the robot that would finish
it earliest, the wait until it could start, (t_exec - now)/time_scale, until it would be
delivered, (completion - now)/time_scale, and the empty run to its origin, TRTO/(W + H).
The paper's network pools the robots into one vector before it meets a task, so it cannot
pair a task with its nearest robot itself; these are the figures bruteforce decides on.
"""

import numpy as np
from gymnasium import spaces

from heural.sim.settings import ABSENT_MODES
from heural.sim.view import DecisionView

# The wait feature of an absent robot in "wait" mode, in time_scale units: 1e4 x 100 s by
# default, far beyond any episode's makespan, so such a robot is never the one to wait for.
ABSENT_WAIT = 1e4
TASK_FEATURES = 6
# Task features added by `heuristic=True`: select_robot's start wait, delivery time and TRTO.
HEURISTIC_FEATURES = 3


def task_features(heuristic: bool) -> int:
    """Columns of `tasks`: the paper's 6, plus select_robot's 3 estimates with `heuristic`."""
    return TASK_FEATURES + (HEURISTIC_FEATURES if heuristic else 0)


def observation_space(k: int, max_robots: int, charging: bool, heuristic: bool = False) -> spaces.Dict:
    """The Dict space of `observe`: coordinates and SOC in [0, 1], times and d(o, d) in [0, inf).

    d(o, d)/(W + H) is at most 1 on an open floor but can exceed it around obstacles, so
    it is left unbounded above like the times.
    """
    inf = np.inf
    task_high = np.array([1, 1, 1, 1, inf, inf] + [inf] * (HEURISTIC_FEATURES if heuristic else 0), dtype=np.float32)
    robot_high = np.array([1, 1, inf, 1][:4 if charging else 3], dtype=np.float32)
    return spaces.Dict({
        "tasks": spaces.Box(0.0, np.tile(task_high, (k, 1)), dtype=np.float32),
        "robots": spaces.Box(0.0, np.tile(robot_high, (max_robots, 1)), dtype=np.float32),
        "robot_mask": spaces.Box(0.0, 1.0, shape=(max_robots,), dtype=np.float32),
    })


def observe(view: DecisionView, max_robots: int, time_scale: float, absent: str = "mask",
            heuristic: bool = False) -> dict[str, np.ndarray]:
    """The observation of a decision, from its view alone.

    `heuristic` adds the heuristic task features (select_robot's estimates for each slot).
    Arguments are trusted (`WarehouseEnv` checks them once): max_robots >= the fleet, absent
    in ABSENT_MODES. Fresh arrays on every call, so a caller may keep them.
    """
    t, width, height = view.t, view.grid.width, view.grid.height
    per_cell = np.array([1 / width, 1 / height], dtype=np.float32)
    est = view.estimates
    tasks = np.empty((len(view.slots), task_features(heuristic)), dtype=np.float32)
    tasks[:, 0:2] = view.origin_xy * per_cell
    tasks[:, 2:4] = view.dest_xy * per_cell
    tasks[:, 4] = est.carry / (width + height)
    tasks[:, 5] = (t - view.t_stamp) / time_scale
    if heuristic:
        best = np.argmin(est.completion, axis=1)[:, None]
        tasks[:, 6] = (np.take_along_axis(est.t_exec, best, 1)[:, 0] - t) / time_scale
        tasks[:, 7] = (np.take_along_axis(est.completion, best, 1)[:, 0] - t) / time_scale
        tasks[:, 8] = np.take_along_axis(est.trto, best, 1)[:, 0] / (width + height)

    robots_now = view.robots
    n = len(robots_now.cell)
    charging = view.params.charging
    robots = np.zeros((max_robots, 4 if charging else 3), dtype=np.float32)
    robots[:n, 0:2] = robots_now.xy * per_cell
    robots[:n, 2] = np.maximum(robots_now.free_at - t, 0) / time_scale
    if charging:
        robots[:n, 3] = robots_now.soc / 100.0
    mask = np.zeros(max_robots, dtype=np.float32)
    mask[:n] = 1.0
    if absent == "wait":
        mask[n:] = 1.0
        robots[n:, 2] = ABSENT_WAIT
        if charging:
            robots[n:, 3] = 1.0
    return {"tasks": tasks, "robots": robots, "robot_mask": mask}
