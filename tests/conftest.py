"""Fixtures shared by the suite: small run configs through Hydra's compose API, and the tiny floor.

`compose_cfg(*overrides)` builds the config `python -m heural.run` would, on top of a small
default (fifo, 40 tasks, 4 robots, one list per test set of the development stream, no
baselines), so tests can call the plain `run(cfg, out_dir)`. The suite never evaluates on the
sealed test stream: SMALL names the development stream, and HEURAL_DEVELOPMENT_ONLY=1, set here
for this process and every command it starts, refuses the sealed one to any run that forgets to
(heural.evaluate). `tiny_warehouse(params, tasks, robots)` is the open 8 x 5 floor
the simulator and policy tests work their figures out on by hand; `warehouse_on` builds
such a warehouse on any layout.
"""

import logging
import os

import numpy as np
import pandas as pd
import pytest
from hydra import compose, initialize_config_dir

from heural.config import CONF_DIR
from heural.evaluate import DEVELOPMENT_ONLY
from heural.schema import DEVELOPMENT_STREAM
from heural.sim.world.datasets import Dataset
from heural.sim.world.distances import DistanceTable
from heural.sim.world.grid import Grid
from heural.sim.world.layout import Layout
from heural.sim.rules.params import SimParams
from heural.record import Recorder
from heural.sim.setup import Setup
from heural.sim.episode.warehouse import Warehouse

# A run small enough for a test: the overrides come first, so a test's own win. The policy is
# fifo, not the default ppo, which would train 300 episodes: a test that trains says policy=ppo.
SMALL = ("tasks=40", "fleet=4", "eval.lists=1", "eval.baselines=[]", "eval.record=1", "policy=fifo",
         f"eval.test_seed={DEVELOPMENT_STREAM}")
# For this process and every command a test starts: a run on the sealed stream is refused (exit 2).
os.environ[DEVELOPMENT_ONLY] = "1"


@pytest.fixture(autouse=True)
def root_logging_restored():
    """Hydra's job logging, set up by a test that runs heural.run's main, hands the root logger a
    handler on that test's captured stderr; it is taken off again, so that no later test logs
    into a closed stream."""
    root = logging.getLogger()
    handlers, level = list(root.handlers), root.level
    yield
    for handler in [h for h in root.handlers if h not in handlers]:
        root.removeHandler(handler)
    root.setLevel(level)


@pytest.fixture
def compose_cfg():
    """compose_cfg(*overrides) -> the composed DictConfig, SMALL defaults plus `overrides`."""

    def compose_cfg(*overrides: str):
        with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
            return compose("config", overrides=[*SMALL, *overrides], return_hydra_config=False)

    return compose_cfg


def warehouse_on(layout: Layout, distances: DistanceTable, params: SimParams, tasks, robots, log=None) -> Warehouse:
    """A reset Warehouse on `layout`: tasks (t_gen, ox, oy, dx, dy), ids in list order; robots (x, y)
    or (x, y, soc), SOC 100 % when left out; `log` the recorder's writer, if any."""
    task_frame = pd.DataFrame(tasks, columns=["t_gen", "ox", "oy", "dx", "dy"], dtype=np.int64)
    task_frame.insert(0, "task_id", np.arange(len(tasks), dtype=np.int64))
    robot_frame = pd.DataFrame({
        "robot": np.arange(len(robots), dtype=np.int64),
        "x": np.array([r[0] for r in robots], dtype=np.int64),
        "y": np.array([r[1] for r in robots], dtype=np.int64),
        "soc": np.array([r[2] if len(r) > 2 else 100.0 for r in robots], dtype=np.float64),
    })
    wh = Warehouse(Setup(layout, distances, params, len(robots), len(tasks)))
    wh.reset(Dataset(task_frame, robot_frame, {}), None if log is None else Recorder(log))
    return wh


@pytest.fixture
def tiny_warehouse():
    """make(params, tasks, robots, log=None) -> a reset Warehouse on the open 8 x 5 floor (`warehouse_on`).

    x 0..7, y 0..4, no obstacles (d is the Manhattan distance), one dock at (0, 4), every
    other cell a station.
    """
    grid = Grid.from_passable(np.ones((5, 8), bool))
    free = np.arange(grid.n_free, dtype=np.int32)
    dock = grid.index(0, 4)
    layout = Layout("tiny", grid, np.array([dock], dtype=np.int32), free[free != dock], free[free != dock], False,
                    np.ones(grid.n_free, bool))
    distances = DistanceTable(grid)

    def make(params: SimParams, tasks, robots, log=None) -> Warehouse:
        return warehouse_on(layout, distances, params, tasks, robots, log)

    return make
