"""Clipped PPO with GAE for any gymnasium vector env with a Discrete action space (docs/model.md, The agent).

It reads like CleanRL's ppo.py (https://github.com/vwxyzjn/cleanrl/blob/master/cleanrl/ppo.py)
top to bottom: config, rollout storage, collection, GAE, the minibatch update, the training
loop, checkpointing. The policy is any module with `forward(obs) -> (logits [B, A], value [B])`;
one forward pass serves all sub-envs of a step at once.

Autoreset. Gymnasium 1.x vector envs reset a sub-env on the step AFTER its episode ended
(`AutoresetMode.NEXT_STEP`, the default, https://farama.org/Vector-Autoreset-Mode): the step
that ends an episode returns its real last observation s_T with terminated or truncated set,
and the next `step()` ignores that sub-env's action, resets it and returns the first
observation of a new episode with reward 0 and both flags false. That step is no transition,
so the rollout keeps it with `valid` False: it is left out of the batch and of the episode
statistics, and since the step before it has `dones` 1, GAE does not reach across it either.
Its one use is the observation it was taken in, s_T: a *truncated* episode (a time limit, not
a terminal state) gets gamma * V(s_T) added to the reward of its last step, the usual
bootstrap for time limits (as in Stable-Baselines3); a terminated one gets nothing.
Other autoreset modes are refused.
"""

import copy
import math
from typing import Any, Callable

import gymnasium as gym
import numpy as np
import torch
from gymnasium.vector import AutoresetMode
from torch import Tensor, nn

from heural.rl.config import PPOConfig
from heural.rl.descent import adam_step, clip_grad_norm
from heural.rl.gae import compute_gae
from heural.rl.rng import global_rng_state, set_global_rng_state
from heural.rl.rollout import (Batch, Rollout, Running, explained_variance, log_probs, map_obs, obs_to_tensor,
                               sub_env_info)


class PPOTrainer:
    """Collects rollouts from `envs` with `policy` and trains it by clipped PPO.

    `obs_to_tensor` turns the vector env's batched observation into the policy's input.
    `total_updates` is the budget lr annealing spans; `train(total_steps)` sets it.
    """

    def __init__(
        self,
        policy: nn.Module,
        envs: gym.vector.VectorEnv,
        cfg: PPOConfig,
        obs_to_tensor: Callable[[Any], Tensor | dict[str, Tensor]] = obs_to_tensor,
        total_updates: int | None = None,
    ):
        if not isinstance(envs.single_action_space, gym.spaces.Discrete):
            raise ValueError(f"PPOTrainer needs a Discrete action space, got {envs.single_action_space}")
        if envs.num_envs != cfg.num_envs:
            raise ValueError(f"the vector env has {envs.num_envs} sub-envs, cfg.num_envs is {cfg.num_envs}")
        mode = envs.metadata.get("autoreset_mode", AutoresetMode.NEXT_STEP)
        if mode != AutoresetMode.NEXT_STEP:
            raise ValueError(f"PPOTrainer collects from NEXT_STEP autoreset vector envs, got {mode}")
        self.policy, self.envs, self.cfg, self.obs_to_tensor = policy, envs, cfg, obs_to_tensor
        # Adam's eps 1e-5 is CleanRL's (the PPO implementation-details study's) choice.
        # fused: one kernel for all parameters, which for a small network is most of the step's cost.
        self.optimizer = torch.optim.Adam(policy.parameters(), lr=cfg.lr, eps=1e-5, fused=True)
        # The parameters stay the same objects (load_state_dict copies into them): listed once, not
        # walked through the module tree again at every minibatch.
        self.parameters = list(policy.parameters())
        # The trainer's own randomness (actions, minibatch order), apart from torch's global RNG.
        self.rng = torch.Generator().manual_seed(cfg.seed)
        self.total_updates = total_updates
        self.update_count = 0
        self.global_step = 0
        self.running: Running | None = None

    @property
    def batch_size(self) -> int:
        """Env steps per rollout, autoreset steps included."""
        return self.cfg.num_envs * self.cfg.num_steps

    # ------------------------------------------------------------------------------------------
    # Rollout
    # ------------------------------------------------------------------------------------------

    def _reset_envs(self) -> None:
        """Fresh episodes in every sub-env, seeded by (seed, update count) so a resumed run is reproducible."""
        seed = int(np.random.SeedSequence([self.cfg.seed, self.update_count]).generate_state(1)[0])
        self.running = Running(self.envs.reset(seed=seed)[0], self.cfg.num_envs)

    def _bootstrap_truncated(self, rollout: Rollout, t: int, final_value: Tensor, truncated: np.ndarray) -> None:
        """Add gamma * V(s_T) to step t's reward in the sub-envs whose episode step t truncated."""
        rollout.rewards[t] += self.cfg.gamma * final_value * torch.as_tensor(truncated)

    def collect(self) -> Rollout:
        """num_steps steps of every sub-env with actions sampled from the policy.

        The policy runs in inference mode (no autograd bookkeeping: the same kernels, the same
        bits). Per step, only what the next step depends on is done: the step's tensors are kept
        in lists and stacked once, and the rewards, flags and truncation bootstraps kept in numpy
        and written once, by the same float32 operations, in the same order, element for element.
        The observations are kept as the vector env returns them, so it must return fresh ones
        at every step (gymnasium's `copy=True`, its default, and heural.rl.vector's).
        """
        cfg = self.cfg
        if self.running is None:
            self._reset_envs()
        run = self.running
        shape = (cfg.num_steps, cfg.num_envs)
        rewards, dones, valid = np.zeros(shape), np.zeros(shape, dtype=bool), np.ones(shape, dtype=bool)
        # (step, V(s_T), which sub-envs truncated with that step): applied after the rewards are scaled.
        bootstraps: list[tuple[int, Tensor, np.ndarray]] = []
        observations, actions, logprobs, values = [], [], [], []
        finished: list[tuple[float, int, dict]] = []
        for t in range(cfg.num_steps):
            obs = self.obs_to_tensor(run.next_obs)
            with torch.inference_mode():
                logits, value = self.policy(obs)
                logp = log_probs(logits)
                # Categorical(logits).sample() is this multinomial draw; here it takes the trainer's generator.
                action = torch.multinomial(logp.exp(), 1, generator=self.rng).squeeze(-1)
                logprobs.append(logp.gather(-1, action[:, None])[:, 0])
            # The sub-envs in autoreset were handed s_T of their truncated episode: V(s_T) is `value`
            # (with none truncated, the bootstrap would add zeros).
            if t > 0 and run.truncated.any():
                bootstraps.append((t - 1, value, run.truncated))
            valid[t] = step_valid = ~run.autoreset
            observations.append(obs)
            actions.append(action)
            values.append(value)

            run.next_obs, reward, terminated, truncated, infos = self.envs.step(action.numpy())
            done = np.logical_or(terminated, truncated)
            rewards[t], dones[t] = reward, done
            self.global_step += cfg.num_envs

            # Episode statistics, from the valid steps only.
            run.episode_return[step_valid] += reward[step_valid]
            run.episode_length[step_valid] += 1
            for e in np.flatnonzero(done & step_valid):
                finished.append((float(run.episode_return[e]), int(run.episode_length[e]), sub_env_info(infos, e)))
                run.episode_return[e], run.episode_length[e] = 0.0, 0
            run.autoreset = done
            run.truncated = np.logical_and(truncated, np.logical_not(terminated))

        with torch.inference_mode():
            _, last_value = self.policy(self.obs_to_tensor(run.next_obs))
        rollout = Rollout(
            obs=map_obs(lambda *steps: torch.stack(steps), *observations), actions=torch.stack(actions),
            logprobs=torch.stack(logprobs), rewards=cfg.reward_scale * torch.as_tensor(rewards, dtype=torch.float32),
            dones=torch.from_numpy(dones), values=torch.stack(values), valid=torch.from_numpy(valid),
            last_value=last_value.clone(), last_done=torch.as_tensor(run.autoreset),
            episode_returns=[f[0] for f in finished], episode_lengths=[f[1] for f in finished],
            episode_infos=[f[2] for f in finished])
        for t, final_value, truncated in bootstraps:
            self._bootstrap_truncated(rollout, t, final_value, truncated)
        self._bootstrap_truncated(rollout, cfg.num_steps - 1, last_value, run.truncated)
        return rollout

    # ------------------------------------------------------------------------------------------
    # GAE and the batch
    # ------------------------------------------------------------------------------------------

    def batch(self, rollout: Rollout) -> Batch:
        """GAE over the rollout (heural.rl.gae), then its valid steps flattened: what an update trains on."""
        advantages, returns = compute_gae(
            rollout.rewards, rollout.values, rollout.dones, rollout.last_value, rollout.last_done,
            self.cfg.gamma, self.cfg.gae_lambda,
        )
        valid = rollout.valid.reshape(-1)

        def flat(x: Tensor) -> Tensor:
            return x.reshape(-1, *x.shape[2:])[valid]

        return Batch(
            obs=map_obs(flat, rollout.obs),
            actions=flat(rollout.actions),
            logprobs=flat(rollout.logprobs),
            values=flat(rollout.values),
            advantages=flat(advantages),
            returns=flat(returns),
        )

    # ------------------------------------------------------------------------------------------
    # Update
    # ------------------------------------------------------------------------------------------

    def learning_rate(self) -> float:
        """The lr of the next update: cfg.lr, or with annealing cfg.lr * (1 - updates done / total_updates)."""
        if not self.cfg.anneal_lr:
            return self.cfg.lr
        if self.total_updates is None:
            raise ValueError("anneal_lr needs a budget: pass total_updates or call train(total_steps)")
        return self.cfg.lr * max(0.0, 1.0 - self.update_count / self.total_updates)

    def update(self, rollout: Rollout) -> dict[str, float]:
        """update_epochs passes of clipped PPO over the rollout's valid steps in shuffled minibatches.

        Returns the losses and diagnostics, averaged over the minibatches trained on:
        policy_loss, value_loss, entropy, approx_kl, clipfrac, and explained_variance of the
        rollout's values, with the lr used and the epochs run.
        """
        cfg = self.cfg
        lr = self.learning_rate()
        for group in self.optimizer.param_groups:
            group["lr"] = lr
        b = self.batch(rollout)
        n_samples = len(b.actions)

        keys = ("policy_loss", "value_loss", "entropy", "approx_kl", "clipfrac")
        # Each minibatch's figures stay tensors until the update ends: one conversion for all, not five per minibatch.
        figures: list[Tensor] = []
        epochs = 0
        for _ in range(cfg.update_epochs):
            epochs += 1
            b_order = torch.randperm(n_samples, generator=self.rng)
            # The epoch's shuffled batch gathered once; its minibatches are then slices (views) of it,
            # the very rows b_order[start : start + minibatch_size] picks.
            shuffled = Batch(*(map_obs(lambda x: x[b_order], field) for field in b))
            for start in range(0, n_samples, cfg.minibatch_size):
                mb = Batch(*(map_obs(lambda x: x[start : start + cfg.minibatch_size], field) for field in shuffled))
                approx_kl, mb_figures, loss = self.minibatch_loss(mb)
                for p in self.parameters:
                    p.grad = None
                loss.backward()
                clip_grad_norm([p.grad for p in self.parameters if p.grad is not None], cfg.max_grad_norm)
                adam_step(self.optimizer)
                figures.append(mb_figures)
            if cfg.target_kl is not None and approx_kl > cfg.target_kl:
                break

        self.update_count += 1
        sums = dict.fromkeys(keys, 0.0)
        for row in torch.stack(figures).tolist() if figures else []:
            for key, value in zip(keys, row):
                sums[key] += value
        stats = {key: total / max(len(figures), 1) for key, total in sums.items()}
        stats["explained_variance"] = explained_variance(b.values, b.returns)
        stats["lr"] = lr
        stats["epochs"] = epochs
        return stats

    def minibatch_loss(self, mb: Batch) -> tuple[Tensor, Tensor, Tensor]:
        """(approx_kl, the minibatch's figures [policy_loss, value_loss, entropy, approx_kl, clipfrac], the loss
        to descend) of one minibatch: CleanRL's clipped PPO objective."""
        cfg = self.cfg
        logits, mb_newvalue = self.policy(mb.obs)
        logp = log_probs(logits)
        mb_logratio = logp.gather(-1, mb.actions[:, None])[:, 0] - mb.logprobs
        mb_ratio = mb_logratio.exp()
        with torch.no_grad():
            # The k3 estimator of KL(old || new), http://joschu.net/blog/kl-approx.html
            approx_kl = ((mb_ratio - 1) - mb_logratio).mean()
            clipfrac = ((mb_ratio - 1.0).abs() > cfg.clip_coef).float().mean()

        mb_advantages = mb.advantages
        if cfg.norm_adv and len(mb_advantages) > 1:
            mb_advantages = (mb_advantages - mb_advantages.mean()) / (mb_advantages.std() + 1e-8)

        # Policy loss: the clipped surrogate, eq. 7 of https://arxiv.org/abs/1707.06347
        pg_loss1 = -mb_advantages * mb_ratio
        pg_loss2 = -mb_advantages * torch.clamp(mb_ratio, 1 - cfg.clip_coef, 1 + cfg.clip_coef)
        pg_loss = torch.max(pg_loss1, pg_loss2).mean()

        # Value loss, clipped around the rollout's values as CleanRL does
        v_loss_unclipped = (mb_newvalue - mb.returns) ** 2
        if cfg.clip_vloss:
            v_clipped = mb.values + torch.clamp(mb_newvalue - mb.values, -cfg.clip_coef, cfg.clip_coef)
            v_loss = 0.5 * torch.max(v_loss_unclipped, (v_clipped - mb.returns) ** 2).mean()
        else:
            v_loss = 0.5 * v_loss_unclipped.mean()

        # Entropy bonus
        entropy = -(logp.exp() * logp).sum(-1).mean()

        loss = pg_loss - cfg.ent_coef * entropy + cfg.vf_coef * v_loss
        figures = torch.stack([pg_loss.detach(), v_loss.detach(), entropy.detach(), approx_kl, clipfrac])
        return approx_kl, figures, loss

    # ------------------------------------------------------------------------------------------
    # Training loop
    # ------------------------------------------------------------------------------------------

    def train(self, total_steps: int, on_update: Callable[[dict], bool | None] | None = None) -> None:
        """collect() and update() until total_steps env steps, counted from the run's start, are done.

        A resumed trainer (load_state_dict) continues towards the same total. After every update
        `on_update(stats)` gets update()'s figures plus update, global_step, and the returns and
        lengths of the episodes finished in that rollout; if it returns True, training stops.
        """
        self.total_updates = math.ceil(total_steps / self.batch_size)
        while self.update_count < self.total_updates:
            rollout = self.collect()
            stats = self.update(rollout)
            stats.update(
                update=self.update_count,
                global_step=self.global_step,
                episode_returns=rollout.episode_returns,
                episode_lengths=rollout.episode_lengths,
                episode_infos=rollout.episode_infos,
            )
            if on_update is not None and on_update(stats):
                break

    # ------------------------------------------------------------------------------------------
    # Checkpointing
    # ------------------------------------------------------------------------------------------

    def state_dict(self) -> dict:
        """Everything a killed run needs to resume, loadable by torch.load(weights_only=True).

        The policy, the optimizer, the counters, the trainer's generator and torch's and
        numpy's global RNG states (the policy or the envs may draw from them). When every
        sub-env has `state_dict()`/`load_state_dict()`, the episodes under way too, with the
        observation they stand at and their running statistics, so that a resumed trainer
        continues them exactly; otherwise it starts fresh ones. It is called between
        rollouts, so no rollout is cut. It is a copy, which further training leaves as it is (so a
        sub-env's `state_dict()` must return a copy too).
        """
        state = {
            "policy": self.policy.state_dict(),
            "optimizer": self.optimizer.state_dict(),
            "update_count": self.update_count,
            "global_step": self.global_step,
            "total_updates": self.total_updates,
            "rng": self.rng.get_state(),
            "global_rng": global_rng_state(),
        }
        # The episodes are not copied again: Running.state_dict builds them afresh (the sub-envs'
        # state_dict() returns copies, as a checkpoint needs), and a deep copy of their tens of
        # thousands of numbers cost as much as a fifth of an update.
        return {**copy.deepcopy(state), "episodes": None if self.running is None else self.running.state_dict(self.envs)}

    def load_state_dict(self, state: dict) -> None:
        """Restore state_dict()'s figures and the episodes under way (module docstring). `state` is not changed."""
        self.policy.load_state_dict(state["policy"])
        # Adam would go on updating the moment tensors of `state` in place.
        self.optimizer.load_state_dict(copy.deepcopy(state["optimizer"]))
        self.update_count = state["update_count"]
        self.global_step = state["global_step"]
        self.total_updates = state["total_updates"]
        self.rng.set_state(state["rng"])
        set_global_rng_state(state["global_rng"])
        episodes = copy.deepcopy(state.get("episodes"))
        self.running = None if episodes is None else Running.restore(self.envs, episodes)
