"""Datasets: determinism, the three arrival generators, the Parquet round trip and every bad file."""

import dataclasses
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
import yaml

from heural.errors import ConfigError
from heural.sim.world.datasets import Dataset, generate, load_parquet, save_parquet, t_gen_bound
from heural.sim.world.layout import load_layout
from heural.sim.world.settings import (GaussDataset, GaussModerateDataset, UniformDataset, check_arrivals, dataset_from,
                                 layout_from)
from heural.config import load_option

CONF = Path(__file__).resolve().parents[2] / "conf"


def dataset_cfg(name, **changes):
    """The shipped option `name` with `changes`, built from a plain mapping as a user's own file is."""
    return dataset_from({**dataclasses.asdict(load_option("dataset", name)), **changes})


@pytest.fixture(scope="module")
def sorting():
    return load_layout(layout_from(yaml.safe_load((CONF / "layout" / "sorting64.yaml").read_text())))


@pytest.fixture(scope="module")
def open64():
    return load_layout(layout_from(yaml.safe_load((CONF / "layout" / "open64.yaml").read_text())))


def assert_same(a: Dataset, b: Dataset):
    pd.testing.assert_frame_equal(a.tasks, b.tasks)
    pd.testing.assert_frame_equal(a.robots, b.robots)
    assert a.meta == b.meta


@pytest.mark.parametrize("name", ["gauss", "uniform", "gauss_moderate"])
def test_same_seed_same_dataset_different_seed_differs(name, sorting):
    a = generate(dataset_cfg(name), 505, sorting, 20, True, (7, 3))
    assert_same(a, generate(dataset_cfg(name), 505, sorting, 20, True, (7, 3)))
    b = generate(dataset_cfg(name), 505, sorting, 20, True, (7, 4))
    assert not a.tasks.equals(b.tasks) and not a.robots.equals(b.robots)


def test_tasks_and_robots_have_the_documented_shape(sorting):
    ds = generate(dataset_cfg("gauss"), 505, sorting, 20, True, 0)
    assert list(ds.tasks.columns) == ["task_id", "t_gen", "ox", "oy", "dx", "dy"]
    assert (ds.tasks.dtypes == np.int64).all()
    assert ds.tasks["task_id"].tolist() == list(range(505))
    assert ds.tasks["t_gen"].is_monotonic_increasing
    origins = {tuple(c) for c in sorting.grid.xy[sorting.origins].tolist()}
    destinations = {tuple(c) for c in sorting.grid.xy[sorting.destinations].tolist()}
    assert set(zip(ds.tasks.ox, ds.tasks.oy)) <= origins and set(zip(ds.tasks.dx, ds.tasks.dy)) <= destinations
    assert list(ds.robots.columns) == ["robot", "x", "y", "soc"] and ds.robots["soc"].dtype == np.float64
    starts = [sorting.grid.index(x, y) for x, y in zip(ds.robots.x, ds.robots.y)]
    assert len(set(starts)) == 20 and not np.isin(starts, sorting.docks).any()
    assert ds.robots["soc"].between(50, 100).all()
    np.testing.assert_array_equal(ds.robots["soc"], ds.robots["soc"].round(1))
    assert ds.meta == {"generator": "gauss", "kind": "gauss", "params": {"mean": 600, "std": 50}, "seed": 0,
                       "layout": "sorting64", "charging": True}


def test_non_charging_robots_start_full_and_open_floor_origins_differ(open64):
    ds = generate(dataset_cfg("uniform"), 2000, open64, 30, False, 1)
    assert (ds.robots["soc"] == 100.0).all()
    assert ((ds.tasks.ox != ds.tasks.dx) | (ds.tasks.oy != ds.tasks.dy)).all()


def test_gauss_arrivals(open64):
    t_gen = generate(dataset_cfg("gauss"), 5000, open64, 8, False, 11).tasks["t_gen"]
    assert abs(t_gen.mean() - 600) < 3 and abs(t_gen.std() - 50) < 2.5 and t_gen.min() >= 0


def test_gauss_is_clipped_at_zero(open64):
    t_gen = generate(dataset_cfg("gauss", mean=10, std=50), 2000, open64, 8, False, 11).tasks["t_gen"]
    assert t_gen.min() == 0 and (t_gen == 0).sum() > 500


def test_uniform_arrivals(open64):
    t_gen = generate(dataset_cfg("uniform"), 5000, open64, 8, False, 12).tasks["t_gen"]
    assert t_gen.min() >= 0 and t_gen.max() < 1200 and abs(t_gen.mean() - 600) < 20


@pytest.mark.parametrize("seed", range(5))
def test_gauss_moderate_shifts_mean_and_std_within_30_percent(open64, seed):
    ds = generate(dataset_cfg("gauss_moderate"), 5000, open64, 8, False, seed)
    mean_factor, std_factor = ds.meta["mean_factor"], ds.meta["std_factor"]
    assert 0.7 <= mean_factor <= 1.3 and 0.7 <= std_factor <= 1.3
    t_gen = ds.tasks["t_gen"]
    assert abs(t_gen.mean() / 600 - mean_factor) < 0.01
    assert abs(t_gen.std() / 50 - std_factor) < 0.05


@pytest.mark.parametrize(
    ("cfg_changes", "args", "message"),
    [
        ({"kind": "poisson"}, {}, r"dataset.kind='poisson' is unknown; allowed gauss, uniform, gauss_moderate"),
        ({"std": 0}, {}, r"dataset.std=0 is out of range; allowed a number > 0"),
        ({"sigma": 3}, {}, r"unknown keys \['sigma'\]"),
        ({}, {"fleet": 0}, r"fleet=0: allowed 1..3738"),
        ({}, {"fleet": 3739}, r"fleet=3739: allowed 1..3738"),
        ({}, {"n_tasks": 0}, r"tasks=0"),
        ({}, {"seed": -1}, r"seed=-1"),
        ({"mean": 2**40}, {}, r"arrivals up to dataset.mean \+ 6 x dataset.std = 1.09951e\+12 s; allowed <= 4200 s "
                              r"for 10 tasks \(3600 \+ 60 s a task, at most 2\^24\)"),
        ({"mean": 3900, "std": 10}, {}, r"arrivals up to dataset.mean \+ 6 x dataset.std = 3960 s; allowed <= 3660 s for 1 tasks"),
    ],
)
def test_bad_generator_input(sorting, cfg_changes, args, message):
    kwargs = {"n_tasks": 1 if "3660" in message else 10, "fleet": 5, "seed": 0} | args
    with pytest.raises(ConfigError, match=message):
        generate(dataset_cfg("gauss", **cfg_changes), kwargs["n_tasks"], sorting, kwargs["fleet"], True, kwargs["seed"])


def test_each_kind_has_its_own_keys_and_the_shipped_options_only_their_own_values():
    assert load_option("dataset", "gauss") == GaussDataset(name="gauss", mean=600, std=50)
    assert load_option("dataset", "uniform") == UniformDataset(name="uniform", low=0, high=1200)
    assert load_option("dataset", "gauss_moderate") == GaussModerateDataset(name="gauss_moderate", mean=600, std=50,
                                                                            shift=0.3)
    with pytest.raises(ConfigError, match=r"^dataset gauss: dataset.kind='uniform' is unknown; allowed gauss"):
        GaussDataset(name="gauss", kind="uniform", mean=600, std=50)


def test_arrivals_are_bounded_by_an_hour_plus_a_minute_a_task_at_most_2_to_the_24():
    assert [t_gen_bound(n) for n in (1, 40, 505, 1005, 279_560, 279_561, 10**9)] == [
        3660, 6000, 33900, 63900, 16_777_200, 1 << 24, 1 << 24]


@pytest.mark.parametrize("name", ["gauss", "uniform", "gauss_moderate"])
def test_every_shipped_generator_arrives_well_inside_the_bound_of_a_single_task(name):
    check_arrivals(dataset_cfg(name), 1)
    latest = {"gauss": 600 + 6 * 50, "uniform": 1200, "gauss_moderate": 1.3 * (600 + 6 * 50)}[name]
    assert latest <= t_gen_bound(1) / 2


def test_uniform_and_shifted_generators_are_bounded_by_their_latest_arrival():
    with pytest.raises(ConfigError, match=r"dataset uniform: arrivals up to dataset.high = 4000 s; allowed <= 3660 s"):
        check_arrivals(dataset_cfg("uniform", high=4000), 1)
    with pytest.raises(ConfigError, match=re.escape("arrivals up to (1 + dataset.shift) x (dataset.mean + 6 x dataset.std)"
                                                    " = 3800 s; allowed <= 3660 s")):
        check_arrivals(dataset_cfg("gauss_moderate", mean=1700, shift=0.9), 1)
    check_arrivals(dataset_cfg("uniform", high=3660), 1)
    assert dataset_cfg("uniform", high=3660).params() == {"low": 0, "high": 3660}


def test_a_file_may_end_on_the_bound_but_not_after_it(tmp_path, open64):
    ds = generate(dataset_cfg("gauss"), 30, open64, 4, True, 0)
    tasks = ds.tasks.copy()
    tasks.loc[29, "t_gen"] = t_gen_bound(30)
    save_parquet(Dataset(tasks, ds.robots, ds.meta), tmp_path / "last.parquet")
    assert load_parquet(tmp_path / "last.parquet", open64).tasks["t_gen"].iloc[-1] == 5400
    tasks.loc[29, "t_gen"] = t_gen_bound(30) + 1
    save_parquet(Dataset(tasks, ds.robots, ds.meta), tmp_path / "late.parquet")
    with pytest.raises(ConfigError, match=r"late.parquet: task 29 arrives at t_gen=5401 s; allowed <= 5400 s for 30 tasks"):
        load_parquet(tmp_path / "late.parquet", open64)


def test_parquet_round_trip_is_identical(tmp_path, sorting):
    ds = generate(dataset_cfg("gauss_moderate"), 505, sorting, 20, True, (1, 2, 3))
    path = tmp_path / "sub" / "episode.parquet"
    save_parquet(ds, path)
    assert_same(load_parquet(path, sorting), ds)
    assert [p.name for p in path.parent.iterdir()] == ["episode.parquet"]


def test_dataset_file_replaces_generation_when_it_matches(tmp_path, sorting):
    ds = generate(dataset_cfg("uniform"), 50, sorting, 4, True, 5)
    save_parquet(ds, tmp_path / "d.parquet")
    cfg = dataset_cfg("gauss", file=str(tmp_path / "d.parquet"))
    assert_same(generate(cfg, 50, sorting, 4, True, 99), ds)
    with pytest.raises(ConfigError, match=r"d.parquet: holds 4 robots but fleet=5; set fleet=4"):
        generate(cfg, 50, sorting, 5, True, 99)
    with pytest.raises(ConfigError, match=r"d.parquet: holds 50 tasks but tasks=505"):
        generate(cfg, 505, sorting, 4, True, 99)
    with pytest.raises(ConfigError, match=r"charging=false"):
        generate(cfg, 50, sorting, 4, False, 99)


def corrupt(ds, tasks=None, robots=None):
    out = Dataset(ds.tasks.copy(), ds.robots.copy(), dict(ds.meta))
    for frame, changes in ((out.tasks, tasks or {}), (out.robots, robots or {})):
        for (row, column), value in changes.items():
            frame.loc[row, column] = value
    return out


@pytest.mark.parametrize(
    ("tasks", "robots", "message"),
    [
        ({(17, "ox"): 70}, None, r"task 17 origin \(70, 4\) is outside the 64 x 64 map"),
        ({(3, "dy"): -1}, None, r"task 3 destination \(63, -1\) is outside the 64 x 64 map"),
        ({(5, "ox"): 2}, None, r"task 5 origin \(2, 4\) is a blocked cell"),
        ({(6, "ox"): 30, (6, "oy"): 30}, None, r"task 6 origin \(30, 30\) is not one of layout sorting64's station cells"),
        ({(8, "ox"): 63, (8, "oy"): 5}, None, r"task 8 has origin == destination \(63, 5\)"),
        ({(0, "t_gen"): 10_000}, None, r"t_gen must be >= 0 and sorted"),
        (None, {(1, "x"): 0, (1, "y"): 0, (2, "x"): 0, (2, "y"): 0}, r"robot start \(0, 0\) is shared by several robots"),
        (None, {(2, "x"): 14, (2, "y"): 63}, r"robot 2 starts on dock \(14, 63\)"),
        (None, {(3, "soc"): 150.0}, r"robot 3 soc 150.0 is outside \[0, 100\] %"),
    ],
)
def test_bad_dataset_file_names_the_file(tmp_path, sorting, tasks, robots, message):
    ds = generate(dataset_cfg("gauss"), 30, sorting, 4, True, 0)
    ds.tasks[["ox", "oy", "dx", "dy"]] = [10, 4, 63, 5]
    path = tmp_path / "f.parquet"
    save_parquet(corrupt(ds, tasks, robots), path)
    with pytest.raises(ConfigError, match=re.escape(f"dataset {path}: ") + message) as err:
        load_parquet(path, sorting)
    assert "\n" not in str(err.value)


def test_unreadable_or_incomplete_files(tmp_path, sorting):
    with pytest.raises(ConfigError, match=r"missing.parquet: file not found"):
        load_parquet(tmp_path / "missing.parquet", sorting)
    (tmp_path / "text.parquet").write_text("task_id,t_gen\n0,1\n")
    with pytest.raises(ConfigError, match=r"text.parquet: not a readable Parquet file"):
        load_parquet(tmp_path / "text.parquet", sorting)
    ds = generate(dataset_cfg("gauss"), 30, sorting, 4, True, 0)
    pq.write_table(pa.Table.from_pandas(ds.tasks.drop(columns=["dx", "dy"])), tmp_path / "cols.parquet")
    with pytest.raises(ConfigError, match=r"cols.parquet: missing task columns dx, dy"):
        load_parquet(tmp_path / "cols.parquet", sorting)
    pq.write_table(pa.Table.from_pandas(ds.tasks), tmp_path / "plain.parquet")
    with pytest.raises(ConfigError, match=r"plain.parquet: no 'heural' schema metadata"):
        load_parquet(tmp_path / "plain.parquet", sorting)
    floats = Dataset(ds.tasks.astype({"t_gen": "float64"}), ds.robots, ds.meta)
    save_parquet(floats, tmp_path / "floats.parquet")
    with pytest.raises(ConfigError, match=r"floats.parquet: column t_gen must hold integers, found float64"):
        load_parquet(tmp_path / "floats.parquet", sorting)
