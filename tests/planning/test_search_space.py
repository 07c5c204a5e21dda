"""The search's scratch space and PIBT's priority order, kept between calls (heural.planning.astar,
heural.planning.pibt): what they keep must never change an answer.

A search starts in a small index of the states it pushed and moves to the dense table when it
outgrows it; a give-up happens at exactly `max_expansions` expansions; PIBT's priority order,
kept up to date by each step, is the sort by (-elapsed, tie) at every step.
"""

import numpy as np
import pytest

from heural.planning.astar import _INDEX_STATES, _MARK_MAX, SearchSpace, space_time_astar
from heural.planning.pibt import PIBT
from heural.planning.reservation import ALWAYS, ReservationTable
from heural.sim.world.distances import DistanceTable
from heural.sim.world.grid import Grid

RING = 256


class Open:
    """An open w x h floor (cell x + w * y), its distances, a table and a search space."""

    def __init__(self, w: int, h: int, max_expansions: int = 50_000):
        self.w = w
        self.grid = Grid.from_passable(np.ones((h, w), dtype=bool))
        self.distances = DistanceTable(self.grid)
        self.table = ReservationTable(self.grid.n_free, RING)
        self.space = SearchSpace(self.grid.n_free, RING, max_expansions)

    def c(self, x: int, y: int) -> int:
        return self.grid.index(x, y)

    def search(self, start: int, goal: int, t0: int = 0, horizon: int = 200, budget: int | None = None):
        """(result, path): the number of cells (or -1, -2) and the path's cells."""
        sp, tb = self.space, self.table
        n = space_time_astar(self.grid.neighbors, self.distances.row(goal), tb.stamp, tb.owner, tb.base, tb.cells,
                             np.zeros(4, dtype=np.bool_), ALWAYS, 0, start, goal, t0, horizon,
                             budget or sp.max_expansions, sp.nodes, sp.index, sp.seen, sp.mark, sp.buckets, sp.path)
        return n, sp.path[:max(n, 0)].tolist()


def rooms(wait_until: int) -> Open:
    """Two 4 x 4 rooms joined by the door (4, 0), where robot 1 stands until step `wait_until`."""
    world = Open(9, 4)
    world.grid = Grid.from_passable(np.array([[x != 4 or y == 0 for x in range(9)] for y in range(4)]))
    world.distances = DistanceTable(world.grid)
    world.table = ReservationTable(world.grid.n_free, RING)
    door = [world.c(4, 0)] * (wait_until + 1)
    world.table.reserve(1, 0, np.array(door + [world.c(x, 0) for x in range(5, 9)], dtype=np.int32))
    return world


def flood(world: Open):
    """Robot 0 from (0, 0) to (8, 3) behind robot 1: its search fills the first room's space-time
    cone while the door is taken."""
    return world.search(world.c(0, 0), world.c(8, 3))


def test_a_search_that_outgrows_the_small_index_finds_the_exact_arrival():
    world = rooms(40)
    n, path = flood(world)
    # Through the door at step 41, the earliest, then 7 steps to (8, 3): 49 cells, t = 0..48.
    assert n == 49 and path[41] == world.c(4, 0) and path[40] != path[41] and path[-1] == world.c(8, 3)
    assert world.space.mark[0] == 1, "the search moved to the dense table, once"


def test_stale_entries_of_earlier_searches_change_no_path():
    expected = flood(rooms(40))
    world = rooms(38)
    assert flood(world)[0] == 47 and world.space.mark[0] == 1  # it leaves stamps in the dense table
    world.search(world.c(0, 3), world.c(2, 0))  # small: leaves entries in the small index
    later = rooms(40)
    later.space = world.space
    assert flood(later) == expected
    assert later.space.mark[0] == 2


def test_the_dense_tables_stamp_wraps_around_with_a_cleared_table():
    expected = flood(rooms(40))
    world = rooms(40)
    world.space.mark[0] = _MARK_MAX - 1
    world.space.seen[:] = 1  # what a search stamped 1 would have left
    assert flood(world) == expected
    assert world.space.mark[0] == 1 and int(world.space.seen.max()) == 1


def test_a_search_under_the_small_index_size_never_touches_the_dense_table():
    world = Open(8, 8)
    n, _ = world.search(world.c(0, 0), world.c(7, 7))
    assert n == 15 and world.space.mark[0] == 0
    assert _INDEX_STATES == 512


@pytest.mark.parametrize(("budget", "expected"), [(13, -2), (14, 15), (15, 15)])
def test_a_search_gives_up_after_exactly_max_expansions(budget, expected):
    """From (0, 0) to (7, 7) on an open floor, h being exact, A* expands one state per step: the
    14 before the goal, whose pop ends the search."""
    world = Open(8, 8)
    assert world.search(world.c(0, 0), world.c(7, 7), budget=budget)[0] == expected


def test_pibt_keeps_its_priority_order_the_sort_of_every_step():
    """Twelve robots on a 6 x 6 floor, new random goals as they arrive: after every step the order
    kept by the step is the sort by (-elapsed, tie), and robots on their goal are last."""
    grid = Grid.from_passable(np.ones((6, 6), dtype=bool))
    solver = PIBT(grid.neighbors, DistanceTable(grid), swap=True)
    rng = np.random.default_rng(3)
    pos = rng.choice(grid.n_free, 12, replace=False).astype(np.int32)
    goal = rng.choice(grid.n_free, 12).astype(np.int32)
    solver.reset(pos, seed=7)
    reached = 0
    for _ in range(60):
        pos = solver.step(pos, goal, np.zeros(12, dtype=np.bool_))
        at_goal = pos == goal
        reached += int(at_goal.sum())
        assert solver.order.tolist() == np.lexsort((solver.tie, -solver.elapsed)).tolist()
        assert set(solver.order[len(solver.order) - int(at_goal.sum()):].tolist()) == set(np.flatnonzero(at_goal))
        goal[at_goal] = rng.choice(grid.n_free, int(at_goal.sum()))
    assert reached > 12
