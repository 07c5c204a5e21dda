"""PPO's hyperparameters: one dataclass, its defaults, and the range of each."""

from dataclasses import dataclass

from heural.checks import boolean, integer, number


@dataclass
class PPOConfig:
    """PPO's hyperparameters; defaults are the paper's where it gives one (docs/model.md, The agent), else CleanRL's."""

    # Discount per step: the paper.
    gamma: float = 0.99
    # GAE lambda: the paper.
    gae_lambda: float = 0.95
    # Adam learning rate: the paper.
    lr: float = 3e-4
    # Entropy bonus coefficient: the paper.
    ent_coef: float = 0.001
    # Value loss coefficient: the paper.
    vf_coef: float = 0.0002
    # Samples per minibatch: the paper.
    minibatch_size: int = 32
    # Clip range of the probability ratio: CleanRL's default, the PPO paper's 0.2.
    clip_coef: float = 0.2
    # Passes over each rollout: CleanRL default.
    update_epochs: int = 4
    # Sub-envs of the vector env: CleanRL default.
    num_envs: int = 4
    # Steps per sub-env per rollout: CleanRL default.
    num_steps: int = 128
    # Largest global gradient norm: CleanRL default.
    max_grad_norm: float = 0.5
    # Normalise advantages per minibatch: CleanRL default.
    norm_adv: bool = True
    # Decay lr linearly to 0 over the run's updates: off, the paper names a constant lr.
    anneal_lr: bool = False
    # Clip the value update around the rollout's values, as the policy's: CleanRL default.
    clip_vloss: bool = True
    # Stop an update's epochs once approx_kl exceeds this (None: never): CleanRL default.
    target_kl: float | None = None
    # Rewards are multiplied by this before they are stored: 1.0, the paper's raw reward.
    reward_scale: float = 1.0
    # Seed of action sampling, minibatch order and env resets: the run's seed.
    seed: int = 0

    def __post_init__(self):
        """Every value in range (heural.checks), named by the `trainer` config group's keys."""
        positive, fraction = (lambda v: v > 0, "> 0"), (lambda v: 0 <= v <= 1, "in [0, 1]")
        for key, (ok, allowed) in {"gamma": (lambda v: 0 < v <= 1, "in (0, 1]"), "gae_lambda": fraction,
                                   "lr": positive, "ent_coef": (lambda v: v >= 0, ">= 0"),
                                   "vf_coef": (lambda v: v >= 0, ">= 0"), "clip_coef": positive,
                                   "max_grad_norm": positive, "reward_scale": positive}.items():
            number(getattr(self, key), f"trainer.{key}", ok, allowed)
        for key in ("minibatch_size", "update_epochs", "num_envs", "num_steps"):
            integer(getattr(self, key), f"trainer.{key}", 1)
        integer(self.seed, "trainer.seed", 0)
        for key in ("norm_adv", "anneal_lr", "clip_vloss"):
            boolean(getattr(self, key), f"trainer.{key}")
        if self.target_kl is not None:
            number(self.target_kl, "trainer.target_kl", *positive)
