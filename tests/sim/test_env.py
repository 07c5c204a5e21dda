"""WarehouseEnv: Gymnasium's checker, observation layout and padding, seeding, and equation 1's return."""

from pathlib import Path

import numpy as np
import pytest
import yaml
from gymnasium.utils.env_checker import check_env

from heural.sim.world.distances import DistanceTable
from heural.sim.env.environment import WarehouseEnv
from heural.sim.world.layout import load_layout
from heural.sim.env.observation import ABSENT_WAIT
from heural.sim.rules.params import SimParams
from heural.sim.setup import Setup
from heural.sim.world.settings import layout_from
from heural.config import load_option

CONF = Path(__file__).resolve().parents[2] / "conf"
K, FLEET, TASKS = 5, 4, 30


@pytest.fixture(scope="module")
def world():
    layout = load_layout(layout_from(yaml.safe_load((CONF / "layout" / "open64.yaml").read_text())))
    return layout, DistanceTable(layout.grid)


@pytest.fixture(scope="module")
def gauss():
    return load_option("dataset", "gauss")


def make_env(world, gauss, charging=True, **kwargs):
    layout, distances = world
    return WarehouseEnv(Setup(layout, distances, SimParams(la=K, charging=charging), FLEET, TASKS), gauss, **kwargs)


def run_episode(env, seed, actions=None):
    """Observations, rewards and the last info of one episode; actions cycle through `actions` (all 0 by default)."""
    obs, _ = env.reset(seed=seed)
    observations, rewards = [obs], []
    actions = actions or [0]
    terminated = False
    while not terminated:
        obs, reward, terminated, truncated, info = env.step(actions[len(rewards) % len(actions)])
        assert not truncated
        observations.append(obs)
        rewards.append(reward)
    return observations, rewards, info


@pytest.mark.filterwarnings("ignore:.*maximum value is infinity")  # the time features are unbounded by design
@pytest.mark.filterwarnings("ignore:.*render modes")  # no renderer: episodes are replayed from MCAP in Rerun
@pytest.mark.filterwarnings("error")
@pytest.mark.parametrize("charging", [True, False])
def test_check_env(world, gauss, charging):
    check_env(make_env(world, gauss, charging).unwrapped)


@pytest.mark.parametrize("charging, robot_dim", [(True, 4), (False, 3)])
def test_observation_shapes(world, gauss, charging, robot_dim):
    env = make_env(world, gauss, charging)
    obs, _ = env.reset(seed=0)
    assert obs["tasks"].shape == (K, 6)
    assert obs["robots"].shape == (FLEET, robot_dim)
    assert obs["robot_mask"].shape == (FLEET,)
    assert all(value.dtype == np.float32 for value in obs.values())
    assert env.observation_space.contains(obs)
    np.testing.assert_array_equal(obs["robot_mask"], 1.0)


def test_robots_beyond_the_fleet_are_masked(world, gauss):
    env = make_env(world, gauss, max_robots=7)
    for obs in run_episode(env, seed=1)[0]:
        assert env.observation_space.contains(obs)
        np.testing.assert_array_equal(obs["robot_mask"], [1, 1, 1, 1, 0, 0, 0])
        np.testing.assert_array_equal(obs["robots"][FLEET:], 0.0)


def test_wait_mode_shows_absent_robots_as_never_free(world, gauss):
    env = make_env(world, gauss, max_robots=7, absent="wait")
    masked = make_env(world, gauss, max_robots=7)
    obs, _ = env.reset(seed=1)
    np.testing.assert_array_equal(obs["robot_mask"], 1.0)
    np.testing.assert_array_equal(obs["robots"][FLEET:], [[0, 0, ABSENT_WAIT, 1]] * 3)
    np.testing.assert_array_equal(obs["robots"][:FLEET], masked.reset(seed=1)[0]["robots"][:FLEET])
    assert env.observation_space.contains(obs)


def test_features_match_the_warehouse(world, gauss):
    env = make_env(world, gauss, time_scale=50.0)
    obs, _ = env.reset(seed=2)
    for _ in range(12):
        obs, *_ = env.step(1)
    wh = env.unwrapped.warehouse
    grid, t = wh.grid, wh.t
    for row, task, stamp in zip(obs["tasks"], wh.la.slots(), wh.la.slot_stamps()):
        (ox, oy), (dx, dy) = grid.xy[wh.tasks.origin[task]], grid.xy[wh.tasks.dest[task]]
        length = wh.distances.d(wh.tasks.origin[task], wh.tasks.dest[task])
        expected = [ox / 64, oy / 64, dx / 64, dy / 64, length / 128, (t - stamp) / 50]
        np.testing.assert_allclose(row, expected, rtol=1e-6)
    cells, socs = wh.fleet.at([t], wh.params.battery, True)
    for j, row in enumerate(obs["robots"]):
        x, y = grid.xy[cells[0, j]]
        expected = [x / 64, y / 64, max(wh.ledger.free_at[j] - t, 0) / 50, socs[0, j] / 100]
        np.testing.assert_allclose(row, expected, rtol=1e-6)


def test_heuristic_features_are_select_robots_estimates_and_change_no_decision(world, gauss):
    env, paper = make_env(world, gauss, time_scale=50.0, heuristic=True), make_env(world, gauss, time_scale=50.0)
    obs, _ = env.reset(seed=2)
    paper.reset(seed=2)
    for _ in range(12):
        obs, reward, *_ = env.step(1)
        paper_obs, paper_reward, *_ = paper.step(1)
    assert reward == paper_reward and env.observation_space.contains(obs)
    np.testing.assert_array_equal(obs["tasks"][:, :6], paper_obs["tasks"])
    wh = env.unwrapped.warehouse
    slots = wh.la.slots()
    est = wh.ledger.estimate(wh.tasks.origin[slots], wh.tasks.dest[slots], wh.tasks.carry[slots], wh.t)
    for i, row in enumerate(obs["tasks"]):
        j = est.select_robot(i)
        expected = [(est.t_exec[i, j] - wh.t) / 50, (est.completion[i, j] - wh.t) / 50, est.trto[i, j] / 128]
        np.testing.assert_allclose(row[6:], expected, rtol=1e-6)


def test_seeded_episodes_repeat(world, gauss):
    env = make_env(world, gauss)
    actions = [3, 0, 4, 1, 2]
    obs_a, rewards_a, _ = run_episode(env, seed=5, actions=actions)
    obs_b, rewards_b, _ = run_episode(env, seed=5, actions=actions)
    assert rewards_a == rewards_b
    assert len(obs_a) == len(obs_b)
    for a, b in zip(obs_a, obs_b):
        for key in a:
            np.testing.assert_array_equal(a[key], b[key])
    _, rewards_c, _ = run_episode(env, seed=6, actions=actions)
    assert rewards_c != rewards_a


@pytest.mark.parametrize("charging", [True, False])
def test_return_is_minus_the_episode_cost(world, gauss, charging):
    env = make_env(world, gauss, charging)
    observations, rewards, info = run_episode(env, seed=3, actions=[2, 0, 1])
    summary = env.unwrapped.warehouse.summary()
    assert sum(rewards) == pytest.approx(-1000 * summary["cost"], rel=1e-12)
    assert info["summary"] == summary and "episode" not in info
    assert info["summary"]["delivered"] == TASKS
    assert info["summary"]["decisions"] == len(rewards) == TASKS
    assert env.observation_space.contains(observations[-1])


def test_step_info_is_this_steps_cost(world, gauss):
    env = make_env(world, gauss)
    env.reset(seed=4)
    wh = env.unwrapped.warehouse
    t, slots = wh.t, wh.la.slots()
    _, reward, _, _, info = env.step(2)
    params = wh.params.reward
    assert info["task"] == slots[2] and info["t"] == t and 0 <= info["robot"] < FLEET
    assert info["cost"] == -reward
    assert info["cost"] == pytest.approx(info["trto"] + params.alpha * info["ttgt"] + params.beta * info["penalty"])


def test_padded_slots_repeat_the_oldest_task(world, gauss):
    """Near the end of an episode the LA runs short; its free slots are copies of slot 0 (the oldest task)."""
    env = make_env(world, gauss)
    obs, _ = env.reset(seed=7)
    wh = env.unwrapped.warehouse
    short = 0
    terminated = False
    while not terminated:
        real = len(wh.la)
        if real < K:
            short += 1
            np.testing.assert_array_equal(obs["tasks"][real:], np.repeat(obs["tasks"][:1], K - real, axis=0))
        obs, _, terminated, _, _ = env.step(K - 1)
    assert short > 0


@pytest.mark.parametrize("charging, absent, heuristic",
                         [(True, "mask", False), (True, "wait", True), (False, "wait", False)])
def test_each_feature_is_its_float64_value_rounded_to_float32(world, gauss, charging, absent, heuristic):
    """To the bit, so that a network sees what it was trained on whichever way the observation is computed."""
    env = make_env(world, gauss, charging=charging, max_robots=FLEET + 2, time_scale=30.0, absent=absent,
                   heuristic=heuristic)
    obs, _ = env.reset(seed=3)
    for _ in range(9):
        obs, *_ = env.step(2)
    view, t, span = env.unwrapped.view, env.unwrapped.view.t, 128
    est, robots = view.estimates, view.robots
    best = est.completion.argmin(axis=1)
    rows = np.arange(K)
    tasks = np.column_stack([view.origin_xy / 64, view.dest_xy / 64, est.carry / span, (t - view.t_stamp) / 30.0]
                            + ([(est.t_exec[rows, best] - t) / 30.0, (est.completion[rows, best] - t) / 30.0,
                                est.trto[rows, best] / span] if heuristic else []))
    np.testing.assert_array_equal(obs["tasks"], tasks.astype(np.float32))
    fleet = np.column_stack([robots.xy / 64, np.maximum(robots.free_at - t, 0) / 30.0]
                            + ([robots.soc / 100.0] if charging else []))
    absent_row = [0, 0, ABSENT_WAIT] + ([1.0] if charging else []) if absent == "wait" else [0] * fleet.shape[1]
    np.testing.assert_array_equal(obs["robots"], np.vstack([fleet, [absent_row] * 2]).astype(np.float32))
    np.testing.assert_array_equal(obs["robot_mask"], [1, 1, 1, 1] + ([1, 1] if absent == "wait" else [0, 0]))
    assert obs["tasks"].dtype == obs["robots"].dtype == obs["robot_mask"].dtype == np.float32
