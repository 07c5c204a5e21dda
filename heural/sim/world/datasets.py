"""Task lists and initial robot states: generated from (config, seed), or read from Parquet (docs/model.md, The world).

A dataset is what one episode consumes: the tasks (`task_id, t_gen, ox, oy, dx, dy`) and the
robots' initial cells and SOC. Generation draws everything from one
`default_rng(SeedSequence(seed))` in a fixed order (t_gen, then origins and destinations,
then robot cells, then SOC), so the same inputs give the same dataset bit for bit. A Parquet
file holds the tasks table, with the robots and the generator metadata as JSON in the
schema metadata under the key `heural`, so one file is one self-contained episode input.
Arrival times are bounded by `t_gen_bound`, in generator configs and in files alike.
"""

from __future__ import annotations

import json
import operator
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from heural.files import atomic_write
from heural.errors import ConfigError
from heural.sim.world.layout import Layout
from heural.sim.world.settings import DatasetConfig, check_arrivals, t_gen_allowed, t_gen_bound

TASK_COLUMNS = ("task_id", "t_gen", "ox", "oy", "dx", "dy")
ROBOT_COLUMNS = ("robot", "x", "y", "soc")
METADATA_KEY = b"heural"


@dataclass(eq=False)
class Dataset:
    """One episode's input: `tasks` sorted by (t_gen, task_id), `robots` one row per robot j."""

    tasks: pd.DataFrame
    robots: pd.DataFrame
    meta: dict


def _seed_entropy(seed):
    """The seed as SeedSequence entropy and as JSON (an int, or a list of ints)."""
    try:
        entropy = operator.index(seed) if not isinstance(seed, list | tuple) else [operator.index(s) for s in seed]
    except TypeError:
        raise ConfigError(f"seed={seed!r}: must be a non-negative integer or a tuple of them") from None
    if isinstance(seed, bool) or min(np.atleast_1d(entropy), default=-1) < 0:
        raise ConfigError(f"seed={seed!r}: must be a non-negative integer or a tuple of them")
    return entropy


def _t_gen(kind: str, params: dict, n: int, rng: np.random.Generator) -> tuple[np.ndarray, dict]:
    """Arrival times in whole seconds, and the realised distribution-shift factors if any."""
    if kind == "uniform":
        return np.floor(rng.uniform(params["low"], params["high"], size=n)).astype(np.int64), {}
    mean, std, factors = params["mean"], params["std"], {}
    if kind == "gauss_moderate":
        shift = params["shift"]
        factors = {"mean_factor": float(rng.uniform(1 - shift, 1 + shift)), "std_factor": float(rng.uniform(1 - shift, 1 + shift))}
        mean, std = mean * factors["mean_factor"], std * factors["std_factor"]
    return np.maximum(np.rint(rng.normal(mean, std, size=n)), 0).astype(np.int64), factors


def draw_tasks(kind: str, params: dict, n: int, layout: Layout,
               rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray, dict]:
    """n tasks as a generated list draws them, in order of arrival: (t_gen, origin, destination,
    the realised shift factors), origins and destinations as free-cell indices.

    Arrival times follow generator `kind`; origins and destinations are uniform over the
    layout's station cells, redrawn where they coincide. `generate` and the rollout's la_only
    sampler (heural.policies.rollout) both draw through here.
    """
    t_gen, factors = _t_gen(kind, params, n, rng)
    origin = layout.origins[rng.integers(layout.origins.size, size=n)]
    destination = layout.destinations[rng.integers(layout.destinations.size, size=n)]
    clash = np.flatnonzero(origin == destination)
    while clash.size:
        origin[clash] = layout.origins[rng.integers(layout.origins.size, size=clash.size)]
        destination[clash] = layout.destinations[rng.integers(layout.destinations.size, size=clash.size)]
        clash = clash[origin[clash] == destination[clash]]
    order = np.argsort(t_gen, kind="stable")
    return t_gen[order], origin[order], destination[order], factors


def generate(cfg: DatasetConfig, n_tasks: int, layout: Layout, fleet: int, charging: bool, seed) -> Dataset:
    """Draw a dataset from a `dataset` option (heural.sim.world.settings), or load its `file` when it is set.

    Tasks come from `draw_tasks`; robots start on distinct free non-dock cells of the main
    component with SOC U[50, 100] % (0.1 steps) when charging, 100 % otherwise.
    """
    if isinstance(n_tasks, bool) or not isinstance(n_tasks, int) or n_tasks < 1:
        raise ConfigError(f"tasks={n_tasks!r}: the number of tasks must be an integer >= 1")
    check_arrivals(cfg, n_tasks)
    if cfg.file is not None:
        return _load_matching(cfg.file, layout, n_tasks, fleet, charging)
    name, kind, params = cfg.name, cfg.kind, cfg.params()
    starts = np.flatnonzero(layout.component)
    starts = starts[~np.isin(starts, layout.docks)]
    if isinstance(fleet, bool) or not isinstance(fleet, int) or not 1 <= fleet <= starts.size:
        raise ConfigError(f"fleet={fleet!r}: allowed 1..{starts.size} (the free non-dock cells of layout {layout.name})")
    entropy = _seed_entropy(seed)
    rng = np.random.default_rng(np.random.SeedSequence(entropy))

    t_gen, origin, destination, factors = draw_tasks(kind, params, n_tasks, layout, rng)
    oxy, dxy = layout.grid.xy[origin].astype(np.int64), layout.grid.xy[destination].astype(np.int64)
    tasks = pd.DataFrame({
        "task_id": np.arange(n_tasks, dtype=np.int64), "t_gen": t_gen,
        "ox": oxy[:, 0], "oy": oxy[:, 1], "dx": dxy[:, 0], "dy": dxy[:, 1],
    })

    robot_xy = layout.grid.xy[rng.choice(starts, size=fleet, replace=False)].astype(np.int64)
    soc = np.round(rng.uniform(50.0, 100.0, size=fleet), 1) if charging else np.full(fleet, 100.0)
    robots = pd.DataFrame({"robot": np.arange(fleet, dtype=np.int64), "x": robot_xy[:, 0], "y": robot_xy[:, 1], "soc": soc})

    meta = {"generator": name, "kind": kind, "params": params, **factors, "seed": entropy, "layout": layout.name, "charging": bool(charging)}
    ds = Dataset(tasks, robots, meta)
    validate(ds, layout, source=f"dataset generator {name}")
    return ds


def _load_matching(file: str, layout: Layout, n_tasks: int, fleet: int, charging: bool) -> Dataset:
    """Load `dataset.file`, refusing a file that disagrees with the run's tasks, fleet or charging."""
    ds = load_parquet(file, layout)
    if len(ds.tasks) != n_tasks:
        raise ConfigError(f"dataset {file}: holds {len(ds.tasks)} tasks but tasks={n_tasks}; set tasks={len(ds.tasks)}")
    if len(ds.robots) != fleet:
        raise ConfigError(f"dataset {file}: holds {len(ds.robots)} robots but fleet={fleet}; set fleet={len(ds.robots)}")
    if not charging and (ds.robots["soc"] != 100.0).any():
        raise ConfigError(f"dataset {file}: robots start below 100 % SOC but charging=false; use charging=true or a non-charging file")
    return ds


def save_parquet(ds: Dataset, path) -> None:
    """Write the tasks table with robots and meta in the schema metadata, atomically."""
    path = Path(path)
    table = pa.Table.from_pandas(ds.tasks, preserve_index=False)
    extra = {"robots": {column: ds.robots[column].tolist() for column in ROBOT_COLUMNS}, "meta": ds.meta}
    table = table.replace_schema_metadata({**(table.schema.metadata or {}), METADATA_KEY: json.dumps(extra).encode()})
    atomic_write(path, lambda tmp: pq.write_table(table, tmp))


def _column(values, column: str, source: str, kinds: str) -> np.ndarray:
    """A column as int64 (kinds 'iu') or float64 (kinds 'iuf'); anything else is a ConfigError."""
    array = np.asarray(values)
    if array.dtype.kind not in kinds or (array.dtype.kind == "f" and not np.isfinite(array).all()):
        wanted = "integers" if kinds == "iu" else "finite numbers"
        raise ConfigError(f"{source}: column {column} must hold {wanted}, found {array.dtype}")
    return array.astype(np.int64 if kinds == "iu" else np.float64)


def load_parquet(path, layout: Layout) -> Dataset:
    """Read a dataset written by `save_parquet` and check it against `layout`."""
    path = Path(path)
    source = f"dataset {path}"
    if not path.is_file():
        raise ConfigError(f"{source}: file not found")
    try:
        table = pq.read_table(path)
    except (pa.ArrowException, OSError) as err:
        raise ConfigError(f"{source}: not a readable Parquet file ({str(err).splitlines()[0]})") from None
    missing = [column for column in TASK_COLUMNS if column not in table.column_names]
    if missing:
        raise ConfigError(f"{source}: missing task columns {', '.join(missing)}; required {', '.join(TASK_COLUMNS)}")
    if METADATA_KEY not in (table.schema.metadata or {}):
        raise ConfigError(f"{source}: no 'heural' schema metadata (robots, meta); write datasets with heural.sim.world.datasets.save_parquet")
    try:
        extra = json.loads(table.schema.metadata[METADATA_KEY])
        robots, meta = extra["robots"], extra["meta"]
        missing = [column for column in ROBOT_COLUMNS if column not in robots]
        if len({len(robots[column]) for column in ROBOT_COLUMNS if column in robots}) > 1:
            raise ValueError("robot columns differ in length")
    except (ValueError, KeyError, TypeError):
        raise ConfigError(f"{source}: the 'heural' schema metadata is not JSON with 'robots' (equal-length columns) and 'meta'") from None
    if missing:
        raise ConfigError(f"{source}: missing robot columns {', '.join(missing)}; required {', '.join(ROBOT_COLUMNS)}")
    if table.num_rows and any(table.column(column).null_count for column in TASK_COLUMNS):
        raise ConfigError(f"{source}: task columns contain empty (null) values")

    tasks = pd.DataFrame({column: _column(table.column(column).to_numpy(), column, source, "iu") for column in TASK_COLUMNS})
    robots = pd.DataFrame({
        column: _column(robots[column], column, source, "iuf" if column == "soc" else "iu") for column in ROBOT_COLUMNS
    })
    ds = Dataset(tasks, robots, meta)
    validate(ds, layout, source=source)
    return ds


def _cells(layout: Layout, x: np.ndarray, y: np.ndarray, label, source: str) -> np.ndarray:
    """Free-cell indices of (x, y); the first cell outside the map, blocked or cut off is a ConfigError."""
    grid = layout.grid
    inside = (x >= 0) & (x < grid.width) & (y >= 0) & (y < grid.height)
    if not inside.all():
        k = int(np.argmin(inside))
        raise ConfigError(f"{source}: {label(k)} ({x[k]}, {y[k]}) is outside the {grid.width} x {grid.height} map")
    cells = grid.cell_of[y, x]
    bad = cells < 0
    if bad.any():
        k = int(np.argmax(bad))
        raise ConfigError(f"{source}: {label(k)} ({x[k]}, {y[k]}) is a blocked cell of layout {layout.name}")
    bad = ~layout.component[cells]
    if bad.any():
        k = int(np.argmax(bad))
        raise ConfigError(f"{source}: {label(k)} ({x[k]}, {y[k]}) is cut off from the main free region of layout {layout.name}")
    return cells


def _in_stations(cells: np.ndarray, stations: np.ndarray, label, x, y, source: str, layout: Layout) -> None:
    bad = ~np.isin(cells, stations)
    if layout.has_stations and bad.any():
        k = int(np.argmax(bad))
        raise ConfigError(f"{source}: {label(k)} ({x[k]}, {y[k]}) is not one of layout {layout.name}'s station cells")


def validate(ds: Dataset, layout: Layout, *, source: str) -> None:
    """Check a dataset against a layout; the first problem found is a one-line ConfigError."""
    tasks, robots = ds.tasks, ds.robots
    for frame, columns, what in ((tasks, TASK_COLUMNS, "task"), (robots, ROBOT_COLUMNS, "robot")):
        missing = [column for column in columns if column not in frame.columns]
        if missing:
            raise ConfigError(f"{source}: missing {what} columns {', '.join(missing)}; required {', '.join(columns)}")
        for column in columns:
            wanted = np.float64 if column == "soc" else np.int64
            if frame[column].dtype != wanted:
                raise ConfigError(f"{source}: column {column} has dtype {frame[column].dtype}, required {np.dtype(wanted)}")
    n, m = len(tasks), len(robots)
    if n < 1 or m < 1:
        raise ConfigError(f"{source}: holds {n} tasks and {m} robots; at least 1 of each is required")

    task_id, t_gen = tasks["task_id"].to_numpy(), tasks["t_gen"].to_numpy()
    if not np.array_equal(task_id, np.arange(n)):
        raise ConfigError(f"{source}: task_id must be 0..{n - 1} in row order")
    if t_gen.min() < 0 or (np.diff(t_gen) < 0).any():
        raise ConfigError(f"{source}: t_gen must be >= 0 and sorted ascending (rows ordered by t_gen, then task_id)")
    if t_gen[-1] > t_gen_bound(n):
        raise ConfigError(f"{source}: task {task_id[-1]} arrives at t_gen={t_gen[-1]} s; {t_gen_allowed(n)}")
    ox, oy, dx, dy = (tasks[column].to_numpy() for column in ("ox", "oy", "dx", "dy"))
    origin = _cells(layout, ox, oy, lambda k: f"task {task_id[k]} origin", source)
    destination = _cells(layout, dx, dy, lambda k: f"task {task_id[k]} destination", source)
    same = origin == destination
    if same.any():
        k = int(np.argmax(same))
        raise ConfigError(f"{source}: task {task_id[k]} has origin == destination ({ox[k]}, {oy[k]}); they must differ")
    _in_stations(origin, layout.origins, lambda k: f"task {task_id[k]} origin", ox, oy, source, layout)
    _in_stations(destination, layout.destinations, lambda k: f"task {task_id[k]} destination", dx, dy, source, layout)

    if not np.array_equal(robots["robot"].to_numpy(), np.arange(m)):
        raise ConfigError(f"{source}: robot must be 0..{m - 1} in row order")
    x, y, soc = robots["x"].to_numpy(), robots["y"].to_numpy(), robots["soc"].to_numpy()
    cells = _cells(layout, x, y, lambda j: f"robot {j} start", source)
    on_dock = np.isin(cells, layout.docks)
    if on_dock.any():
        j = int(np.argmax(on_dock))
        raise ConfigError(f"{source}: robot {j} starts on dock ({x[j]}, {y[j]}); robots start on free non-dock cells")
    _, first, counts = np.unique(cells, return_index=True, return_counts=True)
    if (counts > 1).any():
        j = int(first[np.argmax(counts > 1)])
        raise ConfigError(f"{source}: robot start ({x[j]}, {y[j]}) is shared by several robots; start cells must be distinct")
    bad = ~((soc >= 0) & (soc <= 100))
    if bad.any():
        j = int(np.argmax(bad))
        raise ConfigError(f"{source}: robot {j} soc {soc[j]} is outside [0, 100] %")
