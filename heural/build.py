"""A run's config turned into what the run works with: `build(cfg)` is the one step from the composed
config to typed objects.

`build` checks the config once (heural.config.checked), loads the layout, checks what depends
on the floor (the fleet, the battery's reach) and the task count (the arrivals' bound), and
builds the simulator's `Setup`. Everything below the run takes the `Run` it returns, or its
parts, and never the composed config.
"""

import zlib
from dataclasses import dataclass

import numpy as np
from omegaconf import DictConfig, OmegaConf

from heural.config import checked, plain
from heural.errors import ConfigError
from heural.schema import VALIDATION_STREAM, RunConfig
from heural.sim.rules.battery import Battery
from heural.sim.world.datasets import generate
from heural.sim.world.distances import UNREACHABLE, DistanceTable
from heural.sim.world.layout import Layout, load_layout
from heural.sim.rules.params import SimParams
from heural.sim.world.settings import check_arrivals
from heural.sim.setup import Setup



@dataclass(frozen=True, eq=False)
class Run:
    """One run, built: its checked config, its simulator setup, and the composed config as plain
    containers (`composed`), which recordings and checkpoints keep so that a run can be read back,
    and a resume compared, without the schema."""

    config: RunConfig
    setup: Setup
    composed: dict


def build(cfg: DictConfig) -> Run:
    """Check the run's config and build the layout, its distances and the episode rules."""
    config = checked(cfg)
    layout = load_layout(config.layout, config.fleet)
    starts = int(np.count_nonzero(layout.component)) - len(layout.docks)
    if config.fleet > starts:
        raise ConfigError(f"fleet={config.fleet}: layout {layout.name} has only {starts} free non-dock cells; "
                          f"allowed 1..{starts}")
    check_arrivals(config.dataset, config.tasks)
    params = SimParams(
        la=config.la, charging=config.charging,
        outstanding_per_robot=config.sim.outstanding_per_robot, service_steps=config.sim.service_steps,
        reward=config.reward, battery=config.battery, planner=config.planner,
    )
    distances = DistanceTable(layout.grid)
    if config.charging:
        check_threshold_reaches_docks(layout, distances, config.battery)
        check_battery_covers_trips(layout, distances, config.battery)
    # A config composed with Hydra's own node (heural.cli's) keeps the run's keys only: the rest
    # resolves only inside a running Hydra.
    composed = plain(OmegaConf.masked_copy(cfg, [key for key in cfg if key != "hydra"]))
    return Run(config, Setup(layout, distances, params, config.fleet, config.tasks), composed)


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

    A fully charged robot starts any task (heural.sim.episode.loop, the next job); the trip to the origin and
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


def list_seed(stream: int, dataset: str, i: int) -> tuple[int, int, int]:
    """The seed of list i of a fixed set (test: stream eval.test_seed; validation: VALIDATION_STREAM) drawn from `dataset`.

    No training list shares it. DAgger's are (TRAINING_STREAM, seed, episode), and eval.test_seed
    may be neither that first word nor VALIDATION_STREAM (EvalConfig). PPO's env draws each list
    from one integer below 2^63 - 1, which SeedSequence reads as two 32-bit words (lo, hi), hi < 2^31;
    that equals a three-word seed only when its last word is 0 and its middle one is hi, so only
    list 0 of a dataset whose crc32 is below 2^31 could coincide, with chance 2^-63 an episode. The
    shipped datasets' crc32 (gauss, uniform, gauss_moderate) are all above 2^31: none can.
    """
    return (stream, zlib.crc32(dataset.encode()), i)


def validation_lists(run: Run) -> list:
    """The fixed validation task lists, drawn from the training distribution."""
    config, setup = run.config, run.setup
    return [generate(config.dataset, setup.n_tasks, setup.layout, setup.fleet, config.charging,
                     list_seed(VALIDATION_STREAM, config.dataset.name, i))
            for i in range(config.trainer.validation_lists)]
