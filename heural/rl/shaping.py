"""Reward shaping for training: the waiting in the look-ahead charged as it accrues.

Equation 1 charges a task's wait (TTGT = t_exec - t_stamp) only when the task is chosen,
often hundreds of decisions after the wait began, further than gamma 0.99 sees (SPEC
section 4). `AccruedWaiting` charges, at every decision, alpha x the waiting that every
task in the LA has accrued since the previous decision, and for the chosen task the rest
of its TTGT (its robot's queue, t_exec - now). TRTO and the penalty stay where equation 1
puts them. Over an episode every task is charged exactly t_exec - t_stamp, so the shaped
return equals the paper's return; only the timing of the charge changes. The tables always
report equation 1's cost.
"""

import gymnasium as gym


class AccruedWaiting(gym.Wrapper):
    """A WarehouseEnv whose reward charges LA waiting decision by decision (module docstring)."""

    def reset(self, **kwargs):
        self._last_t = 0
        return self.env.reset(**kwargs)

    def step(self, action):
        wh = self.env.unwrapped.warehouse
        t, alpha = wh.t, wh.params.reward.alpha
        stamps = wh.la.t_stamp
        accrued = sum(t - max(stamps[task], self._last_t) for task in wh.la.tasks)
        chosen_stamp = stamps[wh.la.slots()[int(action)]]
        obs, _, terminated, truncated, info = self.env.step(action)
        queue = info["ttgt"] - (t - chosen_stamp)
        reward = -(info["trto"] + alpha * (accrued + queue) + wh.params.reward.beta * info["penalty"])
        self._last_t = t
        return obs, reward, terminated, truncated, info
