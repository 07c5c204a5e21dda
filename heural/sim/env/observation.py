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

import functools

import numpy as np
from gymnasium import spaces
from numba import njit

from heural.sim.world.settings import ABSENT_MODES
from heural.sim.episode.view import DecisionView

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
    """The observation of a decision, from its view alone (`fill_observation` computes it).

    `heuristic` adds the heuristic task features (select_robot's estimates for each slot).
    Arguments are trusted (`WarehouseEnv` checks them once): max_robots >= the fleet, absent
    in ABSENT_MODES. Fresh arrays on every call, so a caller may keep them.
    """
    width, height = view.grid.width, view.grid.height
    per_cell = _per_cell(width, height)
    est, robots_now, charging = view.estimates, view.robots, view.params.charging
    tasks = np.empty((len(view.slots), task_features(heuristic)), dtype=np.float32)
    robots = np.zeros((max_robots, 4 if charging else 3), dtype=np.float32)
    mask = np.zeros(max_robots, dtype=np.float32)
    fill_observation(tasks, robots, mask, view.t, view.origin_xy, view.dest_xy, est.carry, view.t_stamp,
                     est.t_exec, est.completion, est.trto, robots_now.xy, robots_now.free_at, robots_now.soc,
                     per_cell, float(width + height), float(time_scale), heuristic, charging, absent == "wait")
    return {"tasks": tasks, "robots": robots, "robot_mask": mask}


@functools.cache
def _per_cell(width: int, height: int) -> np.ndarray:
    """A cell's share of the floor, rounded to float32 once, as a coordinate feature is scaled by it;
    made once per floor, not per decision (fill_observation only reads it)."""
    return np.array([1 / width, 1 / height], dtype=np.float32).astype(np.float64)


@njit(cache=True)
def fill_observation(tasks, robots, mask, t, origin_xy, dest_xy, carry, t_stamp, t_exec, completion, trto,
                     robot_xy, free_at, soc, per_cell, span, time_scale, heuristic, charging, absent_wait):
    """The module docstring's features into tasks [K, T], robots [max_robots, F] and mask (robots, mask zeroed):
    ox/W, oy/H, dx/W, dy/H, d(o, d)/(W + H), (now - t_stamp)/time_scale per slot, with `heuristic` the
    start wait, delivery and TRTO of the robot with the earliest completion (the first on a tie); x/W,
    y/H, max(free_at - now, 0)/time_scale and SOC/100 per robot; absent rows as `absent_wait` says.
    Each feature is one float64 operation rounded to float32, as numpy's mixed int/float32 arithmetic does."""
    for i in range(tasks.shape[0]):
        for c in range(2):
            tasks[i, c] = origin_xy[i, c] * per_cell[c]
            tasks[i, 2 + c] = dest_xy[i, c] * per_cell[c]
        tasks[i, 4] = carry[i] / span
        tasks[i, 5] = (t - t_stamp[i]) / time_scale
        if heuristic:
            best = 0
            for j in range(completion.shape[1]):
                if completion[i, j] < completion[i, best]:
                    best = j
            tasks[i, 6] = (t_exec[i, best] - t) / time_scale
            tasks[i, 7] = (completion[i, best] - t) / time_scale
            tasks[i, 8] = trto[i, best] / span
    n = robot_xy.shape[0]
    for j in range(n):
        for c in range(2):
            robots[j, c] = robot_xy[j, c] * per_cell[c]
        robots[j, 2] = max(free_at[j] - t, 0) / time_scale
        if charging:
            robots[j, 3] = soc[j] / 100.0
        mask[j] = 1.0
    if absent_wait:
        for j in range(n, robots.shape[0]):
            mask[j] = 1.0
            robots[j, 2] = ABSENT_WAIT
            if charging:
                robots[j, 3] = 1.0
