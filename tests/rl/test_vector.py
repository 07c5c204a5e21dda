"""DictVectorEnv steps as gymnasium's SyncVectorEnv does, to the bit: observations, rewards, flags,
the NEXT_STEP autoreset and the info dict with its masks."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces

from heural.rl.vector import DictVectorEnv


class Countdown(gym.Env):
    """A Dict observation that moves every step; episodes of a length the seed draws (2 to 5 steps),
    some of them truncated, with an info that has an extra key on the last step."""

    observation_space = spaces.Dict({"x": spaces.Box(-np.inf, np.inf, shape=(2, 3), dtype=np.float32),
                                     "n": spaces.Box(0, 10, shape=(1,), dtype=np.int64)})
    action_space = spaces.Discrete(3)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.left = int(self.np_random.integers(2, 6))
        return self._obs(), {"start": self.left}

    def _obs(self):
        x = self.np_random.standard_normal((2, 3)).astype(np.float32)
        return {"x": x, "n": np.array([self.left], dtype=np.int64)}

    def step(self, action):
        self.left -= 1
        ended = self.left == 0
        info = {"action": int(action), "cost": float(self.np_random.random())}
        if ended:
            info["summary"] = {"left": self.left}
        truncated = ended and bool(self.np_random.integers(2))
        return self._obs(), float(action) - 0.5, ended and not truncated, truncated, info


def same(a, b) -> bool:
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
    if isinstance(a, tuple):
        return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b))
    return type(a) is type(b) and a.dtype == b.dtype and np.array_equal(a, b)


def test_it_steps_as_sync_vector_env_to_the_bit():
    ours = DictVectorEnv([Countdown for _ in range(3)])
    theirs = gym.vector.SyncVectorEnv([Countdown for _ in range(3)])
    assert same(ours.reset(seed=7), theirs.reset(seed=7))
    rng = np.random.default_rng(0)
    kept = []
    resets = 0
    for _ in range(40):
        actions = rng.integers(3, size=3)
        a, b = ours.step(actions), theirs.step(actions)
        assert same(a, b)
        resets += int(np.sum(a[2] | a[3]))
        kept.append((a[0], {k: v.copy() for k, v in a[0].items()}))
    assert resets >= 10
    # Each step's observation is the caller's own: later steps do not write into it.
    assert all(same(obs, copy) for obs, copy in kept)


def test_it_refuses_an_observation_that_is_not_a_dict_of_boxes():
    with pytest.raises(ValueError, match="Dict of Box"):
        DictVectorEnv([lambda: gym.make("CartPole-v1")])
