"""Rollout storage for PPO: what one collection holds, and the flattened batch an update trains on.

Arrays are named by shape as in CleanRL: a Rollout holds [num_steps, num_envs] tensors, a
Batch the flattened valid samples (`b_` in the update, `mb_` for a minibatch).
"""

import itertools
from dataclasses import dataclass
from typing import Callable, NamedTuple

import numpy as np
import torch
from torch import Tensor


def map_obs(fn: Callable, *obs):
    """fn applied to an observation tensor, or key by key to a dict of them."""
    if isinstance(obs[0], dict):
        return {key: fn(*(o[key] for o in obs)) for key in obs[0]}
    return fn(*obs)


def sub_env_info(infos: dict, e: int) -> dict:
    """Sub-env e's entries of a vector env's info dict (gymnasium keeps a `_key` mask per key)."""
    out = {}
    for key, value in infos.items():
        if key.startswith("_") or not infos.get(f"_{key}", np.ones(e + 1, bool))[e]:
            continue
        out[key] = sub_env_info(value, e) if isinstance(value, dict) else value[e].item()
    return out


def obs_to_tensor(obs) -> Tensor | dict[str, Tensor]:
    """A vector env's batched observation (an array, or a dict of arrays) as tensors; floats as float32."""

    def convert(x):
        x = torch.as_tensor(np.asarray(x))
        return x.float() if x.is_floating_point() else x

    return map_obs(convert, obs)


@dataclass
class Rollout:
    """One collection: [num_steps, num_envs] tensors, step t of sub-env e at [t, e].

    `obs` (a tensor [T, E, ...] or a dict of them) is the observation the action was taken
    in; `values` its value and `logprobs` the action's log-probability, both at collection
    time; `dones[t]` marks an episode that ended with step t; `valid` is False on the
    autoreset steps, which are no transitions (module docstring). `rewards` are the env's,
    plus gamma * V(s_T) on the last step of a truncated episode. `last_value` and
    `last_done` [E] are of the state the rollout stopped in, for GAE. Episodes finished
    during the collection have their return, length and last info in `episode_returns`,
    `episode_lengths` and `episode_infos`.
    """

    obs: Tensor | dict[str, Tensor]
    actions: Tensor
    logprobs: Tensor
    rewards: Tensor
    dones: Tensor
    values: Tensor
    valid: Tensor
    last_value: Tensor
    last_done: Tensor
    episode_returns: list[float]
    episode_lengths: list[int]
    episode_infos: list[dict]


class Batch(NamedTuple):
    """The flattened valid samples of a rollout that an update trains on (`b_` arrays, one row each)."""

    obs: Tensor | dict[str, Tensor]
    actions: Tensor
    logprobs: Tensor
    values: Tensor
    advantages: Tensor
    returns: Tensor


def explained_variance(values: Tensor, returns: Tensor) -> float:
    """1 - Var(returns - values) / Var(returns): 1 for a perfect critic, 0 for a constant one (nan if Var is 0)."""
    var_returns = returns.var()
    return float("nan") if var_returns == 0 else float(1.0 - (returns - values).var() / var_returns)


def log_probs(logits: Tensor) -> Tensor:
    """Log-probabilities of a categorical distribution over the last axis (torch's Categorical, without
    its per-call checks: this runs for every step and every minibatch)."""
    return logits - logits.logsumexp(dim=-1, keepdim=True)


class Running:
    """The sub-envs' episodes under way between two rollouts: the observation they stand at,
    which of them the vector env resets on its next step (NEXT_STEP autoreset), which ended by
    truncation (bootstrapped from V(s_T)), and each episode's return and length so far."""

    def __init__(self, next_obs, num_envs: int):
        self.next_obs = next_obs
        self.autoreset = np.zeros(num_envs, dtype=bool)
        self.truncated = np.zeros(num_envs, dtype=bool)
        self.episode_return = np.zeros(num_envs)
        self.episode_length = np.zeros(num_envs, dtype=np.int64)

    def state_dict(self, envs) -> dict | None:
        """These figures and every sub-env's own state, or None when a sub-env cannot be saved
        (then a resumed trainer starts fresh episodes)."""
        sub_envs = _savable(envs)
        if sub_envs is None:
            return None
        # next_obs cloned: obs_to_tensor shares its memory, and the state is a copy.
        return {"envs": [packed(e.state_dict()) for e in sub_envs],
                "next_obs": map_obs(torch.clone, obs_to_tensor(self.next_obs)),
                "autoreset": self.autoreset.tolist(), "truncated": self.truncated.tolist(),
                "episode_return": self.episode_return.tolist(), "episode_length": self.episode_length.tolist()}

    @classmethod
    def restore(cls, envs, state: dict) -> "Running | None":
        """The episodes of `state` continued in `envs` (None if its sub-envs cannot be restored)."""
        sub_envs = _savable(envs)
        if sub_envs is None:
            return None
        for env, env_state in zip(sub_envs, state["envs"]):
            env.load_state_dict(unpacked(env_state))
        run = cls(map_obs(lambda x: x.numpy().copy(), state["next_obs"]), len(sub_envs))
        run.autoreset = np.array(state["autoreset"], dtype=bool)
        run.truncated = np.array(state["truncated"], dtype=bool)
        run.episode_return = np.array(state["episode_return"], dtype=np.float64)
        run.episode_length = np.array(state["episode_length"], dtype=np.int64)
        # The vector env keeps which sub-envs it resets on its next step in this field
        # (gymnasium's SyncVectorEnv): it must agree with ours.
        envs._autoreset_envs = run.autoreset.copy()
        return run


# The arrays a list of Python bools, ints or floats alone becomes, which list back to the same values.
_KINDS = {np.dtype(np.bool_): bool, np.dtype(np.int64): int, np.dtype(np.float64): float}


def packed(state):
    """A sub-env's state (plain lists and numbers) with each list of numbers as a tensor: torch.save
    pickles a list element by element, a Python call each, which for a warehouse's episode (some
    40,000 numbers) cost more than the rest of the update; a tensor is one block of bytes."""
    if isinstance(state, dict):
        return {key: packed(value) for key, value in state.items()}
    if not isinstance(state, list):
        return state
    tensor = _block(state)
    return [packed(value) for value in state] if tensor is None else tensor


def _block(values: list) -> Tensor | None:
    """`values` as a tensor if they are a (nested) block of Python numbers of one type, else None: a list
    mixing ints and floats, or bools and ints, or of ints beyond int64, would not list back the same."""
    try:
        array = np.array(values)
    except ValueError:  # ragged
        return None
    kind = _KINDS.get(array.dtype)
    items = values
    for _ in range(array.ndim - 1):
        items = itertools.chain.from_iterable(items)
    if kind is None or set(map(type, items)) != {kind}:
        return None
    return torch.from_numpy(array)


def unpacked(state):
    """`packed`'s inverse: its tensors as the lists they were (a checkpoint saved before packing passes through)."""
    if isinstance(state, dict):
        return {key: unpacked(value) for key, value in state.items()}
    if isinstance(state, list):
        return [unpacked(value) for value in state]
    return state.tolist() if isinstance(state, Tensor) else state


def _savable(envs) -> list | None:
    """The sub-envs of a vector env, if every one has state_dict()/load_state_dict()."""
    sub_envs = getattr(envs, "envs", None)
    if sub_envs is None or not all(hasattr(e, "state_dict") and hasattr(e, "load_state_dict") for e in sub_envs):
        return None
    return sub_envs
