"""Static distances: known path lengths around a wall, symmetry, pockets, and both storage paths."""

import numpy as np
import pytest

from heural.sim.world.distances import UNREACHABLE, DistanceTable
from heural.sim.world.grid import Grid, load_map
from heural.sim.world.settings import MAPS_DIR as MAPS

WAREHOUSE = MAPS / "warehouse-10-20-10-2-1.map"


def grid_of(rows):
    return Grid.from_passable(np.array([[char == "." for char in row] for row in rows]))


# A wall at x = 2 from y = 0 to 3: the only way across is through (2, 4).
WALL = grid_of(["..@..", "..@..", "..@..", "..@..", "....."])
# The centre cell (2, 2) is enclosed by a ring of walls.
POCKET = grid_of([".....", ".@@@.", ".@.@.", ".@@@.", "....."])


@pytest.mark.parametrize("max_bytes", [512 * 2**20, 1], ids=["all-pairs", "per-goal"])
def test_exact_distances_around_a_wall(max_bytes):
    table = DistanceTable(WALL, max_bytes=max_bytes)
    d = lambda a, b: table.d(WALL.index(*a), WALL.index(*b))  # noqa: E731
    assert table.all_pairs == (max_bytes > 1)
    assert d((0, 0), (0, 0)) == 0
    assert d((0, 0), (0, 4)) == 4
    assert d((1, 0), (3, 0)) == 10
    assert d((0, 0), (4, 0)) == 12
    assert d((1, 3), (3, 3)) == 4
    assert d((4, 0), (2, 4)) == 6


def test_enclosed_pocket_is_unreachable():
    table = DistanceTable(POCKET)
    centre = POCKET.index(2, 2)
    row = table.row(centre)
    assert row[centre] == 0
    assert (np.delete(row, centre) == UNREACHABLE).all()
    assert table.d(POCKET.index(0, 0), centre) == UNREACHABLE
    assert table.d(POCKET.index(0, 0), POCKET.index(4, 4)) == 8


def test_rows_are_read_only_views_of_one_table():
    table = DistanceTable(WALL)
    row = table.row(3)
    assert row.dtype == np.uint16 and row.shape == (WALL.n_free,)
    assert np.shares_memory(row, table.row(3)) and not row.flags.writeable


def test_table_is_symmetric_and_per_goal_rows_match_it():
    grid = load_map(MAPS / "sorting64.map")
    table = DistanceTable(grid)
    full = np.stack([table.row(goal) for goal in range(grid.n_free)])
    np.testing.assert_array_equal(full, full.T)
    small = DistanceTable(grid, max_bytes=10 * grid.n_free * 2)
    assert not small.all_pairs
    for goal in list(range(0, grid.n_free, 37)) + [0, 37, 0]:
        np.testing.assert_array_equal(small.row(goal), table.row(goal))
    assert small.d(5, 3000) == table.d(5, 3000) == table.d(3000, 5)


def test_warehouse_all_pairs_table_builds():
    grid = load_map(WAREHOUSE)
    table = DistanceTable(grid)
    assert table.all_pairs
    full = np.stack([table.row(goal) for goal in (0, 1000, 5698)])
    assert full.max() < UNREACHABLE
    assert [full[k, goal] for k, goal in enumerate((0, 1000, 5698))] == [0, 0, 0]
