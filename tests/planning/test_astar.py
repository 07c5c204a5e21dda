"""Space-time A* alone and against the reservation table (docs/model.md, The planners).

Maps are drawn by hand ('#' a wall, '.' free, x the column, y the row). Optimal lengths are
checked against hand counts and against breadth-first searches written here, which share
nothing with the code under test but the reservation table's public queries.
"""

from collections import deque

import numpy as np
import pytest

from heural.planning.astar import SearchSpace, space_time_astar
from heural.planning.settings import AStar
from heural.planning.planner import Planner
from heural.planning.reservation import ALWAYS, ReservationTable
from heural.planning.validator import validate_trace
from heural.sim.world.distances import UNREACHABLE, DistanceTable
from heural.sim.world.grid import Grid

N_ROBOTS = 8
RING = 256

MAZE = [
    "....#....",
    ".##.#.##.",
    ".#..#..#.",
    ".#.###.#.",
    ".#.....#.",
    ".........",
]
ROOMS = [
    "......#......",
    ".####.#.####.",
    ".#..........#",
    ".#.###.####.#",
    "...#.....#...",
    "####.###.#.##",
    "......#......",
]
POCKET = [  # (4, 4) is walled in: unreachable from everywhere else.
    "......",
    ".####.",
    ".#..#.",
    ".#.##.",
    ".#.#.#",
    "....#.",
]


# ----------------------------------------------------------------- helpers
def grid_of(rows: list[str]) -> Grid:
    return Grid.from_passable(np.array([[c != "#" for c in row] for row in rows]))


class World:
    """A hand-drawn map, its distances, an empty reservation table and A*'s scratch buffers."""

    def __init__(self, rows: list[str], ring: int = RING):
        self.rows = rows
        self.grid = grid_of(rows)
        self.distances = DistanceTable(self.grid)
        self.table = ReservationTable(self.grid.n_free, ring)
        self.space = SearchSpace(self.grid.n_free, ring, 50_000)

    def c(self, x: int, y: int) -> int:
        cell = self.grid.index(x, y)
        assert cell >= 0, f"({x}, {y}) is not free"
        return cell

    def search(self, robot, start, goal, t0=0, horizon=200, movable=None, until=ALWAYS, h=None):
        """Raw space_time_astar: the path's cells from t0 on, or None."""
        movable = np.zeros(N_ROBOTS, dtype=np.bool_) if movable is None else movable
        h = self.distances.row(goal) if h is None else h
        sp = self.space
        tb = self.table
        n = space_time_astar(self.grid.neighbors, h, tb.stamp, tb.owner, tb.base, tb.cells, movable, until, robot,
                             start, goal, t0, horizon, sp.max_expansions, sp.nodes, sp.index, sp.seen, sp.mark,
                             sp.buckets, sp.path)
        return None if n < 0 else sp.path[:n].copy()

    def reserve_xy(self, robot: int, t0: int, xys) -> np.ndarray:
        path = np.array([self.c(x, y) for x, y in xys], dtype=np.int32)
        self.table.reserve(robot, t0, path)
        return path

    def xy(self, path) -> list[tuple[int, int]]:
        return [(int(x), int(y)) for x, y in self.grid.xy[path]]


def bfs_lengths(rows: list[str], start: tuple[int, int]) -> dict[tuple[int, int], int]:
    """Moves from `start` to every reachable free cell, by plain BFS on the characters."""
    height, width = len(rows), len(rows[0])
    dist = {start: 0}
    queue = deque([start])
    while queue:
        x, y = queue.popleft()
        for dx, dy in ((1, 0), (-1, 0), (0, 1), (0, -1)):
            nx, ny = x + dx, y + dy
            if 0 <= nx < width and 0 <= ny < height and rows[ny][nx] != "#" and (nx, ny) not in dist:
                dist[(nx, ny)] = dist[(x, y)] + 1
                queue.append((nx, ny))
    return dist


def free_cells(rows: list[str]) -> list[tuple[int, int]]:
    return [(x, y) for y, row in enumerate(rows) for x, ch in enumerate(row) if ch != "#"]


def space_time_bfs(world: World, robot: int, start: int, goal: int, t0: int, horizon: int) -> int | None:
    """Fewest steps to a safe stop on `goal`, by breadth-first search over (cell, t).

    Uses only the table's public queries (`vertex_blocked`, `edge_blocked`) and its `last`
    and `hold_robot` arrays, so it is a reference the numba search can be held to.
    """
    tb = world.table
    holder = int(tb.hold_robot[goal])
    if holder >= 0 and holder != robot:
        return None
    earliest = max(t0, int(tb.last[goal]) + 1)
    frontier = {start}
    for g in range(horizon + 1):
        t = t0 + g
        if goal in frontier and t >= earliest:
            return g
        nxt = set()
        for u in frontier:
            for v in [u, *(int(w) for w in world.grid.neighbors[u] if w >= 0)]:
                if tb.vertex_blocked(v, t + 1, robot):
                    continue
                if v != u and tb.edge_blocked(u, v, t, robot):
                    continue
                nxt.add(v)
        frontier = nxt
    return None


def assert_valid_path(world: World, path: np.ndarray, start: int, goal: int) -> None:
    """Starts on `start`, ends on `goal`, every step a wait or a 4-neighbour move on a free cell."""
    assert path[0] == start and path[-1] == goal
    for u, v in zip(path[:-1], path[1:]):
        assert v == u or v in world.grid.neighbors[u], f"{world.xy([u, v])} is not a move"
    assert world.grid.passable[world.grid.xy[path][:, 1], world.grid.xy[path][:, 0]].all()


def trace(world: World, paths: dict[int, tuple[int, np.ndarray]], n: int) -> np.ndarray:
    """[T, n, 2] positions: robot j follows path (t0, cells), standing on its ends before and after."""
    t_end = max(t0 + len(cells) for t0, cells in paths.values())
    pos = np.zeros((t_end, n, 2), dtype=np.int64)
    for j, (t0, cells) in paths.items():
        for t in range(t_end):
            pos[t, j] = world.grid.xy[cells[min(max(t - t0, 0), len(cells) - 1)]]
    return pos


# ----------------------------------------------------------------- optimal lengths, no reservations
@pytest.mark.parametrize(("rows", "start", "goal", "moves"), [
    (MAZE, (0, 0), (8, 0), 18),  # down the left side, along the bottom, up the right side
    (MAZE, (3, 0), (5, 0), 14),  # down x = 3, round the x = 3..5 wall of row 3 by row 4, up x = 5
    (ROOMS, (0, 0), (12, 6), 18),  # row 0 to x = 5, down to row 2, (6, 3), row 4 to x = 8, row 6
])
def test_hand_counted_lengths(rows, start, goal, moves):
    w = World(rows)
    path = w.search(0, w.c(*start), w.c(*goal))
    assert len(path) - 1 == moves
    assert np.count_nonzero(path[1:] != path[:-1]) == moves  # no waits on an empty table


@pytest.mark.parametrize("rows", [MAZE, ROOMS, POCKET], ids=["maze", "rooms", "pocket"])
def test_lengths_equal_bfs_for_every_pair_from_a_few_starts(rows):
    w = World(rows)
    cells = free_cells(rows)
    for start in cells[:: max(1, len(cells) // 6)]:
        reference = bfs_lengths(rows, start)
        for goal in cells:
            path = w.search(0, w.c(*start), w.c(*goal))
            if goal not in reference:
                assert path is None, f"{start} -> {goal} is unreachable but A* found {w.xy(path)}"
                continue
            assert path is not None, f"{start} -> {goal}"
            assert len(path) - 1 == reference[goal], f"{start} -> {goal}"
            assert_valid_path(w, path, w.c(*start), w.c(*goal))


def test_start_on_goal_is_a_path_of_one_cell():
    w = World(MAZE)
    assert w.search(0, w.c(2, 2), w.c(2, 2)).tolist() == [w.c(2, 2)]


def test_unreachable_goal_gives_no_path():
    w = World(POCKET)
    assert w.distances.d(w.c(0, 0), w.c(4, 4)) == UNREACHABLE
    assert w.search(0, w.c(0, 0), w.c(4, 4)) is None
    assert w.search(0, w.c(4, 4), w.c(0, 0)) is None


def test_horizon_shorter_than_the_distance_gives_no_path():
    w = World(MAZE)
    assert w.search(0, w.c(0, 0), w.c(8, 0), horizon=17) is None
    assert len(w.search(0, w.c(0, 0), w.c(8, 0), horizon=18)) == 19


def test_deterministic_same_path_twice_and_on_a_fresh_world():
    first = World(ROOMS)
    a = first.search(0, first.c(0, 0), first.c(12, 6))
    b = first.search(0, first.c(0, 0), first.c(12, 6))
    second = World(ROOMS)
    c = second.search(0, second.c(0, 0), second.c(12, 6))
    assert a.tolist() == b.tolist() == c.tolist()


# ----------------------------------------------------------------- vertex reservations
# A corridor y = 0 (x 0..6) with a side cell (3, 1): the only way from x = 0 to x = 6.
TEE = [
    ".......",
    "###.###",
]


def test_vertex_reservation_on_the_only_corridor_forces_an_exact_wait():
    w = World(TEE)
    # Robot 1 comes up from (3, 1), stands on (3, 0) at steps 3, 4, 5, goes back down at 6.
    other = w.reserve_xy(1, 2, [(3, 1), (3, 0), (3, 0), (3, 0), (3, 1)])
    path = w.search(0, w.c(0, 0), w.c(6, 0))
    # Unhindered it would be on (3, 0) at step 3 and on the goal at 6; it can enter only at 6.
    assert len(path) - 1 == 9
    assert np.count_nonzero(path[1:] == path[:-1]) == 3
    assert int(np.flatnonzero(path == w.c(3, 0))[0]) == 6
    for t, cell in enumerate(path):
        assert not w.table.vertex_blocked(int(cell), t, 0)
    assert validate_trace(trace(w, {0: (0, path), 1: (2, other)}, 2), w.grid.passable) == []


def test_vertex_reservation_is_ignored_by_its_own_robot():
    w = World(TEE)
    w.reserve_xy(0, 0, [(0, 0), (1, 0), (2, 0)])
    assert not w.table.vertex_blocked(w.c(1, 0), 1, 0)
    assert w.table.vertex_blocked(w.c(1, 0), 1, 1)
    assert not w.table.vertex_blocked(w.c(1, 0), 2, 1)


# ----------------------------------------------------------------- edge (swap) conflicts
def test_swap_is_refused_even_when_the_vertices_are_free():
    # A 2 x 2 square: robot 1 moves (1, 0) -> (0, 0) over 0 -> 1; robot 0 on (0, 0) wants (1, 0).
    w = World(["..", ".."])
    w.reserve_xy(1, 0, [(1, 0), (0, 0)])
    assert w.table.edge_blocked(w.c(0, 0), w.c(1, 0), 0, 0)
    assert not w.table.vertex_blocked(w.c(1, 0), 1, 0)
    path = w.search(0, w.c(0, 0), w.c(1, 0))
    # The one-step swap is refused: round the square instead, 3 steps.
    assert w.xy(path) == [(0, 0), (0, 1), (1, 1), (1, 0)]


def test_edge_blocked_is_only_the_reverse_move_of_another_robot():
    w = World(["...."])
    w.reserve_xy(1, 0, [(2, 0), (1, 0)])
    tb = w.table
    assert tb.edge_blocked(w.c(1, 0), w.c(2, 0), 0, 0)  # the swap
    assert not tb.edge_blocked(w.c(1, 0), w.c(2, 0), 0, 1)  # its own move, reversed
    assert not tb.edge_blocked(w.c(1, 0), w.c(2, 0), 1, 0)  # another step
    assert not tb.edge_blocked(w.c(3, 0), w.c(2, 0), 0, 0)  # following it is not a swap
    assert not tb.edge_blocked(w.c(2, 0), w.c(1, 0), 0, 0)  # the same move (a vertex conflict)


# A 1-wide corridor y = 0 (x 0..8) with one passing bay (4, 1).
BAY = [
    ".........",
    "####.####",
]


def test_head_on_in_a_corridor_the_second_plan_does_not_swap():
    w = World(BAY)
    first = w.reserve_xy(1, 0, [(x, 0) for x in range(8, -1, -1)])  # (8, 0) -> (0, 0), no waits
    second = w.search(0, w.c(1, 0), w.c(8, 0))
    assert second is not None
    # It must step into the bay to let robot 1 pass: 7 moves along, 1 in and 1 out of the bay.
    assert w.c(4, 1) in second
    assert len(second) - 1 == 9
    for t, (u, v) in enumerate(zip(second[:-1], second[1:])):
        assert not w.table.edge_blocked(int(u), int(v), t, 0), f"swap at step {t}"
        assert not w.table.vertex_blocked(int(v), t + 1, 0), f"vertex conflict at step {t + 1}"
    assert validate_trace(trace(w, {0: (0, second), 1: (0, first)}, 2), w.grid.passable) == []


def test_head_on_in_a_corridor_without_a_bay_gives_no_path():
    w = World(["........."])
    w.reserve_xy(1, 0, [(x, 0) for x in range(8, -1, -1)])
    assert w.search(0, w.c(1, 0), w.c(8, 0), horizon=60) is None


# ----------------------------------------------------------------- the goal-hold rule
OPEN5 = ["....."] * 5


def test_goal_crossed_at_step_T_is_parked_on_at_T_plus_1():
    w = World(OPEN5)
    goal = w.c(2, 2)
    # Robot 1 crosses the goal at step T = 5 along row 2.
    w.reserve_xy(1, 3, [(0, 2), (1, 2), (2, 2), (3, 2), (4, 2)])
    assert w.table.last[goal] == 5
    path = w.search(0, w.c(2, 0), goal)
    assert len(path) - 1 == 6  # d = 2, but the goal is free for good only from step 6
    assert path[5] != goal


def test_goal_crossed_late_sets_the_arrival_exactly():
    w = World(OPEN5)
    goal = w.c(2, 2)
    # Robot 1 crosses the goal at step T = 20 down column 2 and parks on (2, 4).
    w.reserve_xy(1, 18, [(2, 0), (2, 1), (2, 2), (2, 3), (2, 4)])
    path = w.search(0, w.c(0, 2), goal)
    assert len(path) - 1 == 21  # d = 2; the goal is the robot's for good from step T + 1
    assert path[20] != goal and path[21] == goal


def test_a_parked_robot_blocks_its_cell_from_hold_from_on():
    w = World([".........", "####.####", "####.####"])
    # Robot 1 comes up the side corridor and parks on (4, 0) at step 4, holding it from then on.
    w.reserve_xy(1, 2, [(4, 2), (4, 1), (4, 0)])
    tb = w.table
    assert tb.hold_from[w.c(4, 0)] == 4 and tb.hold_robot[w.c(4, 0)] == 1
    assert not tb.vertex_blocked(w.c(4, 0), 3, 0)
    assert tb.vertex_blocked(w.c(4, 0), 4, 0) and tb.vertex_blocked(w.c(4, 0), 10_000, 0)
    # Going left along the corridor, robot 0 gets past (4, 0) only if it is there before step 4.
    assert len(w.search(0, w.c(6, 0), w.c(0, 0))) - 1 == 6
    assert len(w.search(0, w.c(7, 0), w.c(0, 0))) - 1 == 7
    assert w.search(0, w.c(8, 0), w.c(0, 0)) is None


def test_never_plans_to_park_on_a_cell_another_robot_holds_even_later():
    w = World(OPEN5)
    goal = w.c(4, 4)
    # Robot 1 arrives on the goal at step 8 and holds it from then on.
    w.reserve_xy(1, 0, [(0, 4), (0, 4), (0, 4), (0, 4), (0, 4), (1, 4), (2, 4), (3, 4), (4, 4)])
    assert w.table.hold_from[goal] == 8
    # Robot 0 could be there at step 2, long before the hold starts: still refused.
    assert w.search(0, w.c(4, 2), goal) is None
    # Unless robot 1 is movable and its hold counts only up to some step.
    movable = np.zeros(N_ROBOTS, dtype=np.bool_)
    movable[1] = True
    assert w.search(0, w.c(4, 2), goal, movable=movable) is None
    assert w.search(0, w.c(4, 2), goal, movable=movable, until=10) is not None


def test_planner_names_the_holder_that_cannot_move():
    w = World(OPEN5)
    planner = Planner(w.grid.neighbors, w.distances, np.array([], dtype=np.int32), AStar(ring=RING))
    goal = w.c(4, 4)
    table = planner.new_table()
    table.hold(0, w.c(0, 0), 0)
    table.hold(1, goal, 0)
    before = table.stamp.copy(), table.cells.copy()
    result = planner.plan(table, 0, w.c(0, 0), goal, 0, np.zeros(2, dtype=np.bool_))
    assert result.leg is None and not result.asides and result.blocked_by == 1
    assert np.array_equal(table.stamp, before[0]) and np.array_equal(table.cells, before[1])


# ----------------------------------------------------------------- the heuristic with `earliest`
def _random_scene(rows: list[str], seed: int, others: int) -> tuple[World, np.random.Generator]:
    """A world whose table holds `others` robots' plans between random cells, planned in turn."""
    w = World(rows)
    rng = np.random.default_rng(seed)
    planner = Planner(w.grid.neighbors, w.distances, np.array([], dtype=np.int32), AStar(ring=RING))
    cells = np.arange(w.grid.n_free)
    for k in range(1, others + 1):
        start, goal = (int(c) for c in rng.choice(cells, size=2, replace=False))
        t0 = int(rng.integers(0, 6))
        if w.table.hold_robot[start] >= 0 or w.table.hold_robot[goal] >= 0:
            continue
        result = planner.plan(w.table, k, start, goal, t0, np.zeros(N_ROBOTS, dtype=np.bool_))
        if result.leg is None:
            w.table.hold(k, start, t0)
    return w, rng


@pytest.mark.parametrize("seed", range(12))
def test_lengths_against_reservations_equal_a_space_time_bfs(seed):
    w, rng = _random_scene(ROOMS, seed, others=5)
    tried = 0
    for _ in range(25):
        start, goal = (int(c) for c in rng.choice(w.grid.n_free, size=2, replace=False))
        if w.table.hold_robot[start] >= 0 and w.table.hold_robot[start] != 0:
            continue
        if w.table.vertex_blocked(start, 0, 0) or w.table.vertex_blocked(start, 1, 0):
            continue
        tried += 1
        reference = space_time_bfs(w, 0, start, goal, 0, 120)
        path = w.search(0, start, goal, horizon=120)
        far = w.search(0, start, goal, horizon=RING - 1)
        uniform = w.search(0, start, goal, horizon=120,
                           h=np.where(w.distances.row(goal) == UNREACHABLE, UNREACHABLE, 0).astype(np.uint16))
        if reference is None:
            assert path is None and uniform is None
            continue
        assert path is not None and len(path) - 1 == reference
        assert far is not None and len(far) - 1 == reference
        assert uniform is not None and len(uniform) - 1 == reference
        assert_valid_path(w, path, start, goal)
        for t, (u, v) in enumerate(zip(path[:-1], path[1:])):
            assert not w.table.vertex_blocked(int(v), t + 1, 0)
            assert v == u or not w.table.edge_blocked(int(u), int(v), t, 0)
        assert int(path[-1]) == goal and len(path) - 1 > int(w.table.last[goal])
    assert tried > 5


def test_earliest_in_the_heuristic_keeps_the_optimum_when_the_goal_clears_late():
    # The goal is crossed at step 40: the search must wait, and waiting anywhere costs the same.
    w = World(MAZE)
    goal = w.c(8, 0)
    w.reserve_xy(1, 38, [(8, 2), (8, 1), (8, 0), (8, 1), (8, 2), (8, 3)])
    path = w.search(0, w.c(0, 0), goal, horizon=RING - 1)
    assert len(path) - 1 == 41
    assert len(w.search(0, w.c(0, 0), goal, horizon=41)) == 42
    assert w.search(0, w.c(0, 0), goal, horizon=40) is None
    assert space_time_bfs(w, 0, w.c(0, 0), goal, 0, 60) == 41
