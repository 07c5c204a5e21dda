"""The `dataset` and `layout` groups' options as dataclasses, each key's one default and its range.

A dataset option is one of three kinds, each with a dataclass of its own (its generator's
parameters differ); a layout option is a `LayoutConfig`. Hydra's ConfigStore holds them
(heural.schema): an option file extends its kind's schema, so a key it does not give takes the
dataclass's default and a key it should not have is refused as the config is composed. What
depends on the map (cells, docks) is checked when the layout is loaded (heural.sim.world.layout), what
depends on the run's task count when the lists are drawn (`check_arrivals`). A plain module: the
config check imports it before anything heavy is loaded.
"""

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from heural.errors import ConfigError

# The latest arrival a list of n tasks may have: T_GEN_BASE + T_GEN_PER_TASK x n seconds, at most T_GEN_MAX.
T_GEN_BASE, T_GEN_PER_TASK, T_GEN_MAX = 3600, 60, 1 << 24
# A generator's latest arrival is taken this many standard deviations above its mean (gauss is unbounded).
T_GEN_SIGMAS = 6
# What a fork of an episode knows of the tasks to come (heural.sim.episode.warehouse.Warehouse.fork).
INFORMATION = ("full", "arrived", "la_only")
# How observation rows beyond the fleet are shown (heural.sim.env.observation).
ABSENT_MODES = ("mask", "wait")


def t_gen_bound(n_tasks: int) -> int:
    """The latest arrival time allowed in a list of `n_tasks` tasks: 3,600 + 60 x n_tasks s, at most 2^24 s.

    The bound keeps an episode's length in proportion to its work. The recorder writes
    every simulated step, idle or not, so a list whose last task arrives at 2^40 s would
    record forever. The shipped generators draw arrivals around 600 s (gauss N(600, 50);
    gauss_moderate's mean at most 780 s) or in [0, 1200) s (uniform), whatever the task
    count, well inside the hour. The 60 s a task lets a user's own list spread wider, at one
    task a minute on average (25 x sparser than the paper's 505 tasks in 1,200 s): 10,000
    tasks over a week. The cap, 2^24 s (194 days), keeps simulated time 128 x inside the
    int32 steps of the reservation table, with room for the deliveries after the last arrival.
    """
    return min(T_GEN_BASE + T_GEN_PER_TASK * n_tasks, T_GEN_MAX)


def t_gen_allowed(n_tasks: int) -> str:
    return (f"allowed <= {t_gen_bound(n_tasks)} s for {n_tasks} tasks "
            f"({T_GEN_BASE} + {T_GEN_PER_TASK} s a task, at most 2^{T_GEN_MAX.bit_length() - 1})")


def _parameter(dataset, key: str, ok, allowed: str) -> None:
    value = getattr(dataset, key)
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value) or not ok(value):
        raise ConfigError(f"dataset {dataset.name}: dataset.{key}={value!r} is out of range; allowed a number {allowed}")


def _check_common(dataset, kind: str) -> None:
    if dataset.kind != kind:
        raise ConfigError(f"dataset {dataset.name}: dataset.kind={dataset.kind!r} is unknown; allowed {kind} for this "
                          f"option (another generator is another option: {', '.join(DATASETS)})")
    if dataset.file is not None and not isinstance(dataset.file, str):
        raise ConfigError(f"dataset {dataset.name}: dataset.file must be a Parquet path or null, got {dataset.file!r}")


@dataclass(kw_only=True)
class GaussDataset:
    """Gaussian arrivals: t_gen ~ N(mean, std), rounded to whole seconds, clipped at 0."""

    # Dataset name, used in run, episode and test-set file names.
    name: str
    # Generator: gauss | uniform | gauss_moderate, each an option schema of its own.
    kind: str = "gauss"
    # Mean arrival time t_gen in seconds.
    mean: int | float
    # Standard deviation of t_gen in seconds.
    std: int | float
    # Parquet task list to load instead of generating (written by heural.sim.world.datasets.save_parquet); null generates from the seed.
    file: str | None = None

    def __post_init__(self):
        _check_common(self, "gauss")
        _parameter(self, "mean", lambda v: v >= 0, ">= 0")
        _parameter(self, "std", lambda v: v > 0, "> 0")

    def params(self) -> dict:
        """The generator's parameters, as a generated list's metadata names them."""
        return {"mean": self.mean, "std": self.std}

    def latest(self) -> tuple[str, float]:
        """The latest arrival it draws, in words and in seconds: mean + T_GEN_SIGMAS std."""
        return f"dataset.mean + {T_GEN_SIGMAS} x dataset.std", self.mean + T_GEN_SIGMAS * self.std


@dataclass(kw_only=True)
class UniformDataset:
    """Uniform arrivals: t_gen ~ U[low, high), floored to whole seconds."""

    # Dataset name, used in run, episode and test-set file names.
    name: str
    # Generator: gauss | uniform | gauss_moderate, each an option schema of its own.
    kind: str = "uniform"
    # Earliest arrival time t_gen in seconds (inclusive).
    low: int | float
    # Latest arrival time t_gen in seconds (exclusive).
    high: int | float
    # Parquet task list to load instead of generating (written by heural.sim.world.datasets.save_parquet); null generates from the seed.
    file: str | None = None

    def __post_init__(self):
        _check_common(self, "uniform")
        _parameter(self, "low", lambda v: v >= 0, ">= 0")
        _parameter(self, "high", lambda v: v > 0, "> low")
        if self.high <= self.low:
            raise ConfigError(f"dataset {self.name}: dataset.high={self.high} must be > dataset.low={self.low}")

    def params(self) -> dict:
        return {"low": self.low, "high": self.high}

    def latest(self) -> tuple[str, float]:
        return "dataset.high", self.high


@dataclass(kw_only=True)
class GaussModerateDataset:
    """Gaussian arrivals under a moderate distribution shift: the mean and the std are each scaled by their
    own factor drawn from U[1 - shift, 1 + shift], then drawn as gauss."""

    # Dataset name, used in run, episode and test-set file names.
    name: str
    # Generator: gauss | uniform | gauss_moderate, each an option schema of its own.
    kind: str = "gauss_moderate"
    # Mean arrival time t_gen in seconds before scaling.
    mean: int | float
    # Standard deviation of t_gen in seconds before scaling.
    std: int | float
    # Half-width of the scale factors' range: factors ~ U[1 - shift, 1 + shift], allowed [0, 1).
    shift: int | float
    # Parquet task list to load instead of generating (written by heural.sim.world.datasets.save_parquet); null generates from the seed.
    file: str | None = None

    def __post_init__(self):
        _check_common(self, "gauss_moderate")
        _parameter(self, "mean", lambda v: v >= 0, ">= 0")
        _parameter(self, "std", lambda v: v > 0, "> 0")
        _parameter(self, "shift", lambda v: 0 <= v < 1, "in [0, 1)")

    def params(self) -> dict:
        return {"mean": self.mean, "std": self.std, "shift": self.shift}

    def latest(self) -> tuple[str, float]:
        return (f"(1 + dataset.shift) x (dataset.mean + {T_GEN_SIGMAS} x dataset.std)",
                (self.mean + T_GEN_SIGMAS * self.std) * (1 + self.shift))


DatasetConfig = GaussDataset | UniformDataset | GaussModerateDataset
# The dataset kinds by name: the schema of each (heural.schema registers them).
DATASETS = {"gauss": GaussDataset, "uniform": UniformDataset, "gauss_moderate": GaussModerateDataset}


def check_arrivals(dataset: DatasetConfig, n_tasks: int) -> None:
    """Refuse a generator whose latest arrival passes `t_gen_bound(n_tasks)` (a file is checked as it is read)."""
    what, latest = dataset.latest()
    if dataset.file is None and latest > t_gen_bound(n_tasks):
        raise ConfigError(f"dataset {dataset.name}: arrivals up to {what} = {latest:g} s; {t_gen_allowed(n_tasks)}")


def dataset_from(cfg: Mapping) -> DatasetConfig:
    """A `dataset` option given as a plain mapping (a file of a user's own that names no schema, an older
    run's config) as the dataclass of its kind, every key checked."""
    name = cfg.get("name", "?")
    kind = cfg.get("kind")
    if kind not in DATASETS:
        raise ConfigError(f"dataset {name}: dataset.kind={kind!r} is unknown; allowed {', '.join(DATASETS)}")
    return from_mapping(DATASETS[kind], cfg, f"dataset {name}", f"kind {kind} takes")


def from_mapping(kind: type, cfg: Mapping, where: str, takes: str):
    """`kind` built from a mapping: an unknown or missing key is one line naming them all."""
    fields = dataclasses.fields(kind)
    allowed = {f.name for f in fields}
    required = {f.name for f in fields if f.default is dataclasses.MISSING}
    unknown, missing = sorted(set(cfg) - allowed), sorted(required - set(cfg))
    if unknown or missing:
        raise ConfigError(f"{where}: unknown keys {unknown}, missing keys {missing}; {takes} {', '.join(sorted(allowed))}")
    return kind(**cfg)


# The Moving AI maps shipped with heural.
MAPS_DIR = Path(__file__).parents[2] / "maps"


def resolve_map(value, where: str) -> Path:
    """A layout's map file: a name in heural/maps/, else a path relative to the current folder. Checked as the
    option is made, so that a missing map is answered before the simulator is loaded."""
    if not isinstance(value, str) or not value or value == "???":
        raise ConfigError(f"{where}: set layout.map=PATH to a .map file (a name in heural/maps/ or a path), got {value!r}")
    shipped = MAPS_DIR / value
    if shipped.is_file():
        return shipped
    if Path(value).is_file():
        return Path(value)
    raise ConfigError(f"{where}: map {value!r} is neither in {MAPS_DIR} nor a file relative to {Path.cwd()}")


@dataclass
class LayoutConfig:
    """A `layout` option: a Moving AI map, its charging docks and its task stations (heural.sim.world.layout)."""

    # Layout name, used in run and dataset metadata.
    name: str
    # Moving AI .map file: a name in heural/maps/, else a path relative to the current directory.
    map: str
    # Charging docks: a list of [x, y] (x the column, y the row, origin top-left), or `auto`, which
    # spreads n_docks by farthest-point placement on open floor.
    docks: Any
    # Number of docks: with docks `auto`, it or robots_per_dock; with a list, null or the list's length.
    n_docks: int | None = None
    # With docks `auto`: one dock per this many robots of the run's fleet (rounded up), instead of a
    # fixed n_docks, so that the chargers grow with the fleet (docs/model.md, The battery and the docks).
    robots_per_dock: int | None = None
    # Task origins as [x, y]; null: any free non-dock cell of the main connected region.
    origins: Any = None
    # Task destinations as [x, y]; null: any free non-dock cell of the main connected region.
    destinations: Any = None

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name:
            raise ConfigError(f"layout: layout.name must be a non-empty string, got {self.name!r}")
        for key in ("n_docks", "robots_per_dock"):
            value = getattr(self, key)
            if value is not None and (not isinstance(value, int) or isinstance(value, bool) or value < 1):
                raise ConfigError(f"layout {self.name}: layout.{key} must be an integer >= 1 or null, got {value!r}")
        if self.docks == "auto" and (self.n_docks is None) == (self.robots_per_dock is None):
            raise ConfigError(f"layout {self.name}: docks: auto takes layout.n_docks or layout.robots_per_dock, "
                              f"not {'both' if self.n_docks is not None else 'neither'} (set the other to null)")
        if self.docks != "auto" and self.robots_per_dock is not None:
            raise ConfigError(f"layout {self.name}: layout.robots_per_dock={self.robots_per_dock} places docks, "
                              "so it needs docks: auto, not a list of docks")
        resolve_map(self.map, f"layout {self.name}")


def layout_from(cfg: Mapping) -> LayoutConfig:
    """A `layout` option given as a plain mapping (a test's, a benchmark's) as a LayoutConfig, every key checked."""
    return from_mapping(LayoutConfig, cfg, f"layout {cfg.get('name', '?')}", "allowed keys")
