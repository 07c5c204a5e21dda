"""PIBT (heural.planning.pibt) on the shipped maps: long lifelong runs, reachability, determinism
and saved state, and the benchmark's task stream (heural.bench.solver). Every run is checked
by the independent validator."""

import numpy as np
import pytest

from heural.bench.solver import lifelong
from heural.config import load_option
from heural.planning.pibt import PIBT
from heural.planning.validator import validate_trace
from heural.sim.world.distances import UNREACHABLE, DistanceTable
from heural.sim.world.grid import Grid
from heural.sim.world.layout import load_layout
from heural.sim.world.settings import LayoutConfig

SEEDS = range(5)
LAYOUTS = {name: load_layout(load_option("layout", name)) for name in ("open64", "sorting64")}
LAYOUTS["warehouse"] = load_layout(LayoutConfig(name="warehouse", map="warehouse-10-20-10-2-1.map", docks="auto",
                                                n_docks=8))
DISTANCES = {name: DistanceTable(layout.grid) for name, layout in LAYOUTS.items()}


def articulation_points(neighbors: np.ndarray) -> int:
    """How many cells would split their component if removed (iterative Tarjan, written here)."""
    n = neighbors.shape[0]
    order = np.full(n, -1)
    low = np.zeros(n, dtype=int)
    cut = np.zeros(n, dtype=bool)
    counter = 0
    for root in range(n):
        if order[root] >= 0:
            continue
        order[root] = low[root] = counter
        counter += 1
        stack = [(root, -1, iter(int(v) for v in neighbors[root] if v >= 0))]
        children = 0
        while stack:
            u, parent, it = stack[-1]
            v = next(it, None)
            if v is None:
                stack.pop()
                if stack:
                    p = stack[-1][0]
                    low[p] = min(low[p], low[u])
                    if stack[-1][1] != -1 and low[u] >= order[p]:
                        cut[p] = True
                continue
            if v == parent:
                continue
            if order[v] >= 0:
                low[u] = min(low[u], order[v])
            else:
                order[v] = low[v] = counter
                counter += 1
                if u == root:
                    children += 1
                stack.append((v, u, iter(int(w) for w in neighbors[v] if w >= 0)))
        cut[root] = children > 1
    return int(cut.sum())


def lifelong_run(name: str, n: int, steps: int, seed: int, idle: float = 0.0, fixed_share: float = 0.0,
                 swap: bool = True):
    """A simulator in miniature: random goals on the map's main component, the next the step a
    robot arrives; a share `idle` of the robots is parked (parked again wherever it is pushed),
    and each step every robot has chance `fixed_share` of being held still for 1-20 steps.

    Returns (trace int [steps + 1, n] of cells, fixed bool [steps, n], goals reached).
    """
    layout, distances = LAYOUTS[name], DISTANCES[name]
    cells = np.flatnonzero(layout.component).astype(np.int32)
    rng = np.random.default_rng(seed)
    pos = rng.choice(cells, n, replace=False).astype(np.int32)
    goal = rng.choice(cells, n).astype(np.int32)
    parked = rng.random(n) < idle
    held_until = np.zeros(n, dtype=int)
    solver = PIBT(layout.grid.neighbors, distances, swap=swap)
    solver.reset(pos, seed)
    trace, fixed_log, reached = [pos], [], 0
    for t in range(steps):
        goal[parked] = pos[parked]
        start = (rng.random(n) < fixed_share) & (held_until <= t)
        held_until[start] = t + rng.integers(1, 21, int(start.sum()))
        fixed = held_until > t
        pos = solver.step(pos, goal, fixed)
        arrived = (pos == goal) & ~parked
        reached += int(arrived.sum())
        goal[arrived] = rng.choice(cells, int(arrived.sum()))
        trace.append(pos)
        fixed_log.append(fixed)
    return np.array(trace), np.array(fixed_log), reached


# ----------------------------------------------------------------- lifelong runs
@pytest.mark.parametrize("name, n, at_least", [("open64", 300, 1_500), ("sorting64", 300, 1_500),
                                               ("warehouse", 300, 500)])
def test_lifelong_runs_are_conflict_free_and_fixed_robots_stay(name, n, at_least):
    trace, fixed, reached = lifelong_run(name, n, 400, seed=7, idle=0.2, fixed_share=0.01)
    grid = LAYOUTS[name].grid
    assert validate_trace(grid.xy[trace], grid.passable) == []
    assert fixed.any() and not (trace[1:] != trace[:-1])[fixed].any()
    assert reached >= at_least


@pytest.mark.parametrize("name", ["open64", "warehouse"])
def test_a_parked_robot_moves_only_when_another_takes_its_cell(name):
    """On maps without dead ends (so no swap ever pulls), a parked robot leaves its cell only
    the step another robot enters it."""
    layout = LAYOUTS[name]
    cells = np.flatnonzero(layout.component).astype(np.int32)
    rng = np.random.default_rng(3)
    n = 400
    pos = rng.choice(cells, n, replace=False).astype(np.int32)
    goal = rng.choice(cells, n).astype(np.int32)
    parked = np.arange(n) < n // 2
    solver = PIBT(layout.grid.neighbors, DISTANCES[name], swap=True)
    solver.reset(pos, 3)
    pushed = 0
    for _ in range(300):
        goal[parked] = pos[parked]
        nxt = solver.step(pos, goal, np.zeros(n, dtype=bool))
        for j in np.flatnonzero(parked & (nxt != pos)):
            assert np.count_nonzero(nxt == pos[j]) == 1, f"parked robot {j} left a cell nobody took"
            pushed += 1
        arrived = (nxt == goal) & ~parked
        goal[arrived] = rng.choice(cells, int(arrived.sum()))
        pos = nxt
    assert pushed > 0


def test_dead_end_stations_with_one_robot_per_station():
    """sorting64's truck bays are dead ends 2 cells deep. With each station given to one robot at
    a time (the others parked where they are until it is free, longest waiting first), every
    robot delivers, and all in time."""
    layout, n, steps = LAYOUTS["sorting64"], 60, 1500
    rng = np.random.default_rng(11)
    cells = np.flatnonzero(layout.component).astype(np.int32)
    pos = rng.choice(cells, n, replace=False).astype(np.int32)
    want = rng.choice(layout.origins, n).astype(np.int32)
    goal = np.full(n, -1, dtype=np.int32)
    carrying = np.zeros(n, dtype=bool)
    since = np.zeros(n, dtype=int)
    delivered = np.zeros(n, dtype=int)
    solver = PIBT(layout.grid.neighbors, DISTANCES["sorting64"], swap=True)
    solver.reset(pos, 11)
    trace = [pos]
    for _ in range(steps):
        granted = goal == want
        held = np.zeros(layout.grid.n_free, dtype=bool)
        held[goal[granted]] = True
        waiting = np.flatnonzero(~granted)
        for j in waiting[np.argsort(-since[waiting], kind="stable")]:
            goal[j] = want[j] if not held[want[j]] else pos[j]
            held[goal[j]] |= goal[j] == want[j]
        pos = solver.step(pos, goal, np.zeros(n, dtype=bool))
        trace.append(pos)
        since += 1
        done = (pos == want) & (goal == want)
        delivered += done & carrying
        carrying[done] = ~carrying[done]
        since[done] = 0
        want[done & carrying] = rng.choice(layout.destinations, int((done & carrying).sum()))
        want[done & ~carrying] = rng.choice(layout.origins, int((done & ~carrying).sum()))
    assert validate_trace(layout.grid.xy[np.array(trace)], layout.grid.passable) == []
    assert delivered.min() >= 1 and since.max() < steps // 2


@pytest.mark.parametrize("name, biconnected", [("open64", True), ("warehouse", True), ("sorting64", False)])
def test_which_maps_are_biconnected(name, biconnected):
    """PIBT's reachability theorem needs a biconnected graph: sorting64's truck bays are dead ends."""
    component = LAYOUTS[name].component
    assert component.all() and (articulation_points(LAYOUTS[name].grid.neighbors) == 0) == biconnected


@pytest.mark.parametrize("rows, n", [(["........"] * 8, 40), (["......", ".#..#.", "......", ".#..#.", "......"], 16)])
def test_everyone_reaches_its_goal_on_a_biconnected_map(rows, n):
    """The theorem: every robot stands on its goal within diam(G) x N steps (goals never change;
    a robot home may be pushed off again)."""
    grid = Grid.from_passable(np.array([[c != "#" for c in row] for row in rows]))
    assert articulation_points(grid.neighbors) == 0
    distances = DistanceTable(grid)
    diameter = int(max(distances.row(c)[distances.row(c) < UNREACHABLE].max() for c in range(grid.n_free)))
    for seed in SEEDS:
        rng = np.random.default_rng(seed)
        pos = rng.choice(grid.n_free, n, replace=False).astype(np.int32)
        goal = rng.choice(grid.n_free, n, replace=False).astype(np.int32)
        solver = PIBT(grid.neighbors, distances, swap=True)
        solver.reset(pos, seed)
        home = pos == goal
        for _ in range(diameter * n):
            pos = solver.step(pos, goal, np.zeros(n, dtype=bool))
            home |= pos == goal
            if home.all():
                break
        assert home.all(), f"seed {seed}: robots {np.flatnonzero(~home).tolist()} never reached their goals"


def test_everyone_reaches_its_goal_on_the_warehouse_map():
    layout, n = LAYOUTS["warehouse"], 800
    cells = np.flatnonzero(layout.component).astype(np.int32)
    rng = np.random.default_rng(5)
    pos = rng.choice(cells, n, replace=False).astype(np.int32)
    goal = rng.choice(cells, n, replace=False).astype(np.int32)
    solver = PIBT(layout.grid.neighbors, DISTANCES["warehouse"], swap=True)
    solver.reset(pos, 5)
    home = pos == goal
    for _ in range(2_000):
        pos = solver.step(pos, goal, np.zeros(n, dtype=bool))
        home |= pos == goal
    assert home.all()


# ----------------------------------------------------------------- determinism and state
def test_same_seed_same_trace_and_another_seed_another():
    first, _, _ = lifelong_run("open64", 200, 200, seed=1, idle=0.1, fixed_share=0.01)
    again, _, _ = lifelong_run("open64", 200, 200, seed=1, idle=0.1, fixed_share=0.01)
    assert np.array_equal(first, again)
    # Same start, goals and fixed robots; only the solver's seed (its tie-breaks) differs.
    layout = LAYOUTS["open64"]
    cells = np.flatnonzero(layout.component).astype(np.int32)
    pos = np.random.default_rng(0).choice(cells, 200, replace=False).astype(np.int32)
    goal = np.random.default_rng(1).choice(cells, 200).astype(np.int32)
    traces = []
    for seed in (0, 1):
        solver = PIBT(layout.grid.neighbors, DISTANCES["open64"], swap=True)
        solver.reset(pos, seed)
        p = pos
        for _ in range(30):
            p = solver.step(p, goal, np.zeros(200, dtype=bool))
        traces.append(p)
    assert not np.array_equal(*traces)


def test_fork_and_saved_state_continue_bit_for_bit():
    layout = LAYOUTS["warehouse"]
    cells = np.flatnonzero(layout.component).astype(np.int32)
    rng = np.random.default_rng(2)
    n = 300
    pos = rng.choice(cells, n, replace=False).astype(np.int32)
    goals = rng.choice(cells, (120, n)).astype(np.int32)
    fixed = np.zeros(n, dtype=bool)
    solver = PIBT(layout.grid.neighbors, DISTANCES["warehouse"], swap=True)
    solver.reset(pos, 2)
    for t in range(60):
        pos = solver.step(pos, goals[t], fixed)
    twin = solver.fork()
    restored = PIBT(layout.grid.neighbors, DISTANCES["warehouse"], swap=True)
    restored.load_state_dict(solver.state_dict())
    runs = []
    for s in (solver, twin, restored):
        p = pos
        for t in range(60, 120):
            p = s.step(p, goals[t], fixed)
        runs.append(p)
    assert np.array_equal(runs[0], runs[1]) and np.array_equal(runs[0], runs[2])
    assert twin.state_dict()["t"] == 120 and solver.state_dict()["t"] == 120


# ----------------------------------------------------------------- the benchmark
def test_bench_counts_a_lone_robot_exactly():
    """One robot on the open floor moves every step (its next goal comes the step it arrives),
    never waits, and every goal it reaches is one leg of a task, no longer than the diameter."""
    layout = LAYOUTS["open64"]
    cells = np.flatnonzero(layout.component).astype(np.int32)
    solver = PIBT(layout.grid.neighbors, DISTANCES["open64"], swap=True)
    pos = np.array([cells[0]], dtype=np.int32)
    solver.reset(pos, 0)
    r = lifelong(solver, pos, cells, 1_000, np.random.default_rng(0))
    assert r["waits"] == 0 and r["moves"] == 1_000
    assert r["goals"] > 0 and r["tasks"] == r["goals"] // 2 and r["longest"] <= 126


# ----------------------------------------------------------------- slow
@pytest.mark.slow
def test_400_robots_on_the_warehouse_map_for_3000_steps():
    trace, fixed, reached = lifelong_run("warehouse", 400, 3_000, seed=12, idle=0.1, fixed_share=0.002)
    grid = LAYOUTS["warehouse"].grid
    assert validate_trace(grid.xy[trace], grid.passable) == []
    assert not (trace[1:] != trace[:-1])[fixed].any()
    assert reached >= 3_000 * 2
