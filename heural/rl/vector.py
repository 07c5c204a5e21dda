"""The training envs side by side: gymnasium's SyncVectorEnv, stepped without its generic per-step work.

PPO steps the vector env once per decision of every sub-env, and gymnasium's generic step
(the observation space walked to stack each Box, then the whole batch deep-copied) added
some 20 % to the four warehouse envs' own steps. For a Dict of Boxes, the only observation
the trainer has, each sub-env's arrays are written straight into fresh batch arrays, which
the caller may keep, as a copy=True vector env's (gymnasium's own buffer stays reset's).
Everything else is gymnasium's: reset, the NEXT_STEP autoreset (a sub-env whose episode
ended is reset on the next step, its action ignored, reward 0 and both flags false), the
`_autoreset_envs` field, and the info dict with its `_key` masks. The values returned are
the same, to the bit.
"""

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode


class DictVectorEnv(gym.vector.SyncVectorEnv):
    """SyncVectorEnv(env_fns) with NEXT_STEP autoreset, for sub-envs whose observation is a Dict of Boxes."""

    def __init__(self, env_fns):
        super().__init__(env_fns, copy=True, autoreset_mode=AutoresetMode.NEXT_STEP)
        space = self.single_observation_space
        if not (isinstance(space, spaces.Dict) and all(isinstance(s, spaces.Box) for s in space.values())):
            raise ValueError(f"DictVectorEnv steps sub-envs with a Dict of Box observations, got {space}")
        self._batch = {key: ((self.num_envs, *s.shape), s.dtype) for key, s in space.items()}

    def step(self, actions):
        observations = {key: np.empty(shape, dtype=dtype) for key, (shape, dtype) in self._batch.items()}
        infos = {}
        for i, env in enumerate(self.envs):
            if self._autoreset_envs[i]:
                obs, info = env.reset()
                self._rewards[i], self._terminations[i], self._truncations[i] = 0.0, False, False
            else:
                obs, self._rewards[i], self._terminations[i], self._truncations[i], info = env.step(actions[i])
            for key, batch in observations.items():
                batch[i] = obs[key]
            self._env_obs[i] = obs
            infos = self._add_info(infos, info, i)
        self._autoreset_envs = np.logical_or(self._terminations, self._truncations)
        return (observations, np.copy(self._rewards), np.copy(self._terminations), np.copy(self._truncations),
                infos)
