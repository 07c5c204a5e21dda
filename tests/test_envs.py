"""heural/Warehouse-v0 as RL code outside heural uses it: gymnasium.make, make_vec, check_env, RecordEpisodeStatistics."""

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from gymnasium.wrappers import RecordEpisodeStatistics

import heural
from heural.errors import ConfigError
from heural.sim.env.environment import WarehouseEnv

# A small episode: 4 robots, 20 tasks.
SMALL = dict(layout="open64", fleet=4, la=5, charging=True, tasks=20, dataset="gauss")


@pytest.fixture(scope="module")
def env():
    return gymnasium.make("heural/Warehouse-v0", **SMALL)


def test_the_made_env_passes_gymnasiums_checker(env):
    assert isinstance(env.unwrapped, WarehouseEnv)
    assert env.action_space == gymnasium.spaces.Discrete(5)
    assert env.observation_space["robots"].shape == (4, 4)
    check_env(env.unwrapped, skip_render_check=True)


def test_a_third_party_loop_with_record_episode_statistics(env):
    """A loop as another library writes it: the wrapper's episode figures are the env's own."""
    wrapped = RecordEpisodeStatistics(env)
    rng = np.random.default_rng(0)
    obs, info = wrapped.reset(seed=3)
    total, steps, done = 0.0, 0, False
    while not done:
        obs, reward, terminated, truncated, info = wrapped.step(int(rng.integers(5)))
        assert wrapped.observation_space.contains(obs)
        total, steps, done = total + reward, steps + 1, terminated or truncated
    assert terminated and not truncated
    # One decision per task; the return is minus the episode's cost (x 10^3 in the summary).
    assert steps == info["episode"]["l"] == 20
    assert info["episode"]["r"] == pytest.approx(total)
    assert info["summary"]["cost"] == pytest.approx(-total / 1e3)
    assert info["summary"]["delivered"] == 20


def test_make_vec_steps_several_envs_and_autoresets():
    envs = gymnasium.make_vec("heural/Warehouse-v0", num_envs=2, vectorization_mode="sync", **{**SMALL, "tasks": 10})
    obs, _ = envs.reset(seed=[1, 2])
    assert obs["tasks"].shape == (2, 5, 6)
    finished = np.zeros(2, dtype=int)
    for _ in range(25):
        obs, reward, terminated, truncated, infos = envs.step(np.zeros(2, dtype=int))
        assert envs.observation_space.contains(obs) and (reward <= 0).all()
        for e in np.flatnonzero(terminated):
            assert infos["summary"]["delivered"][e] == 10
        finished += terminated
    # 10 decisions an episode, and the autoreset step between episodes: 2 episodes each in 25 steps.
    assert finished.tolist() == [2, 2]
    envs.close()


def test_the_keywords_and_overrides_reach_the_config():
    env = gymnasium.make("heural/Warehouse-v0", fleet=3, la=2, charging=False, tasks=5, dataset="uniform",
                         overrides=["policy.max_robots=6", "reward.alpha=0.5"]).unwrapped
    assert (env.warehouse.n, env.max_robots, env.n_tasks, env.dataset_cfg.name) == (3, 6, 5, "uniform")
    assert env.warehouse.params.la == 2 and not env.warehouse.params.charging
    assert env.warehouse.params.reward.alpha == 0.5
    assert env.observation_space["robots"].shape == (6, 3)


def test_make_env_builds_it_from_a_composed_config(compose_cfg):
    env = heural.make_env(compose_cfg("policy=ppo", "policy.task_features=heuristic"))
    assert env.heuristic and env.observation_space["tasks"].shape == (5, 9)
    assert env.warehouse.n == 4 and env.n_tasks == 40


@pytest.mark.parametrize("kwargs, fragment", [
    (dict(fleet=0), "fleet=0: allowed an integer >= 1"),
    (dict(layout="nope"), "layout/nope"),
    (dict(overrides=["reward.alpha=x"]), "reward.alpha='x': allowed a number >= 0"),
])
def test_a_bad_keyword_is_one_config_error(kwargs, fragment):
    with pytest.raises(ConfigError) as error:
        gymnasium.make("heural/Warehouse-v0", **{**SMALL, **kwargs})
    assert fragment in str(error.value) and "\n" not in str(error.value)
