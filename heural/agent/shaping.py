"""Reward shaping for training: the waiting in the look-ahead charged as it accrues.

Equation 1 charges a task's wait (TTGT = t_exec - t_stamp) only when the task is chosen,
often hundreds of decisions after the wait began, further than gamma 0.99 sees
(docs/model.md, Equation 1). `AccruedWaiting` charges, at every decision, alpha x the
waiting that every task in the LA has accrued since the previous decision, and for the
chosen task the rest of its TTGT (its robot's queue, t_exec - now). TRTO and the penalty
stay where equation 1 puts them. Over an episode every task is charged exactly t_exec - t_stamp, so the shaped
return equals the paper's return; only the timing of the charge changes. The tables always
report equation 1's cost.
"""

import gymnasium as gym
import numpy as np

from heural.sim.rules.reward import equation1


class AccruedWaiting(gym.Wrapper):
    """A WarehouseEnv whose reward charges LA waiting decision by decision (module docstring)."""

    def reset(self, **kwargs):
        self._last_t = 0
        return self.env.reset(**kwargs)

    def state_dict(self) -> dict:
        return {"env": self.env.unwrapped.state_dict(), "last_t": self._last_t}

    def load_state_dict(self, state: dict) -> None:
        self.env.unwrapped.load_state_dict(state["env"])
        self._last_t = state["last_t"]

    def step(self, action):
        view = self.env.unwrapped.view
        t, reward = view.t, view.params.reward
        in_la = view.t_stamp[:view.la_size]
        accrued = int((t - np.maximum(in_la, self._last_t)).sum())
        chosen_stamp = int(view.t_stamp[int(action)])
        obs, _, terminated, truncated, info = self.env.step(action)
        queue = info["ttgt"] - (t - chosen_stamp)
        self._last_t = t
        return obs, -equation1(info["trto"], accrued + queue, info["penalty"], reward), terminated, truncated, info
