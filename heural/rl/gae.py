"""Generalized advantage estimation, GAE(lambda), as a pure function on a [T, E] rollout."""

import numpy as np
import torch


def compute_gae(rewards, values, dones, last_value, last_done, gamma: float, lam: float):
    """(advantages, returns), both [T, E], of Schulman et al. 2016, https://arxiv.org/abs/1506.02438.

    Convention: `rewards[t]`, `values[t]` and `dones[t]` belong to step t of each of E envs;
    `values[t]` is V(s_t), the value of the state the action of step t was taken in, and
    `dones[t]` is 1 when the episode ENDED with step t, so nothing is bootstrapped across it:

        delta_t = rewards[t] + gamma * (1 - dones[t]) * V(s_{t+1}) - values[t]
        A_t     = delta_t + gamma * lam * (1 - dones[t]) * A_{t+1}
        returns = A + values

    V(s_{t+1}) is `values[t + 1]`, and for the last step `last_value` [E], the value of the
    state the rollout stopped in. `last_done` [E] is 1 when that state does not continue the
    last step (its episode ended there); a step is cut when `dones[T - 1]` or `last_done`
    is 1, so a caller whose last step already has `dones[T - 1] = 1` may pass zeros or the
    same flags. lam = 1 gives Monte Carlo returns minus values (bootstrapped from
    `last_value` at the rollout's end), lam = 0 the one-step TD errors.

    Works on numpy arrays or torch tensors alike (dones bool or 0/1); the results have
    the dtype of `values`.
    """
    is_torch = isinstance(values, torch.Tensor)
    values = values if is_torch else np.asarray(values)

    def as_float(x):
        return torch.as_tensor(x).to(values.dtype) if is_torch else np.asarray(x).astype(values.dtype)

    advantages = torch.zeros_like(values) if is_torch else np.zeros_like(values)
    rewards, not_done = as_float(rewards), 1.0 - as_float(dones)
    last_not_done = not_done[-1] * (1.0 - as_float(last_done))

    n_steps = values.shape[0]
    gae = 0.0
    for t in reversed(range(n_steps)):
        if t == n_steps - 1:
            next_value, next_not_done = as_float(last_value), last_not_done
        else:
            next_value, next_not_done = values[t + 1], not_done[t]
        delta = rewards[t] + gamma * next_not_done * next_value - values[t]
        gae = delta + gamma * lam * next_not_done * gae
        advantages[t] = gae
    return advantages, advantages + values
