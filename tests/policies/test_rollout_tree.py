"""The tree planner (rollout_tree): never above the rollout's scores, a pinned episode on the tiny floor,
determinism, no look at later arrivals, bad keys, and the reference by its own name.

The tiny floor is 8 x 5 with no obstacles (tests/conftest.py tiny_warehouse); TASKS and ROBOTS are
the rollout tests' longer episode: 3 robots, charging, arrivals over 41 steps.
"""

import sys

import numpy as np
import pytest

from heural.config import load_option, typed
from heural.errors import ConfigError
from heural.policies import make_policy
from heural.policies.rollout_tree import RolloutTree
from heural.policies.settings import TreeConfig, rule_options
from heural.run import main
from heural.sim.rules.params import SimParams

from tests.policies.test_rollout import ROBOTS, TASKS, play

# TASKS up to t = 18, then five other tasks from t = 30 on: the same episode until t = 30.
OTHER_LATER = TASKS[:10] + [(30, 6, 4, 0, 0), (31, 0, 0, 7, 4), (32, 7, 0, 0, 4), (40, 1, 4, 6, 0), (41, 7, 3, 0, 1)]


def views(wh, policy):
    """Play the episode with `policy`, yielding each decision's view before it is taken."""
    while wh.next_decision():
        view = wh.view()
        yield view
        wh.decide(policy.choose(view).slot, view)


@pytest.mark.parametrize("information, lower", [("arrived", 5), ("full", 2)])
def test_a_deepened_score_is_never_above_the_rollouts_and_the_rest_are_the_rollouts(tiny_warehouse, information,
                                                                                   lower):
    """Both levels look horizon + 1 decisions ahead and the base's second choice is one the tree tries;
    of the episode's 15 decisions, `lower` have a slot the second level makes cheaper."""
    wh = tiny_warehouse(SimParams(la=3, charging=True), TASKS, ROBOTS)
    tree = make_policy(rule_options("rollout_tree", horizon=6, width=2, information=information))
    rollout = make_policy(rule_options("rollout", horizon=6, information=information))
    found = 0
    for view in views(wh, tree):
        deep, plain = tree.scores(view), rollout.scores(view)
        assert (deep <= plain).all()
        real = plain[:view.la_size]
        # Only the rollout's best two slots are deepened.
        others = ~np.isin(np.arange(view.la_size), np.argsort(real, kind="stable")[:2])
        assert (deep[:view.la_size][others] == real[others]).all()
        assert (deep[view.la_size:] == deep[0]).all()
        found += int((deep < plain).any())
    assert found == lower


@pytest.mark.parametrize("policy, keys, cost", [
    # On the tiny episode the tree finds the cheaper schedule the rollout of the same horizon misses.
    ("rollout_tree", {"horizon": 6, "width": 2}, 0.36575),
    ("rollout", {"horizon": 6}, 0.37025),
])
def test_pinned_cost_of_the_tiny_episode(tiny_warehouse, policy, keys, cost):
    wh = tiny_warehouse(SimParams(la=3, charging=True), TASKS, ROBOTS)
    play(wh, make_policy(rule_options(policy, **keys)))
    assert wh.summary()["delivered"] == len(TASKS) and wh.summary()["cost"] == cost


def test_the_same_seed_gives_the_same_episode(tiny_warehouse):
    runs = []
    for _ in range(2):
        wh = tiny_warehouse(SimParams(la=3, charging=True), TASKS, ROBOTS)
        tree = make_policy(rule_options("rollout_tree", base="random", horizon=3, width=2))
        tree.reset(7)
        runs.append((play(wh, tree), wh.summary()))
    assert runs[0] == runs[1]


def early_decisions(tiny_warehouse, tasks, information):
    """(t, slot) of the tree's decisions before t = 30, without charging."""
    wh = tiny_warehouse(SimParams(la=3, charging=False), tasks, ROBOTS)
    tree = make_policy(rule_options("rollout_tree", horizon=4, width=3, information=information))
    return [(view.t, tree.choose(view).slot) for view in views(wh, tree) if view.t < 30]


def test_the_online_tree_never_reads_a_later_arrival(tiny_warehouse):
    """Two episodes alike until t = 30: the online tree decides alike until then; the clairvoyant one,
    which knows the tasks of t >= 30, does not, so the episodes do tell a reader of the future apart."""
    arrived = [early_decisions(tiny_warehouse, tasks, "arrived") for tasks in (TASKS, OTHER_LATER)]
    assert arrived[0] == arrived[1] and len(arrived[0]) == 10
    full = [early_decisions(tiny_warehouse, tasks, "full") for tasks in (TASKS, OTHER_LATER)]
    assert full[0] != full[1]


@pytest.mark.parametrize("keys, message", [
    ({"width": 0}, "policy rollout_tree: policy.width=0 is out of range; allowed an integer >= 1"),
    ({"width": True}, "policy.width=True is out of range"),
    ({"horizon": 0}, "policy rollout_tree: policy.horizon=0 is out of range (the second level plays horizon - 1 "
                     "decisions); allowed an integer >= 1"),
    ({"horizon": 2.5}, "policy.horizon=2.5 is out of range"),
    ({"information": "la_only"}, "policy rollout_tree: policy.information='la_only' is not searched exactly; "
                                 "allowed arrived, full"),
    ({"base": "rollout"}, "policy.base='rollout' is not a rule"),
    ({"depth": 3}, "policy rollout_tree: unknown keys ['depth'], missing keys []; allowed keys base, horizon, "
                   "information, name, samples, width"),
])
def test_bad_keys_are_one_clear_config_error(keys, message):
    with pytest.raises(ConfigError) as err:
        make_policy(typed("policy", {"name": "rollout_tree", **keys}))
    assert message in str(err.value)


def test_a_bad_key_on_the_command_line_is_one_line_and_exit_code_2(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(sys, "argv", ["heural.run", "policy=rollout_tree", "policy.width=0", "tasks=20", "fleet=4",
                                      "eval.baselines=[]", f"hydra.run.dir={tmp_path / 'run'}"])
    with pytest.raises(SystemExit) as exit_:
        main()
    err = capsys.readouterr().err
    assert exit_.value.code == 2 and "Traceback" not in err
    assert err.splitlines() == ["error: policy rollout_tree: policy.width=0 is out of range; allowed an integer >= 1"]


def test_the_online_tree_and_the_reference_have_their_own_names():
    assert [RolloutTree(TreeConfig(information=mode)).name for mode in ("arrived", "full")] == \
        ["rollout_tree", "rollout_tree_full"]
    assert load_option("policy", "rollout_tree") == TreeConfig()
    assert load_option("policy", "rollout_tree_full") == TreeConfig(information="full", width=5)
