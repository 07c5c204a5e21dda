"""PIBT alone on a lifelong stream of goals: the solver's throughput before any warehouse rule.

Each robot gets a task, an origin then a destination drawn uniformly from the free cells of
the map's main component, and the next one the step it arrives; nothing else (no battery, no
docks, no loading time, no look-ahead queue). `python -m heural.bench scale` runs it beside
the simulator's planners as their ceiling (its planner `solver`): a warm-up that compiles the
kernels on a fork of the solver, then `steps` timed steps. Counted: goals and tasks
(destinations) reached, moves, wait steps (a robot away from its goal that does not move
waits), and the longest any robot spent on one goal, which a stuck robot shows as the run.
"""

import time

import numpy as np

from heural.errors import ConfigError
from heural.planning.pibt import PIBT
from heural.planning.settings import Pibt
from heural.sim.world.distances import DistanceTable
from heural.sim.world.layout import load_layout
from heural.sim.world.settings import LayoutConfig

WARM_UP_STEPS = 50


def lifelong(solver: PIBT, pos: np.ndarray, cells: np.ndarray, steps: int, rng: np.random.Generator) -> dict:
    """Run `steps` steps of the task stream from `pos`: the docstring's counts."""
    n = len(pos)
    goal = rng.choice(cells, n).astype(np.int32)
    carrying = np.zeros(n, dtype=bool)
    fixed = np.zeros(n, dtype=bool)
    since = np.zeros(n, dtype=np.int64)
    goals = tasks = moves = waits = longest = 0
    for _ in range(steps):
        nxt = solver.step(pos, goal, fixed)
        moved = nxt != pos
        moves += int(moved.sum())
        waits += int((~moved & (pos != goal)).sum())
        pos = nxt
        since += 1
        arrived = pos == goal
        goals += int(arrived.sum())
        tasks += int((arrived & carrying).sum())
        longest = max(longest, int(since.max()))
        carrying[arrived] = ~carrying[arrived]
        since[arrived] = 0
        goal[arrived] = rng.choice(cells, int(arrived.sum()))
    return {"goals": goals, "tasks": tasks, "moves": moves, "waits": waits, "longest": longest}


def measure(map_name: str, fleet: int, steps: int, seed: int) -> dict:
    """One fleet size on `map_name`: the counts of `steps` timed steps and their CPU seconds."""
    # A layout needs a dock; this one is ignored, every cell of the main component being a goal.
    layout = load_layout(LayoutConfig(name="solver", map=map_name, docks="auto", n_docks=1))
    cells = np.flatnonzero(layout.component).astype(np.int32)
    if not 1 <= fleet < len(cells):
        raise ConfigError(f"solver: --fleet {fleet} on {map_name} must be in 1..{len(cells) - 1} "
                          f"(fewer robots than its {len(cells)} free cells)")
    solver = PIBT(layout.grid.neighbors, DistanceTable(layout.grid), swap=Pibt().swap)
    rng = np.random.default_rng(seed)
    pos = rng.choice(cells, fleet, replace=False).astype(np.int32)
    solver.reset(pos, seed)
    lifelong(solver.fork(), pos, cells, WARM_UP_STEPS, np.random.default_rng(seed))
    started = time.process_time()
    counts = lifelong(solver, pos, cells, steps, rng)
    return {**counts, "cpu_seconds": time.process_time() - started}
