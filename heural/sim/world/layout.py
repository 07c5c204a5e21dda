"""A layout: a Moving AI map plus the charging docks and task stations on it (docs/model.md, The world).

A `layout` option (heural.sim.world.settings.LayoutConfig, conf/layout/*.yaml) names the map, the
docks (a list of [x, y], or `auto`: a number of them, fixed or per robot of the fleet) and the stations (`origins`, `destinations`: lists of
[x, y], or null for any free non-dock cell). Moving AI maps can hold enclosed pockets, so docks, stations and (in
datasets) robots are restricted to the largest connected component of free cells; the grid
itself stays as the map says.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from heural.errors import ConfigError
from heural.sim.world.distances import bfs_row
from heural.sim.world.grid import Grid, load_map
from heural.sim.world.settings import LayoutConfig, resolve_map



@dataclass(frozen=True, eq=False)
class Layout:
    """Free-cell indices of the docks and task stations on `grid`.

    `has_stations` is False when the layout names no stations; then `origins` and
    `destinations` are every free non-dock cell of the main component. `component` is bool
    [n]: True for the free cells in the largest connected component.
    """

    name: str
    grid: Grid
    docks: np.ndarray
    origins: np.ndarray
    destinations: np.ndarray
    has_stations: bool
    component: np.ndarray


@numba.njit(cache=True)
def _component_labels(neighbors):
    """Label each free cell with the index of its connected component (flood fill)."""
    n = neighbors.shape[0]
    labels = np.full(n, -1, dtype=np.int32)
    queue = np.empty(n, dtype=np.int32)
    n_labels = 0
    for start in range(n):
        if labels[start] >= 0:
            continue
        labels[start] = n_labels
        queue[0] = start
        head, tail = 0, 1
        while head < tail:
            cell = queue[head]
            head += 1
            for k in range(neighbors.shape[1]):
                nxt = neighbors[cell, k]
                if nxt >= 0 and labels[nxt] < 0:
                    labels[nxt] = n_labels
                    queue[tail] = nxt
                    tail += 1
        n_labels += 1
    return labels


def largest_component(grid: Grid) -> np.ndarray:
    """bool [n]: the free cells of the largest connected component (ties: the lowest-numbered)."""
    labels = _component_labels(grid.neighbors)
    return labels == np.argmax(np.bincount(labels))


def auto_docks(grid: Grid, allowed: np.ndarray, n_docks: int, where: str) -> np.ndarray:
    """Spread `n_docks` docks by farthest-point placement over the allowed open-floor cells.

    Candidates are allowed cells whose 4 neighbours and at least 2 diagonal neighbours are
    free, so a dock never blocks a single-width aisle nor sits on a crossing of two, where
    robots queueing to charge would cut both (all allowed cells if no cell qualifies). The first dock is the
    lowest-indexed candidate; each next one maximises the distance to its nearest chosen dock,
    ties to the lowest index, so placement is deterministic.
    """
    padded = np.pad(grid.passable, 1, constant_values=False)
    x, y = grid.xy[:, 0] + 1, grid.xy[:, 1] + 1
    diagonals = sum(padded[y + dy, x + dx].astype(int) for dx in (-1, 1) for dy in (-1, 1))
    open_floor = allowed & (grid.neighbors >= 0).all(axis=1) & (diagonals >= 2)
    candidates = np.flatnonzero(open_floor if open_floor.any() else allowed).astype(np.int32)
    if n_docks > candidates.size:
        raise ConfigError(f"{where}: n_docks={n_docks} but only {candidates.size} cells can take a dock (allowed 1..{candidates.size})")
    nearest = np.full(candidates.size, np.iinfo(np.int64).max, dtype=np.int64)
    row = np.empty(grid.n_free, dtype=np.uint16)
    docks = [candidates[0]]
    for _ in range(1, n_docks):
        bfs_row(grid.neighbors, docks[-1], row)
        nearest = np.minimum(nearest, row[candidates])
        docks.append(candidates[np.argmax(nearest)])
    return np.array(docks, dtype=np.int32)


def _cells(grid: Grid, value, key: str, where: str, component: np.ndarray) -> np.ndarray:
    """Free-cell indices of a list of [x, y], each checked in range, passable, reachable and unique."""
    if not isinstance(value, list) or not value:
        raise ConfigError(f"{where}: {key} must be a non-empty list of [x, y] cells, got {value!r}")
    cells = []
    for item in value:
        if not (isinstance(item, list) and len(item) == 2 and all(isinstance(v, int) and not isinstance(v, bool) for v in item)):
            raise ConfigError(f"{where}: {key} entry {item!r} is not an [x, y] pair of integers")
        x, y = item
        label = f"{key.rstrip('s')} [{x}, {y}]"
        if not (0 <= x < grid.width and 0 <= y < grid.height):
            raise ConfigError(
                f"{where}: {label} is outside the {grid.width} x {grid.height} map (x 0..{grid.width - 1}, y 0..{grid.height - 1})"
            )
        cell = grid.index(x, y)
        if cell < 0:
            raise ConfigError(f"{where}: {label} is a blocked cell; it must be free")
        if not component[cell]:
            raise ConfigError(f"{where}: {label} lies outside the largest connected region of free cells")
        if cell in cells:
            raise ConfigError(f"{where}: {label} is listed twice in {key}; cells must be distinct")
        cells.append(cell)
    return np.array(cells, dtype=np.int32)


def dock_count(cfg: LayoutConfig, fleet: int | None) -> int | None:
    """How many docks `auto` places: n_docks, or one per `robots_per_dock` robots of `fleet`, rounded up."""
    if cfg.robots_per_dock is None:
        return cfg.n_docks
    if fleet is None:
        raise ConfigError(f"layout {cfg.name}: layout.robots_per_dock places docks by the fleet, and none was given")
    return math.ceil(fleet / cfg.robots_per_dock)


def load_layout(cfg: LayoutConfig, fleet: int | None = None) -> Layout:
    """Build a Layout from a `layout` option (heural.sim.world.settings), its cells checked on the map;
    `fleet` is the run's number of robots, which `robots_per_dock` sizes the docks by."""
    where = f"layout {cfg.name}"
    grid = load_map(resolve_map(cfg.map, where))
    component = largest_component(grid)
    component.flags.writeable = False

    stations = {}
    for key in ("origins", "destinations"):
        cells = getattr(cfg, key)
        stations[key] = None if cells is None else _cells(grid, cells, key, where, component)
    station_cells = np.zeros(grid.n_free, dtype=bool)
    for cells in stations.values():
        if cells is not None:
            station_cells[cells] = True

    n_docks = dock_count(cfg, fleet)
    if cfg.docks == "auto":
        docks = auto_docks(grid, component & ~station_cells, n_docks, where)
    else:
        docks = _cells(grid, cfg.docks, "docks", where, component)
        if n_docks is not None and n_docks != docks.size:
            raise ConfigError(f"{where}: n_docks={n_docks} but {docks.size} docks are listed; drop n_docks or make them agree")
        clash = docks[station_cells[docks]]
        if clash.size:
            x, y = grid.xy[clash[0]]
            raise ConfigError(f"{where}: dock [{x}, {y}] is also a station; docks and stations must be distinct cells")

    free = np.flatnonzero(component).astype(np.int32)
    free = free[~np.isin(free, docks)]
    origins = free if stations["origins"] is None else stations["origins"]
    destinations = free if stations["destinations"] is None else stations["destinations"]
    if origins.size == 1 and destinations.size == 1 and origins[0] == destinations[0]:
        x, y = grid.xy[origins[0]]
        raise ConfigError(f"{where}: the only origin and the only destination are both [{x}, {y}]; a task needs origin != destination")
    for array in (docks, origins, destinations):
        array.flags.writeable = False
    has_stations = stations["origins"] is not None or stations["destinations"] is not None
    return Layout(cfg.name, grid, docks, origins, destinations, has_stations, component)
