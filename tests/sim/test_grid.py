"""Moving AI map loading: cell numbering, the neighbour table, and every malformed-file case."""

import numpy as np
import pytest

from heural.errors import ConfigError
from heural.sim.world.grid import Grid, load_map

HEADER = "type octile\nheight 3\nwidth 4\nmap\n"


def write(tmp_path, text, name="m.map"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_cells_are_numbered_row_major_with_neighbours_in_fixed_order(tmp_path):
    grid = load_map(write(tmp_path, HEADER + ".G@.\nS..T\n@W..\n"))
    assert (grid.width, grid.height, grid.n_free) == (4, 3, 8)
    assert grid.xy.tolist() == [[0, 0], [1, 0], [3, 0], [0, 1], [1, 1], [2, 1], [2, 2], [3, 2]]
    assert grid.cell_of.tolist() == [[0, 1, -1, 2], [3, 4, 5, -1], [-1, -1, 6, 7]]
    # (x+1, y), (x-1, y), (x, y+1), (x, y-1)
    assert grid.neighbors[4].tolist() == [5, 3, -1, 1]
    assert grid.neighbors[2].tolist() == [-1, -1, -1, -1]
    assert grid.neighbors[6].tolist() == [7, -1, -1, 5]
    assert grid.index(2, 1) == 5
    assert grid.index(2, 0) == -1
    assert grid.index(4, 0) == -1
    assert grid.index(-1, 0) == -1
    assert grid.neighbors.dtype == np.int32 and grid.xy.dtype == np.int32 and grid.cell_of.dtype == np.int32


def test_from_passable_matches_the_loaded_map(tmp_path):
    loaded = load_map(write(tmp_path, HEADER + "..@.\n....\n@...\n"))
    built = Grid.from_passable(loaded.passable)
    for field in ("passable", "cell_of", "xy", "neighbors"):
        np.testing.assert_array_equal(getattr(built, field), getattr(loaded, field))


def test_height_and_width_may_come_in_either_order(tmp_path):
    grid = load_map(write(tmp_path, "type octile\nwidth 4\nheight 3\nmap\n....\n....\n....\n"))
    assert (grid.width, grid.height, grid.n_free) == (4, 3, 12)


@pytest.mark.parametrize(
    ("text", "line"),
    [
        ("", ":1:"),
        ("height 3\nwidth 4\nmap\n....\n....\n....\n", ":1:"),
        ("type octile\nheight three\nwidth 4\nmap\n....\n....\n....\n", ":2:"),
        ("type octile\nheight 3\nheight 4\nmap\n....\n....\n....\n", ":3:"),
        ("type octile\nheight 3\nwidth 4\n....\n....\n....\n", ":4:"),
        (HEADER + "....\n....\n", ":7:"),
        (HEADER + "....\n....\n....\n....\n", ":8:"),
        (HEADER + "....\n...\n....\n", ":6:"),
        (HEADER + "....\n..x.\n....\n", ":6:"),
        (HEADER + "@@@@\nTTTT\nOOOO\n", ":5"),
    ],
    ids=["empty", "no-type", "bad-height", "no-width", "no-map-line", "too-few-rows", "too-many-rows",
         "short-row", "unknown-char", "no-free-cell"],
)
def test_malformed_map_names_file_and_line(tmp_path, text, line):
    path = write(tmp_path, text, name="bad.map")
    with pytest.raises(ConfigError) as err:
        load_map(path)
    message = str(err.value)
    assert "bad.map" in message and line in message and "\n" not in message


def test_missing_map_file(tmp_path):
    with pytest.raises(ConfigError, match="nowhere.map: file not found"):
        load_map(tmp_path / "nowhere.map")
