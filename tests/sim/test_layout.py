"""Layouts: the shipped open64 and sorting64, auto docks on any Moving AI map, and bad configs."""

from pathlib import Path

import numpy as np
import pytest
import yaml

from heural.config import load_option
from heural.errors import ConfigError
from heural.sim.world.distances import UNREACHABLE, DistanceTable
from heural.sim.world.layout import load_layout
from heural.sim.world.settings import MAPS_DIR
from heural.sim.world.settings import LayoutConfig, layout_from

CONF = Path(__file__).resolve().parents[2] / "conf" / "layout"
WAREHOUSE = MAPS_DIR / "warehouse-10-20-10-2-1.map"


def config(name, **changes):
    """The shipped option file `name` with `changes`, built from a plain mapping (a benchmark's, a test's)."""
    cfg = yaml.safe_load((CONF / f"{name}.yaml").read_text())
    cfg.update(changes)
    return layout_from(cfg)


def cells(layout, indices):
    return layout.grid.xy[indices].tolist()


def test_open64_is_the_papers_empty_floor():
    layout = load_layout(config("open64"))
    assert (layout.grid.width, layout.grid.height, layout.grid.n_free) == (64, 64, 4096)
    assert cells(layout, layout.docks) == [[0, 16], [0, 47], [63, 16], [63, 47], [16, 0], [47, 0], [16, 63], [47, 63]]
    assert not layout.has_stations
    assert layout.component.all()
    np.testing.assert_array_equal(layout.origins, layout.destinations)
    assert layout.origins.size == 4096 - 8 and not np.isin(layout.docks, layout.origins).any()


def test_sorting64_stations_docks_and_connectivity():
    layout = load_layout(config("sorting64"))
    grid = layout.grid
    assert (grid.width, grid.height, grid.n_free) == (64, 64, 3744)
    assert (layout.origins.size, layout.destinations.size, layout.docks.size) == (16, 18, 6)
    assert layout.has_stations and layout.component.all()
    assert all(y == 63 for _, y in cells(layout, layout.docks))
    assert all(x == 10 for x, _ in cells(layout, layout.origins))
    assert all(x == 63 for x, _ in cells(layout, layout.destinations))
    # Every bin sits at the right end of a belt and opens onto the aisle at x = 11.
    for x, y in cells(layout, layout.origins):
        assert not grid.passable[y, x - 1] and grid.passable[y, x + 1]
    table = DistanceTable(grid)
    assert max(table.row(goal).max() for goal in range(grid.n_free)) < UNREACHABLE


def test_warehouse_loads_with_deterministic_auto_docks_on_open_floor():
    cfg = LayoutConfig(name="movingai", map="warehouse-10-20-10-2-1.map", docks="auto", n_docks=8)
    layout = load_layout(cfg)
    grid = layout.grid
    assert (grid.width, grid.height, grid.n_free) == (161, 63, 5699)
    # The shelf area has only 1-wide aisles, so every dock is on the open floor at either end.
    assert cells(layout, layout.docks) == [[2, 2], [158, 60], [136, 2], [24, 60], [25, 19], [158, 20], [5, 39], [138, 40]]
    np.testing.assert_array_equal(load_layout(cfg).docks, layout.docks)
    assert (grid.neighbors[layout.docks] >= 0).all()
    x, y = grid.xy[layout.docks].T
    diagonals = sum(grid.passable[y + dy, x + dx].astype(int) for dx in (-1, 1) for dy in (-1, 1))
    assert (diagonals >= 2).all()
    assert layout.origins.size == 5699 - 8 and not layout.has_stations


def test_robots_per_dock_grows_the_docks_with_the_fleet():
    fixed = load_layout(LayoutConfig(name="movingai", map="warehouse-10-20-10-2-1.map", docks="auto", n_docks=8))
    per = LayoutConfig(name="movingai", map="warehouse-10-20-10-2-1.map", docks="auto", robots_per_dock=8)
    # One dock per 8 robots, rounded up; farthest-point placement is greedy, so the first 8 docks are n_docks=8's.
    for fleet, n_docks in ((100, 13), (800, 100), (1600, 200), (7, 1)):
        docks = load_layout(per, fleet).docks
        assert len(docks) == n_docks == len(set(docks.tolist()))
        np.testing.assert_array_equal(docks[:min(8, n_docks)], fixed.docks[:min(8, n_docks)])
    with pytest.raises(ConfigError, match=r"^layout movingai: layout.robots_per_dock places docks by the fleet, "
                                          r"and none was given$"):
        load_layout(per)


@pytest.mark.parametrize(
    ("keys", "message"),
    [
        ({"docks": "auto", "n_docks": 8, "robots_per_dock": 8}, r"takes layout.n_docks or layout.robots_per_dock, not both"),
        ({"docks": "auto"}, r"takes layout.n_docks or layout.robots_per_dock, not neither"),
        ({"docks": "auto", "robots_per_dock": 0}, r"layout.robots_per_dock must be an integer >= 1 or null, got 0"),
        ({"docks": [[2, 2]], "robots_per_dock": 4}, r"robots_per_dock=4 places docks, so it needs docks: auto"),
    ],
)
def test_the_dock_count_is_given_once(keys, message):
    with pytest.raises(ConfigError, match=message):
        LayoutConfig(name="movingai", map="warehouse-10-20-10-2-1.map", **keys)


def test_the_shipped_options_are_layout_configs_with_only_their_own_values():
    assert load_option("layout", "sorting64") == config("sorting64")
    assert load_option("layout", "open64") == LayoutConfig(name="open64", map="open64.map", docks=[
        [0, 16], [0, 47], [63, 16], [63, 47], [16, 0], [47, 0], [16, 63], [47, 63]])
    assert (config("open64").n_docks, config("open64").origins, config("open64").destinations) == (None, None, None)


def test_movingai_requires_a_map():
    with pytest.raises(ConfigError, match=r"^layout.map is required: set layout.map=VALUE on the command line$"):
        load_option("layout", "movingai")
    with pytest.raises(ConfigError, match=r"layout movingai: set layout.map=PATH"):
        load_layout(config("movingai"))


def test_pockets_are_left_out_and_relative_map_paths_resolve(tmp_path, monkeypatch):
    rows = [".......", ".@@@...", ".@.@...", ".@@@...", "......."]
    (tmp_path / "pocket.map").write_text("type octile\nheight 5\nwidth 7\nmap\n" + "\n".join(rows) + "\n")
    monkeypatch.chdir(tmp_path)
    layout = load_layout(config("movingai", map="pocket.map", n_docks=2))
    pocket = layout.grid.index(2, 2)
    assert not layout.component[pocket] and layout.component.sum() == layout.grid.n_free - 1
    assert pocket not in layout.origins and pocket not in layout.docks
    # Open floor here is (5, 1)..(5, 3); the farthest from (5, 1) is (5, 3).
    assert cells(layout, layout.docks) == [[5, 1], [5, 3]]
    with pytest.raises(ConfigError, match=r"origin \[2, 2\] lies outside the largest connected region"):
        load_layout(config("movingai", map="pocket.map", origins=[[2, 2]]))


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"docks": [[3, 70]]}, r"layout sorting64: dock \[3, 70\] is outside the 64 x 64 map"),
        ({"docks": [[2, 4]]}, r"layout sorting64: dock \[2, 4\] is a blocked cell"),
        ({"docks": [[14, 63], [14, 63]]}, r"dock \[14, 63\] is listed twice"),
        ({"docks": [[10, 4]]}, r"dock \[10, 4\] is also a station"),
        ({"docks": [[14, 63]], "n_docks": 3}, r"n_docks=3 but 1 docks are listed"),
        ({"docks": "auto", "n_docks": 0}, r"layout.n_docks must be an integer >= 1 or null, got 0"),
        ({"docks": "auto", "n_docks": 5000}, r"n_docks=5000 but only"),
        ({"origins": [[10, 4, 1]]}, r"origins entry \[10, 4, 1\] is not an \[x, y\] pair"),
        ({"destinations": []}, r"destinations must be a non-empty list"),
        ({"origins": [[63, 5]], "destinations": [[63, 5]]}, r"only origin and the only destination are both \[63, 5\]"),
        ({"map": "missing.map"}, r"map 'missing.map' is neither in"),
        ({"colour": "red"}, r"unknown keys \['colour'\]"),
    ],
)
def test_bad_layout_config_is_one_line(changes, message):
    with pytest.raises(ConfigError, match=message) as err:
        load_layout(config("sorting64", **changes))
    assert "\n" not in str(err.value)
