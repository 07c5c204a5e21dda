"""The baselines' choices on hand-worked decisions, their tie rules, seeding, the registry and the config group.

The tiny floor is 8 x 5 (x 0..7, y 0..4) with no obstacles, so d is the Manhattan distance
and a lone robot's legs take exactly d steps.
"""

import numpy as np
import pytest

from heural.config import load_option, typed
from heural.errors import ConfigError
from heural.policies import POLICIES, RULES, Choice, Policy, make_policy
from heural.policies.settings import AgingRule, rule_options
from heural.sim.rules.dispatch import Estimates
from heural.sim.world.grid import Grid
from heural.sim.rules.params import SimParams
from heural.sim.rules.reward import RewardParams, step_costs
from heural.sim.episode.view import Robots, WarehouseView
from heural.sim.episode.warehouse import Warehouse




def rule(name, **keys):
    """Rule `name` built from its option, `keys` set and its defaults for the rest."""
    return make_policy(rule_options(name, **keys))


def first_view_three_tasks(tiny_warehouse):
    """t = 0, two idle robots, three tasks; every policy but fifo and greedy_cost prefers slot 2.

    r0 at (0, 0), r1 at (7, 4). completion = d(robot, o) + d(o, d):
      slot 0, (4,0)->(4,4): r0 4 + 4 = 8,   r1 7 + 4 = 11  -> r0, TRTO 4
      slot 1, (7,3)->(0,3): r0 10 + 7 = 17, r1 1 + 7 = 8   -> r1, TRTO 1
      slot 2, (2,1)->(3,1): r0 3 + 1 = 4,   r1 8 + 1 = 9   -> r0, TRTO 3
    bruteforce: the earliest completion, 4, slot 2. greedy_cost (t_exec = t_stamp = 0, no
    penalty, so the cost is TRTO): 4, 1, 3 -> slot 1.
    """
    wh = tiny_warehouse(SimParams(la=3, charging=False),
                        [(0, 4, 0, 4, 4), (0, 7, 3, 0, 3), (0, 2, 1, 3, 1)],
                        [(0, 0, 100.0), (7, 4, 100.0)])
    assert wh.next_decision()
    view = wh.view()
    assert (view.t, view.slots.tolist()) == (0, [0, 1, 2])
    np.testing.assert_array_equal(view.estimates.completion, [[8, 11], [17, 8], [4, 9]])
    return view


def aged_view(tiny_warehouse, t_threshold=6):
    """t = 8, one robot, LA ages 8, 5 and 2 against t_threshold 6.

    r0 at (0, 0) takes task 0 (0,1)->(7,1) at t = 0 and delivers it at (7, 1) at t = 8;
    meanwhile task 2 enters the LA at 3 and task 3 at 6 (no decision then: the one robot is
    busy). At t = 8, from (7, 1), with t_exec = 8:
      slot 0, task 1 (1,4)->(1,0), t_stamp 0: TRTO 9, completion 8 + 9 + 4 = 21, cost 9 + 0.75*8 + 25 = 40
      slot 1, task 2 (3,1)->(3,3), t_stamp 3: TRTO 4, completion 8 + 4 + 2 = 14, cost 4 + 0.75*5 = 7.75
      slot 2, task 3 (7,2)->(7,4), t_stamp 6: TRTO 1, completion 8 + 1 + 2 = 11, cost 1 + 0.75*2 = 2.5
    """
    params = SimParams(la=3, charging=False, reward=RewardParams(t_threshold=t_threshold))
    wh = tiny_warehouse(params, [(0, 0, 1, 7, 1), (0, 1, 4, 1, 0), (3, 3, 1, 3, 3), (6, 7, 2, 7, 4)],
                        [(0, 0, 100.0)])
    assert wh.next_decision()
    assert (wh.t, wh.view().slots.tolist()) == (0, [0, 1, 0])
    wh.decide(0)
    assert wh.next_decision()
    view = wh.view()
    assert (view.t, view.slots.tolist(), view.t_stamp.tolist()) == (8, [1, 2, 3], [0, 3, 6])
    est = view.estimates
    np.testing.assert_array_equal(est.completion[:, 0], [21, 14, 11])
    totals = [step_costs(est.trto[i, 0], est.t_exec[i, 0], view.t_stamp[i], view.t, view.params.reward)[3]
              for i in range(3)]
    assert totals == [40.0, 7.75, 2.5]
    return view


@pytest.mark.parametrize("name, slot", [("fifo", 0), ("lifo", 2), ("bruteforce", 2), ("greedy_cost", 1),
                                        ("bruteforce_aging", 2)])
def test_choice_at_t0(tiny_warehouse, name, slot):
    assert rule(name).choose(first_view_three_tasks(tiny_warehouse)) == Choice(slot)


@pytest.mark.parametrize("name, kwargs, slot", [
    ("fifo", {}, 0),
    ("lifo", {}, 2),
    ("bruteforce", {}, 2),
    ("greedy_cost", {}, 2),
    # window [4, 6]: only task 2 (age 5); task 1 (age 8) is already penalised.
    ("bruteforce_aging", {"lead": 2}, 1),
    # window [6, 6]: nobody is due, so bruteforce's slot 2.
    ("bruteforce_aging", {"lead": 0}, 2),
    # window [-4, 6]: tasks 2 (age 5) and 3 (age 2); the oldest is task 2.
    ("bruteforce_aging", {}, 1),
])
def test_choice_with_aged_tasks(tiny_warehouse, name, kwargs, slot):
    assert rule(name, **kwargs).choose(aged_view(tiny_warehouse)).slot == slot


def test_aging_counts_a_task_exactly_at_the_threshold_as_due(tiny_warehouse):
    # t_threshold 5: task 2's age 5 is at it, not past it (no penalty yet), so it is still due.
    assert rule("bruteforce_aging", lead=0).choose(aged_view(tiny_warehouse, t_threshold=5)).slot == 1


def hand_view(completion, t=0, t_stamp=None, trto=None, t_exec=None, la_size=None, params=SimParams()):
    """A real view with hand-set estimates, for the tie rules: K slots of tasks 0..K-1 on an 8 x 5 floor."""
    completion = np.asarray(completion, dtype=np.int64)
    k, n = completion.shape
    zeros = np.zeros((k, n), dtype=np.int64)
    est = Estimates(t_exec=zeros if t_exec is None else np.asarray(t_exec, dtype=np.int64), completion=completion,
                    start=zeros, trto=zeros if trto is None else np.asarray(trto, dtype=np.int64),
                    end_soc=np.full((k, n), 100.0), dock=zeros - 1, carry=np.ones(k, dtype=np.int64))
    stamps = np.zeros(k, dtype=np.int64) if t_stamp is None else np.asarray(t_stamp, dtype=np.int64)
    cells = np.arange(k, dtype=np.int64)
    robots = Robots(np.zeros(n, np.int64), np.zeros((n, 2), np.int64), np.full(n, 100.0), np.zeros(n, np.int64),
                    np.zeros(n, np.int64), np.full(n, 100.0))
    return WarehouseView(t=t, number=0, slots=cells, t_stamp=stamps, la_size=k if la_size is None else la_size,
                         origin=cells, dest=cells + 1, estimates=est, params=params,
                         grid=Grid.from_passable(np.ones((5, 8), bool)), _robots=lambda: robots)


def test_bruteforce_ties_go_to_the_lower_slot_then_the_lower_robot():
    assert rule("bruteforce").choose(hand_view([[9, 4], [4, 9]])).slot == 0
    assert rule("bruteforce").choose(hand_view([[9, 5], [4, 4], [4, 9]])).slot == 1


def test_greedy_cost_uses_select_robots_robot_and_ties_to_the_lower_slot():
    # Slot 0: select_robot picks robot 1 (completion 5), whose TRTO is 7, though robot 0's is 0.
    # Slots 1 and 2 go to robot 0 with TRTO 4 each: the tie goes to slot 1.
    view = hand_view([[6, 5], [5, 9], [5, 9]], trto=[[0, 7], [4, 0], [4, 0]])
    assert rule("greedy_cost").choose(view).slot == 1


def test_greedy_cost_charges_the_penalty_and_the_wait():
    # t = 80: slot 0 waited 80 > 75 (cost 0 + 0.75*80 + 25 = 85), slot 1 waited 10 (cost 60 + 0.75*10 = 67.5).
    view = hand_view([[1], [1]], t=80, t_stamp=[0, 70], trto=[[0], [60]], t_exec=[[80], [80]])
    assert rule("greedy_cost").choose(view).slot == 1


def test_aging_ties_go_to_the_lower_slot():
    view = hand_view([[9], [9], [1]], t=70, t_stamp=[5, 5, 69])
    assert rule("bruteforce_aging").choose(view).slot == 0


def test_lifo_takes_the_newest_real_task_not_a_copy():
    assert rule("lifo").choose(hand_view(np.zeros((5, 1)), la_size=2)).slot == 1


def test_random_is_uniform_and_seeded():
    view = hand_view(np.zeros((5, 2)))
    policy = rule("random")
    policy.reset(7)
    first = [policy.choose(view).slot for _ in range(200)]
    policy.reset(7)
    again = [policy.choose(view) for _ in range(200)]
    assert [c.slot for c in again] == first
    rng = np.random.default_rng(7)
    assert first == [int(rng.integers(5)) for _ in range(200)]
    assert set(first) == set(range(5))
    np.testing.assert_array_equal(again[0].probs, np.full(5, 0.2))
    policy.reset(8)
    assert [policy.choose(view).slot for _ in range(200)] != first


def drive(wh: Warehouse, policy: Policy, check=None) -> dict:
    while wh.next_decision():
        view = wh.view()
        choice = policy.choose(view)
        assert 0 <= choice.slot < len(view.slots)
        if check is not None:
            check(view, choice)
        wh.decide(choice.slot, view, choice.probs)
    return wh.summary()


TASKS = [(0, 1, 1, 6, 3), (0, 7, 0, 2, 4), (1, 3, 2, 3, 0), (2, 5, 4, 0, 1), (4, 2, 3, 7, 3), (5, 6, 1, 1, 0),
         (9, 0, 2, 5, 2), (12, 4, 4, 4, 0), (15, 7, 2, 1, 3), (18, 2, 0, 6, 4), (30, 1, 3, 7, 1), (31, 5, 0, 0, 0),
         (32, 3, 4, 3, 1), (40, 6, 2, 2, 2), (41, 0, 1, 7, 4)]
# Every robot is a few moves above the 30 % threshold, so charging runs need detours.
ROBOTS = [(2, 2, 31.0), (5, 2, 32.0), (7, 4, 33.0)]


@pytest.mark.parametrize("name", RULES)
@pytest.mark.parametrize("charging", [True, False])
def test_every_policy_delivers_every_task(tiny_warehouse, name, charging):
    policy = rule(name)
    policy.reset(0)
    summary = drive(tiny_warehouse(SimParams(la=3, charging=charging), TASKS, ROBOTS), policy)
    assert summary["delivered"] == summary["decisions"] == len(TASKS)
    assert (summary["charging_visits"] > 0) == charging


def test_greedy_cost_matches_the_step_cost_of_select_robots_robot_at_every_decision(tiny_warehouse):
    def check(view, choice):
        reward = view.params.reward
        est = view.estimates
        totals = [step_costs(est.trto[i, est.select_robot(i)], est.t_exec[i, est.select_robot(i)], view.t_stamp[i],
                             view.t, reward)[3] for i in range(len(view.slots))]
        assert choice.slot == int(np.argmin(totals))

    drive(tiny_warehouse(SimParams(la=3, charging=True), TASKS, ROBOTS), rule("greedy_cost"), check)


def test_an_option_of_a_users_own_is_refused_for_an_unknown_name_or_key():
    with pytest.raises(ConfigError, match=r"^policy.name='ppo2': allowed fifo, lifo, bruteforce, random, greedy_cost, "
                                          r"bruteforce_aging, rollout, rollout_tree, ppo, pairnet$"):
        typed("policy", {"name": "ppo2"})
    with pytest.raises(ConfigError, match=r"^policy fifo: unknown keys \['lead'\], missing keys \[\]; allowed keys name$"):
        typed("policy", {"name": "fifo", "lead": 3})
    assert typed("policy", {"name": "bruteforce_aging", "lead": 3}) == AgingRule(lead=3)
    with pytest.raises(ConfigError, match=r"policy.lead=-1 is out of range; allowed an integer >= 0"):
        AgingRule(lead=-1)
    with pytest.raises(ConfigError, match=r"^policy='ppo2' is unknown; allowed"):
        load_option("policy", "ppo2")


@pytest.mark.parametrize("name", RULES)
def test_each_rule_is_an_option_of_the_policy_group_that_builds_it(name):
    option = load_option("policy", name)
    assert option == rule_options(name)
    policy = make_policy(option)
    assert isinstance(policy, POLICIES[name]) and policy.name == name
