"""Imitation of the rollout planner: episodes labelled with its cost to go, and the loss that learns from them.

The teacher is `policy=rollout` (heural.policies.rollout): at a decision it forks the
episode for every LA task and scores each slot by its cost to go. `label_episode` plays one
episode and records, at the decisions it labels, PairNet's input and those scores. Who
plays is DAgger's choice: the teacher itself (its choice is the argmin of the scores, so
each of its decisions is labelled), or the student, whose visited states the teacher
labels (Ross et al. 2011, "A Reduction of Imitation Learning and Structured Prediction to
No-Regret Online Learning"), so that it learns to recover from its own mistakes.

The scores carry more than their argmax: how much worse each other slot is. `soft_targets`
turns them into the distribution softmax(-(score - min) / temperature) over the real slots,
which `imitation_loss` fits by cross-entropy.
"""

from dataclasses import dataclass

import numpy as np
import torch
from torch import Tensor

from heural.agent.pairnet import PAIR_FEATURES, SLOT_FEATURES
from heural.agent.settings import PairSpec
from heural.policies.base import Policy
from heural.policies.rollout import Rollout
from heural.sim.episode.warehouse import Warehouse

KEYS = ("pairs", "slots", "real", "scores")


@dataclass
class Labels:
    """Labelled decisions: PairNet's inputs and the teacher's score per slot (copies: +inf)."""

    pairs: np.ndarray   # float32 [M, K, N, 13]: N robots, or the robots shown (PairSpec.robots_per_task)
    slots: np.ndarray   # float32 [M, K, 11]
    real: np.ndarray    # float32 [M, K]
    scores: np.ndarray  # float64 [M, K]

    def __len__(self) -> int:
        return len(self.scores)

    @staticmethod
    def join(parts: list["Labels"]) -> "Labels":
        return Labels(*(np.concatenate([getattr(p, key) for p in parts]) for key in KEYS))


def label_episode(wh: Warehouse, teacher: Rollout, student: Policy | None, spec: PairSpec,
                  label_share: float, seed: int) -> tuple[Labels, dict]:
    """Play the episode `wh` was reset on and label its decisions with the teacher's scores; returns
    the labels and the episode's summary.

    The student plays when given, and each decision with two or more LA tasks is labelled with
    probability `label_share`; without a student the teacher plays and labels every such
    decision. `seed` seeds both (the teacher's la_only draws) and the label draws. The inputs
    are PairNet's observation under `spec`.
    """
    rows_shown = spec.rows(wh.n)
    teacher.reset(seed)
    if student is not None:
        student.reset(seed)
    draw = np.random.default_rng(seed)
    rows = []
    while wh.next_decision():
        view = wh.view()
        if view.la_size > 1 and (student is None or draw.random() < label_share):
            obs = spec.observe(view, rows_shown)
            rows.append((obs, np.where(obs["real"] > 0, teacher.scores(view), np.inf)))
            slot = int(np.argmin(rows[-1][1]))
        else:
            slot = 0
        if student is not None:
            slot = student.choose(view).slot
        wh.decide(slot, view)
    k, n = wh.params.la, rows_shown
    columns = {"pairs": ((k, n, PAIR_FEATURES), np.float32), "slots": ((k, SLOT_FEATURES), np.float32),
               "real": ((k,), np.float32)}
    labels = Labels(*(np.stack([obs[key] for obs, _ in rows]) if rows else np.empty((0, *shape), dtype)
                      for key, (shape, dtype) in columns.items()),
                    np.stack([scores for _, scores in rows]) if rows else np.empty((0, k)))
    return labels, wh.summary()


def soft_targets(scores: Tensor, temperature: float) -> Tensor:
    """softmax(-(score - min) / temperature) per row over the finite scores; temperature 0 is the argmin, one-hot."""
    if temperature == 0:
        return torch.nn.functional.one_hot(scores.argmin(dim=-1), scores.shape[-1]).to(torch.float32)
    return torch.softmax(-(scores - scores.min(dim=-1, keepdim=True).values) / temperature, dim=-1).to(torch.float32)


def imitation_loss(logits: Tensor, targets: Tensor) -> Tensor:
    """Cross-entropy of the policy's softmax(logits) against the target distribution, mean over the batch.

    Copies of slot 0 have logit -1e9 and target 0; their term is 0 x (-1e9 - logsumexp), kept
    finite by masking it out.
    """
    log_probs = torch.log_softmax(logits, dim=-1)
    return -(torch.where(targets > 0, targets * log_probs, 0.0)).sum(dim=-1).mean()
