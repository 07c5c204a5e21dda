"""The one place a run's config is checked and turned into the objects the simulator needs.

Every value a user can set is checked here: its key and type by the schema (heural.schema)
as the config is composed, its range by the schema's dataclasses (`checked`), what depends
on the floor (the fleet, the battery's reach) by `build`, and layouts and datasets by their
own loaders, which `build` calls. A bad value stops the run with one line naming the key
and the allowed range before anything is computed.
"""

import dataclasses
import zlib
from importlib import resources
from pathlib import Path

import numpy as np
from omegaconf import DictConfig, OmegaConf, open_dict
from omegaconf.errors import MissingMandatoryValue, OmegaConfBaseException

from heural.checks import boolean
from heural.checks import integer as _int
from heural.compose import CONF_PACKAGE, composition_error, load_group, unknown_key
from heural.errors import ConfigError
from heural.schema import RUN_SCHEMA, RunConfig
from heural.sim.battery import Battery
from heural.sim.datasets import generate
from heural.sim.datasets import read_config as read_dataset_config
from heural.sim.distances import UNREACHABLE, DistanceTable
from heural.sim.layout import Layout, load_layout
from heural.sim.params import SimParams
from heural.sim.setup import Setup

# The packaged configs' folder on disk, for Hydra's compose API (initialize_config_dir) in the tests and the bench.
CONF_DIR = Path(str(resources.files(CONF_PACKAGE)))
# First entropy word of the validation lists' seeds; the test lists' is eval.test_seed (7357).
VALIDATION_STREAM = 2


def plain(cfg) -> dict:
    """A config node as plain Python containers (a missing mandatory value is a ConfigError)."""
    if isinstance(cfg, DictConfig):
        try:
            return OmegaConf.to_container(cfg, resolve=True, throw_on_missing=True)
        except MissingMandatoryValue as err:
            raise ConfigError(f"{err.full_key} is required: set {err.full_key}=VALUE on the command line") from None
        except OmegaConfBaseException as err:
            raise ConfigError(f"config: {str(err).splitlines()[0]}") from None
    return dict(cfg)


# The keys of each planner's config (conf/planner/).
PLANNER_KEYS = {
    "astar": {"name", "ring", "slack", "max_expansions", "clear_steps", "max_backoff", "stuck_bound"},
    "pibt": {"name", "swap", "seed", "stuck_bound"},
}


def planner_from(cfg: dict) -> dict:
    """The `planner` group as SimParams fields, every value in range."""
    name = cfg.get("name")
    if name not in PLANNER_KEYS:
        raise ConfigError(f"planner.name={name!r}: allowed {', '.join(PLANNER_KEYS)}")
    known = PLANNER_KEYS[name]
    if set(cfg) != known:
        raise ConfigError(f"planner {name}: keys {sorted(set(cfg) ^ known)} unknown or missing; allowed {sorted(known)}")
    stuck_bound = _int(cfg["stuck_bound"], "planner.stuck_bound", 1)
    if name == "pibt":
        return dict(planner=name, stuck_bound=stuck_bound, swap=boolean(cfg["swap"], "planner.swap"),
                    tie_seed=_int(cfg["seed"], "planner.seed", 0, (1 << 63) - 1))
    ring = _int(cfg["ring"], "planner.ring", 64, 1 << 16)
    if ring & (ring - 1):
        raise ConfigError(f"planner.ring={ring}: allowed a power of two in 64..65536")
    return dict(planner=name, stuck_bound=stuck_bound, ring=ring,
                slack=_int(cfg["slack"], "planner.slack", 1, ring // 2),
                max_expansions=_int(cfg["max_expansions"], "planner.max_expansions", 100),
                clear_steps=_int(cfg["clear_steps"], "planner.clear_steps", 1),
                max_backoff=_int(cfg["max_backoff"], "planner.max_backoff", 1))


def check_threshold_reaches_docks(layout: Layout, distances: DistanceTable, battery: Battery) -> None:
    """Refuse a threshold that does not cover the trip from the farthest free cell to its nearest dock."""
    cells = np.flatnonzero(layout.component)
    nearest = np.min(np.stack([distances.row(int(k))[cells] for k in layout.docks]), axis=0)
    if (nearest == UNREACHABLE).any():
        x, y = layout.grid.xy[cells[np.argmax(nearest)]]
        raise ConfigError(f"layout {layout.name}: no dock is reachable from ({x}, {y})")
    worst = int(np.argmax(nearest))
    need = int(nearest[worst]) * battery.discharge_per_move
    if need > battery.threshold:
        x, y = layout.grid.xy[cells[worst]]
        raise ConfigError(f"battery.threshold={battery.threshold:g} cannot reach a dock: ({x}, {y}) is {nearest[worst]} "
                          f"moves = {need:g} % from its nearest dock on layout {layout.name}; allowed >= {need:g}")


def check_battery_covers_trips(layout: Layout, distances: DistanceTable, battery: Battery) -> None:
    """Refuse a battery whose full charge may not cover a task and the way to a dock after it.

    A fully charged robot starts any task (Warehouse._next_job); the trip to the origin and
    on to the destination is at most twice the map's diameter, and the way to the nearest
    dock after it at most the largest such distance, so that much must fit in charge_to.
    """
    cells = np.flatnonzero(layout.component)
    nearest = np.min(np.stack([distances.row(int(k))[cells] for k in layout.docks]), axis=0)
    diameter = distances.diameter(cells)
    need = (2 * diameter + int(nearest.max())) * battery.discharge_per_move
    if need > battery.charge_to:
        raise ConfigError(f"battery.discharge_per_move={battery.discharge_per_move:g}: a task on layout {layout.name} "
                          f"may take {2 * diameter} moves plus {int(nearest.max())} to a dock = {need:g} % SOC, "
                          f"more than charge_to={battery.charge_to:g}; allowed <= "
                          f"{battery.charge_to / (2 * diameter + int(nearest.max())):.4g}")


def checked(cfg: DictConfig) -> RunConfig:
    """The composed config as its schema's objects (heural.schema), every range and cross-field check run.

    OmegaConf checked the keys and types while the config was composed; building the
    dataclasses runs their `__post_init__` checks. Nodes without a dataclass (dataset, layout,
    planner, a rule's policy) come back as dicts, for their own loaders to check.
    """
    node = cfg.copy()
    if "hydra" in node:
        with open_dict(node):
            del node["hydra"]
    _check_keys(node)
    try:
        run = OmegaConf.to_object(node)
    except MissingMandatoryValue as err:
        raise ConfigError(f"{err.full_key} is required: set {err.full_key}=VALUE on the command line") from None
    except OmegaConfBaseException as err:
        raise composition_error(err) from None
    if not isinstance(run, RunConfig):
        raise ConfigError(f"the config does not extend heural's schema: its defaults list must start with {RUN_SCHEMA}")
    for name in run.eval.baselines:
        load_group("policy", name)
    return run


def _check_keys(node: DictConfig, prefix: str = "") -> None:
    """Every node of a dataclass has exactly its fields: `+key=...` may not add one, nor `~key` take one away."""
    kind = OmegaConf.get_type(node)
    if dataclasses.is_dataclass(kind):
        names = [f.name for f in dataclasses.fields(kind)]
        extra = next((key for key in node if key not in names), None)
        if extra is not None:
            raise unknown_key(f"{prefix}{extra}", kind)
        gone = next((name for name in names if name not in node), None)
        if gone is not None:
            raise ConfigError(f"{prefix}{gone} was deleted; the run needs every key of its schema: set "
                              f"{prefix}{gone}=VALUE instead")
    for key in node:
        if not OmegaConf.is_missing(node, key) and isinstance(node[key], DictConfig):
            _check_keys(node[key], f"{prefix}{key}.")


def build(cfg) -> Setup:
    """Check the run's config and build the layout, its distances and the episode rules."""
    run = checked(cfg)
    layout = load_layout(plain(cfg.layout))
    starts = int(np.count_nonzero(layout.component)) - len(layout.docks)
    if run.fleet > starts:
        raise ConfigError(f"fleet={run.fleet}: layout {layout.name} has only {starts} free non-dock cells; "
                          f"allowed 1..{starts}")
    read_dataset_config(plain(cfg.dataset), run.tasks)
    params = SimParams(
        la=run.la, charging=run.charging,
        outstanding_per_robot=run.sim.outstanding_per_robot, service_steps=run.sim.service_steps,
        reward=run.reward, battery=run.battery, **planner_from(plain(cfg.planner)),
    )
    distances = DistanceTable(layout.grid)
    if run.charging:
        check_threshold_reaches_docks(layout, distances, run.battery)
        check_battery_covers_trips(layout, distances, run.battery)
    return Setup(layout, distances, params, run.fleet, run.tasks)


def list_seed(stream: int, dataset: str, i: int) -> tuple[int, int, int]:
    """The seed of list i of a fixed set (test: stream eval.test_seed; validation: VALIDATION_STREAM) drawn from `dataset`."""
    return (stream, zlib.crc32(dataset.encode()), i)


def validation_lists(cfg, setup: Setup) -> list:
    """The fixed validation task lists, drawn from the training distribution."""
    dataset = plain(cfg.dataset)
    return [generate(dataset, setup.n_tasks, setup.layout, setup.fleet, bool(cfg.charging),
                     list_seed(VALIDATION_STREAM, dataset["name"], i))
            for i in range(cfg.trainer.validation_lists)]
