"""No policy knows how long the episode is: a view offers no task count, and PairNet and the
la_only rollout decide the same on two lists that differ only in tasks arriving after the
decisions compared (the same prefix, one list longer).

The tiny floor is the open 8 x 5 one of tests/conftest.py; the lists are 3 robots' with
charging, 15 tasks arriving by step 41, and the longer one adds 10 from step 200 on.
"""

import dataclasses

import numpy as np
import pytest
import torch

from heural.agent.pairnet import PairNet, observe_pairs
from heural.policies import make_policy
from heural.policies.settings import rule_options
from heural.sim.episode.view import DecisionView, WarehouseView
from heural.sim.rules.params import SimParams
from heural.sim.world.settings import UniformDataset

TASKS = [(0, 1, 1, 6, 3), (0, 7, 0, 2, 4), (1, 3, 2, 3, 0), (2, 5, 4, 0, 1), (4, 2, 3, 7, 3), (5, 6, 1, 1, 0),
         (9, 0, 2, 5, 2), (12, 4, 4, 4, 0), (15, 7, 2, 1, 3), (18, 2, 0, 6, 4), (30, 1, 3, 7, 1), (31, 5, 0, 0, 0),
         (32, 3, 4, 3, 1), (40, 6, 2, 2, 2), (41, 0, 1, 7, 4)]
LATER = [(200 + 10 * i, 1 + i % 6, i % 5, 7 - i % 6, 4 - i % 5) for i in range(10)]
ROBOTS = [(2, 2, 31.0), (5, 2, 32.0), (7, 4, 33.0)]
PARAMS = SimParams(la=3, charging=True)
# Decisions due before the first of LATER arrives.
BEFORE = LATER[0][0]


def test_a_view_offers_no_task_count(tiny_warehouse):
    assert "n_tasks" not in WarehouseView.__dataclass_fields__
    assert "n_tasks" not in DecisionView.__annotations__
    wh = tiny_warehouse(PARAMS, TASKS, ROBOTS)
    assert wh.next_decision()
    view = wh.view()
    assert not hasattr(view, "n_tasks")


def decisions_before(wh, decide) -> list:
    """`decide(view) -> (slot, what the decision read)` at every decision due before step BEFORE; what each read."""
    seen = []
    while wh.next_decision() and wh.t < BEFORE:
        view = wh.view()
        slot, read = decide(view)
        seen.append((wh.t, slot, read))
        wh.decide(slot, view)
    return seen


def same_on_both_lists(tiny_warehouse, decide_on) -> list:
    """What the policies `decide_on(warehouse)` builds read and chose on the short and the long list, checked equal."""
    runs = []
    for tasks in (TASKS, TASKS + LATER):
        wh = tiny_warehouse(PARAMS, tasks, ROBOTS)
        runs.append(decisions_before(wh, decide_on(wh)))
    short, long = runs
    assert len(short) == len(long) > 0
    for (t, slot, read), (t_long, slot_long, read_long) in zip(short, long):
        assert (t, slot) == (t_long, slot_long)
        for key in read:
            np.testing.assert_array_equal(read[key], read_long[key])
    return short


def test_pairnet_sees_and_chooses_the_same_on_a_longer_list(tiny_warehouse):
    torch.manual_seed(0)
    net = PairNet(hidden=8, head=4).inference()

    def decide_on(wh):
        def decide(view):
            obs = observe_pairs(view, 100.0)
            logits = net.logits(obs)
            return int(np.argmax(logits)), {**obs, "logits": logits}
        return decide

    seen = same_on_both_lists(tiny_warehouse, decide_on)
    # Decisions were taken at several points of the episode, some with a choice to make.
    assert len({t for t, _, _ in seen}) > 3 and any(read["real"].sum() > 1 for _, _, read in seen)


@pytest.mark.parametrize("samples", [1, 3])
def test_the_la_only_rollout_scores_the_same_on_a_longer_list(tiny_warehouse, samples):
    dataset = UniformDataset(name="tiny", low=0, high=40)

    def decide_on(wh):
        # Each list's own setup: its task count is there, for a policy that would read it.
        rollout = make_policy(rule_options("rollout", information="la_only", samples=samples, horizon=4),
                              wh.setup, dataset)
        rollout.reset(7)

        def decide(view):
            scores = rollout.scores(view)
            return int(np.argmin(scores)), {"scores": scores}
        return decide

    seen = same_on_both_lists(tiny_warehouse, decide_on)
    assert sum(len(set(read["scores"].tolist())) > 1 for _, _, read in seen) > 3
