"""select_robot's estimates equal their formula (docs/model.md, select_robot) to the bit, pair by pair:
on random robots, tasks and dock bookings, with the whole distance table and with rows computed on
demand, and at every decision of real episodes with charging on and off.

`formula` is the rule written out one (task, robot) pair at a time with the Python side of the
battery rule and d(a, b) looked up one by one, so the compiled kernel is checked against
something that shares none of its loops, its lazily booked docks or its row lookups.
"""

import numpy as np
import pytest
from hydra import compose, initialize_config_dir

from heural.build import build, list_seed
from heural.config import CONF_DIR, load_option
from heural.policies import make_policy
from heural.sim.rules.battery import Battery
from heural.sim.world.datasets import generate
from heural.sim.rules.dispatch import Dispatcher
from heural.sim.world.distances import DistanceTable
from heural.sim.world.grid import Grid
from heural.sim.episode.warehouse import Warehouse

FIELDS = ("t_exec", "completion", "start", "trto", "end_soc", "dock", "carry")


def formula(dist, docks, battery: Battery, charging, origins, carry, now, free_at, end_cell, end_soc, dock_free_at):
    """The estimates of every (task i, robot j), each pair on its own."""
    k_n = (len(origins), len(end_cell))
    out = {name: np.empty(k_n, dtype=np.float64 if name == "end_soc" else np.int64) for name in FIELDS[:-1]}
    for i, (o, loaded) in enumerate(zip(origins.tolist(), carry.tolist())):
        for j, (cell, soc) in enumerate(zip(end_cell.tolist(), end_soc.tolist())):
            t_avail = max(now, int(free_at[j]))
            trip = dist.d(cell, o) + loaded
            if charging and battery.needs_charge(soc, trip):
                # The dock where charging starts earliest, then the nearest, then the lowest index.
                _, to_dock, k = min((max(t_avail, int(dock_free_at[k])) + dist.d(cell, int(dock)),
                                     dist.d(cell, int(dock)), k) for k, dock in enumerate(docks))
                begin = max(t_avail, int(dock_free_at[k])) + to_dock
                t_exec = begin + battery.charge_steps(battery.after_moves(soc, to_dock))
                start, trto, dock, soc = int(docks[k]), dist.d(int(docks[k]), o), k, battery.charge_to
            else:
                t_exec, start, trto, dock = t_avail, cell, dist.d(cell, o), -1
            trip = trto + loaded
            values = dict(t_exec=t_exec, completion=t_exec + trip, start=start, trto=trto, dock=dock,
                          end_soc=battery.after_moves(soc, trip))
            for name, value in values.items():
                out[name][i, j] = value
    return out


def assert_bitwise(est, expected, carry):
    """Every array of `est` has the expected dtype, shape and bits (SOC compared as its 64 bits)."""
    for name in FIELDS:
        got, want = getattr(est, name), carry if name == "carry" else expected[name]
        assert got.dtype == want.dtype and got.shape == want.shape, name
        assert np.array_equal(got.view(np.int64), want.view(np.int64)), name


# An open 12 x 9 floor with a wall across x = 6, open at y = 0 and y = 8: d is not Manhattan.
PASSABLE = np.ones((9, 12), bool)
PASSABLE[1:8, 6] = False
GRID = Grid.from_passable(PASSABLE)
BATTERY = Battery(discharge_per_move=0.7, threshold=30.0)


@pytest.mark.parametrize("max_bytes", [512 * 2**20, 2 * GRID.n_free * 3])
@pytest.mark.parametrize("charging", [True, False])
def test_random_estimates_equal_the_formula_to_the_bit(max_bytes, charging):
    dist = DistanceTable(GRID, max_bytes=max_bytes)
    assert dist.all_pairs == (max_bytes > 2 * GRID.n_free * 3)
    rng = np.random.default_rng(11)
    docks = rng.choice(GRID.n_free, 3, replace=False).astype(np.int64)
    dispatcher = Dispatcher(dist, docks, BATTERY, charging)
    detours = 0
    for _ in range(40):
        k, n = int(rng.integers(1, 6)), int(rng.integers(1, 30))
        origins = rng.integers(0, GRID.n_free, k).astype(np.int64)
        dests = rng.integers(0, GRID.n_free, k).astype(np.int64)
        carry = dist.pairs(origins, dests)
        now = int(rng.integers(0, 50))
        free_at = rng.integers(0, 80, n).astype(np.int64)
        end_cell = rng.integers(0, GRID.n_free, n).astype(np.int64)
        end_soc = np.round(rng.uniform(30.0, 60.0, n), 1)
        dock_free_at = rng.integers(0, 120, len(docks)).astype(np.int64)
        args = (origins, carry, now, free_at, end_cell, end_soc, dock_free_at)
        est = dispatcher.estimate(*args)
        assert_bitwise(est, formula(dist, docks, BATTERY, charging, *args), carry)
        detours += int((est.dock >= 0).sum())
    # The draws take many robots through a dock when charging is on, and none when it is off.
    assert (detours > 100) if charging else detours == 0


@pytest.mark.parametrize("charging", [True, False])
def test_fold_is_estimate_task_after_task(charging):
    """A robot's queue folded at once ends where estimating its tasks one by one leaves it."""
    dist = DistanceTable(GRID)
    rng = np.random.default_rng(5)
    docks = rng.choice(GRID.n_free, 3, replace=False).astype(np.int64)
    dispatcher = Dispatcher(dist, docks, BATTERY, charging)
    for _ in range(20):
        origins = rng.integers(0, GRID.n_free, 4).astype(np.int64)
        dests = rng.integers(0, GRID.n_free, 4).astype(np.int64)
        carry = dist.pairs(origins, dests)
        dock_free_at = rng.integers(0, 120, len(docks)).astype(np.int64)
        t, cell, soc = int(rng.integers(0, 50)), int(rng.integers(0, GRID.n_free)), float(rng.uniform(30.0, 60.0))
        folded = dispatcher.fold(origins, dests, carry, t, cell, soc, dock_free_at)
        for i in range(len(origins)):
            one = formula(dist, docks, BATTERY, charging, origins[i:i + 1], carry[i:i + 1], t,
                          np.array([t]), np.array([cell]), np.array([soc]), dock_free_at)
            t, cell, soc = int(one["completion"][0, 0]), int(dests[i]), float(one["end_soc"][0, 0])
        assert folded == (t, cell, soc)


@pytest.mark.parametrize("charging", [True, False])
def test_every_decision_of_an_episode_gets_the_formulas_estimates(charging):
    """The default set-up (open64, 10 robots, LA 5), fifo, 300 gauss tasks: each decision's estimates."""
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
        cfg = compose("config", overrides=[f"charging={charging}"])
    setup = build(cfg).setup
    dataset = generate(load_option("dataset", "gauss"), 300, setup.layout, 10, charging, list_seed(7357, "gauss", 0))
    policy = make_policy(load_option("policy", "fifo"))
    wh = Warehouse(setup)
    wh.reset(dataset)
    ledger, docks, decisions, detours = wh.ledger, np.asarray(setup.layout.docks), 0, 0
    while wh.next_decision():
        view = wh.view()
        carry = wh.tasks.carry[view.slots]
        expected = formula(setup.distances, docks, setup.params.battery, charging, view.origin, carry, wh.t,
                           ledger.free_at, ledger.end_cell, ledger.end_soc, ledger.dock_free_at)
        assert_bitwise(view.estimates, expected, carry)
        decisions += 1
        detours += int((view.estimates.dock >= 0).any())
        wh.decide(policy.choose(view).slot, view)
    assert decisions == 300
    assert (detours > 0) if charging else detours == 0
