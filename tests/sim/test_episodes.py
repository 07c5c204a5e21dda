"""Whole episodes, checked by the independent validator (docs/model.md, The planners).

Every recorded episode, with either planner, must pass `validate_episode`: no vertex or edge
collision, every task picked and delivered exactly once where and by whom it should be, SOC in
[0, 100].
Dense episodes that are not recorded must still deliver every task without `Stuck`:
light loads hide deadlocks, so the fleets here are large for their floors.
"""

from pathlib import Path

import numpy as np
import pytest
from hydra import compose, initialize_config_dir

import heural.config
from heural.build import build
from heural.config import checked
from heural.evaluate import episode_header
from heural.policies.episode import run_episode
from heural.planning.validator import validate_episode
from heural.policies import make_policy
from heural.record import EpisodeWriter, Recorder, load_episode
from heural.sim.world.datasets import generate
from heural.sim.world.distances import DistanceTable
from heural.sim.world.layout import load_layout
from heural.sim.motion.traffic import Stuck
from heural.sim.episode.warehouse import Warehouse

# The Moving AI warehouse map (shipped in heural/maps); at 0.2 % a move a full charge may not cover
# a task across its 161 columns (heural.build.check_battery_covers_trips), so charging runs use 0.1 %.
WAREHOUSE = ("layout=movingai", "layout.map=warehouse-10-20-10-2-1.map", "battery.discharge_per_move=0.1")


# ----------------------------------------------------------------- helpers
def config(*overrides: str):
    """The run config with `overrides`, through Hydra's compose API as `heural.run` sees it; fifo unless they say."""
    with initialize_config_dir(config_dir=str(heural.config.CONF_DIR), version_base=None):
        return compose(config_name="config", overrides=["policy=fifo", *overrides])


def dataset_of(built, seed=None):
    setup = built.setup
    return generate(built.config.dataset, setup.n_tasks, setup.layout, setup.fleet, setup.params.charging,
                    built.config.seed if seed is None else seed)


def policy_of(built):
    policy = make_policy(built.config.policy, built.setup, built.config.dataset)
    policy.reset(built.config.seed)
    return policy


def record_and_validate(tmp_path: Path, *overrides: str) -> dict:
    """Run the configured episode with a recorder, reload the file, validate it; return the summary."""
    cfg = config(*overrides)
    built = build(cfg)
    setup = built.setup
    path = tmp_path / "episode.mcap"
    with EpisodeWriter(path) as rec:
        rec.episode(**episode_header(built, built.config.policy.name))
        summary = run_episode(setup, policy_of(built), dataset_of(built), Recorder(rec))
    record = load_episode(path)
    assert record.complete
    errors = validate_episode(record, setup.layout.grid.passable, setup.n_tasks)
    assert errors == [], f"{len(errors)} violations, first: {errors[:3]}"
    assert summary["delivered"] == setup.n_tasks == record.summary["delivered"]
    # The recording covers the whole episode: one frame per step up to the last delivery.
    assert len(record.robots) == summary["makespan"] + 1
    assert {ev["event"] for ev in record.tasks} >= {"arrived", "assigned", "picked", "delivered"}
    return summary


def run_dense(cfg) -> dict:
    """A whole episode without recording; Stuck or an undelivered task fails the test."""
    built = build(cfg)
    setup = built.setup
    summary = run_episode(setup, policy_of(built), dataset_of(built))
    assert summary["delivered"] == setup.n_tasks
    return summary


def no_timing(summary: dict) -> dict:
    """The summary without wall-clock figures, which differ between two runs of the same episode."""
    return {k: v for k, v in summary.items() if k not in ("seconds", "s_per_task", "decisions_per_s")}


# ----------------------------------------------------------------- recorded and validated
@pytest.mark.parametrize("planner", ["astar", "pibt"])
@pytest.mark.parametrize("policy", ["fifo", "bruteforce"])
@pytest.mark.parametrize("charging", [True, False], ids=["charging", "no_charging"])
@pytest.mark.parametrize("layout", ["open64", "sorting64"])
def test_recorded_episode_is_valid(tmp_path, layout, charging, policy, planner):
    record_and_validate(tmp_path, f"layout={layout}", f"policy={policy}", f"charging={str(charging).lower()}",
                        "fleet=10", "tasks=100", "seed=1", f"planner={planner}")


@pytest.mark.parametrize("planner", ["astar", "pibt"])
def test_recorded_episode_with_service_steps_is_valid(tmp_path, planner):
    summary = record_and_validate(tmp_path, "layout=sorting64", "fleet=10", "tasks=60", "sim.service_steps=3", "seed=2",
                                  f"planner={planner}")
    assert summary["delivered"] == 60


def test_recorded_episode_uniform_arrivals_is_valid(tmp_path):
    record_and_validate(tmp_path, "layout=open64", "dataset=uniform", "policy=bruteforce", "fleet=10", "tasks=100")


@pytest.mark.parametrize("planner", ["astar", "pibt"])
@pytest.mark.parametrize("charging", [True, False], ids=["charging", "no_charging"])
def test_recorded_warehouse_map_episode_50_robots_is_valid(tmp_path, charging, planner):
    record_and_validate(tmp_path, *WAREHOUSE, "fleet=50", "tasks=150",
                        f"charging={str(charging).lower()}", "policy=bruteforce", f"planner={planner}")


@pytest.mark.parametrize("fleet", [100, 200])
def test_recorded_warehouse_map_episode_with_pibt_is_valid(tmp_path, fleet):
    record_and_validate(tmp_path, *WAREHOUSE, "planner=pibt", f"fleet={fleet}", f"tasks={3 * fleet}")


@pytest.mark.slow
def test_recorded_warehouse_map_episode_400_robots_with_pibt_is_valid(tmp_path):
    record_and_validate(tmp_path, *WAREHOUSE, "planner=pibt", "fleet=400", "tasks=2000")


# ----------------------------------------------------------------- dense, not recorded
@pytest.mark.parametrize("dataset", ["gauss", "uniform"])
@pytest.mark.parametrize("layout", ["open64", "sorting64"])
def test_dense_50_robots_deliver_every_task(layout, dataset):
    for seed in range(3):
        run_dense(config(f"layout={layout}", f"dataset={dataset}", "fleet=50", "tasks=300", f"seed={seed}"))


@pytest.mark.parametrize("policy", ["fifo", "bruteforce"])
def test_dense_50_robots_sorting64_long_episode(policy):
    run_dense(config("layout=sorting64", f"policy={policy}", "fleet=50", "tasks=1000", "charging=true"))


@pytest.mark.parametrize("charging", [True, False], ids=["charging", "no_charging"])
def test_dense_100_robots_on_the_warehouse_map(charging):
    run_dense(config(*WAREHOUSE, "fleet=100", "tasks=600",
                     f"charging={str(charging).lower()}", "dataset=uniform"))


@pytest.mark.slow
@pytest.mark.parametrize("dataset", ["gauss", "uniform"])
@pytest.mark.parametrize("seed", range(6))
def test_dense_100_robots_on_the_warehouse_map_many_seeds(seed, dataset):
    run_dense(config(*WAREHOUSE, "fleet=100", "tasks=2000",
                     f"dataset={dataset}", f"seed={seed}"))


@pytest.mark.slow
@pytest.mark.parametrize("layout", ["open64", "sorting64"])
@pytest.mark.parametrize("seed", range(10))
def test_dense_50_robots_many_seeds(layout, seed):
    for dataset in ("gauss", "uniform"):
        for charging in ("true", "false"):
            run_dense(config(f"layout={layout}", f"dataset={dataset}", f"charging={charging}", "fleet=50",
                             "tasks=1000", f"seed={seed}"))


def aisle_map(path: Path, width: int = 20, height: int = 11) -> Path:
    """Single-width aisles: free rows y = 0, 2, ..., shelf rows between them, open only at
    x = 0, x = 9 and x = width - 1, so every aisle is a 1-wide corridor."""
    rows = []
    for y in range(height):
        if y % 2 == 0:
            rows.append("." * width)
        else:
            rows.append("".join("." if x in (0, 9, width - 1) else "@" for x in range(width)))
    path.write_text(f"type octile\nheight {height}\nwidth {width}\nmap\n" + "\n".join(rows) + "\n")
    return path


def aisle_episode(tmp_path: Path, fleet: int, n_tasks: int, seed: int, charging: bool):
    cfg = config("layout=movingai", f"layout.map={aisle_map(tmp_path / 'aisles.map')}", "layout.n_docks=2",
                 f"fleet={fleet}", f"tasks={n_tasks}", f"seed={seed}", f"charging={str(charging).lower()}")
    return run_dense(cfg)


def test_aisles_light_load_delivers_every_task(tmp_path):
    # 8 robots on the 135 free cells.
    for seed in range(3):
        aisle_episode(tmp_path, fleet=8, n_tasks=100, seed=seed, charging=False)


def test_aisles_dense_12_robots_deliver_every_task(tmp_path):
    aisle_episode(tmp_path, fleet=12, n_tasks=100, seed=5, charging=False)


def test_aisles_dense_25_robots_deliver_every_task(tmp_path):
    aisle_episode(tmp_path, fleet=25, n_tasks=300, seed=0, charging=False)


# ----------------------------------------------------------------- determinism
@pytest.mark.parametrize("layout", ["open64", "sorting64"])
def test_same_seed_same_summary_bit_for_bit(layout):
    cfg = config(f"layout={layout}", "policy=bruteforce", "fleet=30", "tasks=200", "seed=11")
    first, second = no_timing(run_dense(cfg)), no_timing(run_dense(cfg))
    assert first == second
    assert all(type(first[k]) is type(second[k]) for k in first)
    other = no_timing(run_dense(config(f"layout={layout}", "policy=bruteforce", "fleet=30", "tasks=200", "seed=12")))
    assert other != first


def test_same_seed_same_recording(tmp_path):
    """Two recordings of the same episode hold the same trace, task events and plans."""
    cfg = config("layout=sorting64", "fleet=10", "tasks=40", "seed=4")
    built = build(cfg)
    setup = built.setup
    records = []
    for name in ("a.mcap", "b.mcap"):
        with EpisodeWriter(tmp_path / name) as rec:
            rec.episode(**episode_header(built, built.config.policy.name))
            run_episode(setup, policy_of(built), dataset_of(built), Recorder(rec))
        records.append(load_episode(tmp_path / name))
    a, b = records
    assert a.robots == b.robots and a.tasks == b.tasks and a.plans == b.plans and a.decisions == b.decisions


def test_warehouse_reset_twice_on_one_object_repeats_the_episode():
    layout = load_layout(checked(config("layout=open64")).layout)
    cfg = config("layout=open64", "fleet=20", "tasks=120", "seed=5")
    built = build(cfg)
    setup = built.setup
    dataset = dataset_of(built)
    wh = Warehouse(setup)
    summaries = []
    for _ in range(2):
        wh.reset(dataset)
        policy = policy_of(built)
        while wh.next_decision():
            view = wh.view()
            wh.decide(policy.choose(view).slot, view)
        summaries.append(wh.summary())
    assert summaries[0] == summaries[1] and summaries[0]["delivered"] == 120
    assert np.isfinite(summaries[0]["cost"])
