"""Imitation of the rollout: soft targets and the loss by hand, and a labelled episode that is the
teacher's own episode, with the teacher's scores at every decision it labels."""

import math

import numpy as np
import pytest
import torch

from heural.agent.imitation import imitation_loss, label_episode, soft_targets
from heural.agent.settings import PairSpec
from heural.policies import make_policy
from heural.sim.rules.params import SimParams
from heural.policies.settings import rule_options

# An episode on the tiny floor: 3 robots, charging, arrivals over 40 steps (as in the rollout tests).
TASKS = [(0, 1, 1, 6, 3), (0, 7, 0, 2, 4), (1, 3, 2, 3, 0), (2, 5, 4, 0, 1), (4, 2, 3, 7, 3), (5, 6, 1, 1, 0),
         (9, 0, 2, 5, 2), (12, 4, 4, 4, 0), (15, 7, 2, 1, 3), (18, 2, 0, 6, 4), (30, 1, 3, 7, 1), (31, 5, 0, 0, 0),
         (32, 3, 4, 3, 1), (40, 6, 2, 2, 2), (41, 0, 1, 7, 4)]
ROBOTS = [(2, 2, 31.0), (5, 2, 32.0), (7, 4, 33.0)]
# PairNet's observation with its defaults: time in units of 100 steps, every robot shown.
PAIRNET = PairSpec()


def test_soft_targets_are_a_softmax_of_minus_the_score_gap_and_copies_get_nothing():
    scores = torch.tensor([[0.0, 10.0, math.inf], [7.0, 5.0, 5.0]], dtype=torch.float64)
    e = math.exp(-1)
    np.testing.assert_allclose(soft_targets(scores, 10.0)[0].numpy(), [1 / (1 + e), e / (1 + e), 0], rtol=1e-6)
    np.testing.assert_allclose(soft_targets(scores, 10.0)[1].numpy(), [e ** 0.2 / (e ** 0.2 + 2), 1 / (e ** 0.2 + 2),
                                                                        1 / (e ** 0.2 + 2)], rtol=1e-6)
    # Temperature 0: the argmin, ties to the lower slot.
    np.testing.assert_array_equal(soft_targets(scores, 0.0).numpy(), [[1, 0, 0], [0, 1, 0]])


def test_the_loss_is_the_cross_entropy_and_stays_finite_beside_copies():
    logits = torch.tensor([[0.0, 0.0, -1e9], [math.log(3), 0.0, 0.0]])
    targets = torch.tensor([[1.0, 0.0, 0.0], [0.5, 0.5, 0.0]])
    # Row 0: -log(1/2); row 1: probabilities 3/5, 1/5, 1/5, so -(0.5 log 0.6 + 0.5 log 0.2).
    expected = (math.log(2) - 0.5 * (math.log(0.6) + math.log(0.2))) / 2
    assert imitation_loss(logits, targets).item() == pytest.approx(expected, rel=1e-6)


def play(wh, policy, teacher) -> list:
    """Run the episode with `policy`; the teacher's scores at each decision with two or more LA
    tasks (a view is valid only until its decision is taken), with that decision's LA size."""
    scored = []
    while wh.next_decision():
        view = wh.view()
        if view.la_size > 1:
            scored.append((teacher.scores(view)[:view.la_size], view.la_size))
        wh.decide(policy.choose(view).slot, view)
    return scored


def test_the_teacher_playing_labels_its_own_episode_with_its_scores(tiny_warehouse):
    params = SimParams(la=3, charging=True)
    teacher = make_policy(rule_options("rollout", base="bruteforce", horizon=3))
    labels, summary = label_episode(tiny_warehouse(params, TASKS, ROBOTS), teacher, None, PAIRNET, 1.0, seed=0)
    wh = tiny_warehouse(params, TASKS, ROBOTS)
    scored = play(wh, teacher, teacher)
    assert summary["cost"] == wh.summary()["cost"]
    assert len(labels) == len(scored) > 0
    for (expected, la_size), scores, real in zip(scored, labels.scores, labels.real):
        np.testing.assert_array_equal(scores[:la_size], expected)
        assert np.isinf(scores[la_size:]).all() and real.tolist() == [1] * la_size + [0] * (3 - la_size)
    assert labels.pairs.shape == (len(scored), 3, 3, 13) and labels.slots.shape == (len(scored), 3, 11)


def test_a_student_plays_its_own_episode_and_a_share_of_its_decisions_is_labelled(tiny_warehouse):
    params = SimParams(la=3, charging=True)
    teacher, student = make_policy(rule_options("rollout", base="bruteforce", horizon=3)), make_policy(rule_options("fifo"))
    every, _ = label_episode(tiny_warehouse(params, TASKS, ROBOTS), teacher, student, PAIRNET, 1.0, seed=0)
    some, summary = label_episode(tiny_warehouse(params, TASKS, ROBOTS), teacher, student, PAIRNET, 0.5, seed=0)
    wh = tiny_warehouse(params, TASKS, ROBOTS)
    scored = play(wh, student, teacher)
    assert summary["cost"] == wh.summary()["cost"]  # fifo's episode, whatever the teacher says
    assert len(every) == len(scored) and 0 < len(some) < len(every)
    # The labelled half are some of fifo's decisions, with the teacher's scores there.
    assert all(any(np.array_equal(s, e) for e in every.scores) for s in some.scores)
