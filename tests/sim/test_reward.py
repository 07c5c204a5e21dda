"""Equation 1's figures (docs/model.md, Equation 1): TRTO, TTGT, the penalty, and the episode cost they sum to."""

import pytest

import numpy as np

from heural.sim.rules.battery import Battery
from heural.sim.rules import allocation
from heural.sim.rules.reward import RewardParams, StepCost, as_array, equation1, step_costs
from heural.sim.rules.params import SimParams
from heural.sim.episode.warehouse import Warehouse


def run(wh: Warehouse, slot=0) -> list:
    decisions = []
    while wh.next_decision():
        decisions.append(wh.decide(slot))
    return decisions


def step_cost(trto, t_exec, t_stamp, now, params):
    """(TRTO, TTGT, penalty, total) of one task by the compiled twin the simulator decides with."""
    return (float(trto), *allocation.step_figures(float(trto), float(t_exec), t_stamp, now, as_array(params)))


def test_step_cost_components_and_total():
    params = RewardParams()
    assert step_cost(trto=7, t_exec=130, t_stamp=40, now=100, params=params) == (7.0, 90.0, 0.0, 7 + 0.75 * 90)
    assert equation1(7, 90, 0.0, RewardParams(alpha=0.5, beta=2.0)) == 7 + 45
    assert equation1(7, 90, 25.0, RewardParams(alpha=0.5, beta=2.0)) == 7 + 45 + 50


def test_step_costs_on_arrays_are_the_compiled_twin_on_each():
    trto, t_exec, t_stamp = np.array([7, 0, 3]), np.array([130, 1000, 90]), np.array([40, 500, 10])
    params = RewardParams()
    arrays = step_costs(trto, t_exec, t_stamp, 100, params)
    for i in range(3):
        assert step_cost(trto[i], t_exec[i], t_stamp[i], 100, params) == tuple(float(a[i]) for a in arrays)
    assert arrays[2].tolist() == [0.0, 0.0, 25.0]


@pytest.mark.parametrize("waited, penalty", [(0, 0.0), (75, 0.0), (76, 25.0), (300, 25.0)])
def test_penalty_only_after_more_than_t_threshold_in_the_la(waited, penalty):
    # The wait that counts is now - t_stamp; the queue behind the robot (t_exec - now) does not.
    _, ttgt, paid, _ = step_cost(trto=0, t_exec=1000, t_stamp=500, now=500 + waited, params=RewardParams())
    assert paid == penalty
    assert ttgt == 500.0


def test_busy_robot_ttgt_counts_its_queue_and_trto_starts_at_its_last_destination(tiny_warehouse):
    """One robot at (0, 0), outstanding_per_robot 2, so the second task is given while it is busy.

    Task 0 (0,1)->(7,1) at t = 0: TRTO 1, TTGT 0, cost 1; delivered at 8.
    Task 1 (7,3)->(7,4) arrives at 2 and is decided at 2: the robot is free at 8 at (7,1), so
    TRTO d((7,1), (7,3)) = 2, TTGT 8 - 2 = 6, cost 2 + 0.75 * 6 = 6.5; delivered at 8 + 2 + 1 = 11.
    """
    wh = tiny_warehouse(SimParams(la=2, charging=False, outstanding_per_robot=2),
                        [(0, 0, 1, 7, 1), (2, 7, 3, 7, 4)], [(0, 0, 100.0)])
    first, second = run(wh)
    assert (first.t, first.cost) == (0, StepCost(1.0, 0.0, 0.0, 1.0))
    assert (second.t, second.cost) == (2, StepCost(2.0, 6.0, 0.0, 6.5))
    summary = wh.summary()
    assert (summary["makespan"], summary["cost"], summary["trto"], summary["ttgt"]) == (11, 0.0075, 0.003, 0.006)


@pytest.mark.parametrize("t_threshold, penalty", [(6, 0.0), (5, 25.0)])
def test_penalty_in_the_warehouse(tiny_warehouse, t_threshold, penalty):
    """As above with one outstanding task per robot: task 1 enters the LA at 2, is chosen at 8 (waited 6)."""
    params = SimParams(la=2, charging=False, reward=RewardParams(t_threshold=t_threshold))
    _, second = run(tiny_warehouse(params, [(0, 0, 1, 7, 1), (2, 7, 3, 7, 4)], [(0, 0, 100.0)]))
    assert (second.t, second.cost) == (8, StepCost(2.0, 6.0, penalty, 6.5 + penalty))


def test_charging_detour_trto_is_from_the_dock_and_ttgt_runs_to_the_end_of_the_charge(tiny_warehouse):
    # See test_dispatch (0.2 % a move): 31 % at (4,2), task (4,0)->(7,1): charged at the dock (0,4) at 28, 8 from there.
    params = SimParams(la=1, battery=Battery(discharge_per_move=0.2))
    (decision,) = run(tiny_warehouse(params, [(0, 4, 0, 7, 1)], [(4, 2, 31.0)]))
    assert decision.cost == StepCost(8.0, 28.0, 0.0, 8.0 + 0.75 * 28.0)


TASKS = [(0, 1, 1, 6, 3), (0, 7, 0, 2, 4), (1, 3, 2, 3, 0), (2, 5, 4, 0, 1), (4, 2, 3, 7, 3), (5, 6, 1, 1, 0),
         (9, 0, 2, 5, 2), (12, 4, 4, 4, 0), (15, 7, 2, 1, 3), (18, 2, 0, 6, 4), (30, 1, 3, 7, 1), (31, 5, 0, 0, 0)]


@pytest.mark.parametrize("charging", [True, False])
def test_episode_cost_is_the_sum_of_step_costs(tiny_warehouse, charging):
    wh = tiny_warehouse(SimParams(la=3, charging=charging), TASKS, [(2, 2, 31.0), (5, 2, 32.0), (7, 4, 33.0)])
    decisions = run(wh, slot=2)
    params = wh.params.reward
    for d in decisions:
        assert d.cost.total == d.cost.trto + params.alpha * d.cost.ttgt + params.beta * d.cost.penalty
    summary = wh.summary()
    assert len(decisions) == summary["decisions"] == len(TASKS)
    assert sum(d.cost.total for d in decisions) == pytest.approx(summary["cost"] * 1000, rel=1e-12)
    assert sum(d.cost.trto for d in decisions) == pytest.approx(summary["trto"] * 1000, rel=1e-12)
    assert sum(d.cost.ttgt for d in decisions) == pytest.approx(summary["ttgt"] * 1000, rel=1e-12)
    assert sum(d.cost.penalty for d in decisions) == pytest.approx(summary["penalty"] * 1000, rel=1e-12)
