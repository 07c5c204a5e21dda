"""Completion estimates and select_robot (docs/model.md, select_robot), with exact figures on an open 8 x 5 floor.

On the open floor d is the Manhattan distance. Battery: 0.2 % per move (round figures by
hand; the default is 0.15), charging 16 x 0.2 = 3.2 % per step, threshold 30 %, charge to 100 %.
"""

import numpy as np
import pytest

from heural.sim.rules.battery import Battery
from heural.sim.rules.dispatch import Dispatcher
from heural.sim.world.distances import DistanceTable
from heural.sim.world.grid import Grid
from heural.sim.episode.fleet import RobotState
from heural.sim.rules.params import SimParams

GRID = Grid.from_passable(np.ones((5, 8), bool))
DIST = DistanceTable(GRID)
BATTERY = Battery(discharge_per_move=0.2)


def c(x, y) -> int:
    return GRID.index(x, y)


def estimate(task, robots, now=0, docks=((0, 4),), dock_free_at=None, charging=True):
    """Estimates for one task ((ox, oy), (dx, dy)) and robots [((x, y), free_at, soc), ...]."""
    dispatcher = Dispatcher(DIST, np.array([c(*k) for k in docks]), BATTERY, charging)
    (o, d) = task
    free_at = np.array([r[1] for r in robots], dtype=np.int64)
    end_cell = np.array([c(*r[0]) for r in robots], dtype=np.int64)
    end_soc = np.array([r[2] for r in robots], dtype=np.float64)
    booked = np.zeros(len(docks), dtype=np.int64) if dock_free_at is None else np.array(dock_free_at, dtype=np.int64)
    return dispatcher.estimate(np.array([c(*o)]), np.array([DIST.d(c(*o), c(*d))]), now, free_at, end_cell, end_soc,
                               booked)


def test_a_busy_robot_that_frees_up_nearby_beats_an_idle_far_one():
    # Task (6,0)->(6,4), carry 4. r0 busy until 5 at (7,0): 5 + 1 + 4 = 10. r1 idle at (0,4): 0 + 10 + 4 = 14.
    est = estimate(((6, 0), (6, 4)), [((7, 0), 5, 100.0), ((0, 4), 0, 100.0)])
    assert est.completion.tolist() == [[10, 14]]
    assert est.t_exec.tolist() == [[5, 0]] and est.trto.tolist() == [[1, 10]]
    assert est.start.tolist() == [[c(7, 0), c(0, 4)]] and est.dock.tolist() == [[-1, -1]]
    assert est.select_robot(0) == 0


def test_t_exec_is_now_for_a_robot_free_before_now():
    est = estimate(((6, 0), (6, 4)), [((7, 0), 3, 100.0)], now=7)
    assert (est.t_exec[0, 0], est.completion[0, 0]) == (7, 12)


def test_ties_go_to_the_lower_robot_id():
    # Task (3,2)->(4,2): robots at (3,0) and (3,4) both finish at 2 + 1 = 3.
    assert estimate(((3, 2), (4, 2)), [((3, 0), 0, 100.0), ((3, 4), 0, 100.0)]).select_robot(0) == 0
    assert estimate(((3, 2), (4, 2)), [((3, 4), 0, 100.0), ((3, 0), 0, 100.0)]).select_robot(0) == 0
    assert estimate(((3, 2), (4, 2)), [((0, 0), 0, 100.0), ((3, 4), 0, 100.0)]).select_robot(0) == 1


def test_a_trip_that_ends_exactly_at_the_threshold_needs_no_charge():
    # From (4,2): 2 to (4,0), 3 to (7,0): 31 - 5 * 0.2 = 30.0, at the threshold.
    est = estimate(((4, 0), (7, 0)), [((4, 2), 0, 31.0)])
    assert (est.dock[0, 0], est.completion[0, 0], est.end_soc[0, 0]) == (-1, 5, 30.0)


def test_charging_detour_exact_figures():
    # From (4,2): 2 to (4,0), 4 to (7,1): 31 - 6 * 0.2 = 29.8 < 30, so a detour via the dock (0,4):
    # 6 moves there (SOC 29.8), ceil((100 - 29.8) / 3.2) = ceil(21.94) = 22 steps of charge, so
    # t_exec = 0 + 6 + 22 = 28; then d((0,4), (4,0)) = 8 and 4 more: completion 40, SOC 100 - 12 * 0.2.
    est = estimate(((4, 0), (7, 1)), [((4, 2), 0, 31.0)])
    assert est.dock.tolist() == [[0]] and est.start.tolist() == [[c(0, 4)]]
    assert (est.t_exec[0, 0], est.trto[0, 0], est.completion[0, 0]) == (28, 8, 40)
    assert est.end_soc[0, 0] == pytest.approx(97.6)


def test_charging_detour_starts_after_the_robots_queue_and_the_docks_booking():
    # Busy until 10: at the dock at 16, charged at 38, done at 50.
    assert estimate(((4, 0), (7, 1)), [((4, 2), 10, 31.0)]).completion[0, 0] == 50
    # Dock booked until 20: the robot sets off when the dock frees (the episode loop's dock
    # queue), arrives at 26, charges 26..48, done at 60.
    assert estimate(((4, 0), (7, 1)), [((4, 2), 0, 31.0)], dock_free_at=[20]).completion[0, 0] == 60


def test_charging_detour_takes_the_dock_where_charging_starts_earliest():
    docks = ((0, 4), (7, 4))
    # Both free: (7,4) is nearer (5 moves, SOC 30.0): charged at 5 + ceil(70 / 3.2) = 5 + 22 = 27,
    # then d((7,4), (4,0)) = 7 and 4 more: 38.
    est = estimate(((4, 0), (7, 1)), [((4, 2), 0, 31.0)], docks=docks)
    assert (est.dock[0, 0], est.t_exec[0, 0], est.trto[0, 0], est.completion[0, 0]) == (1, 27, 7, 38)
    # (7,4) booked until 30 (charging from 35), (0,4) from 6: the farther dock wins (charged at 28, done at 40).
    est = estimate(((4, 0), (7, 1)), [((4, 2), 0, 31.0)], docks=docks, dock_free_at=[0, 30])
    assert (est.dock[0, 0], est.completion[0, 0]) == (0, 40)
    # (7,4) booked until 1: both start charging at 6; the tie goes to the nearer dock, (7,4):
    # charged at 6 + 22 = 28, done at 39.
    est = estimate(((4, 0), (7, 1)), [((4, 2), 0, 31.0)], docks=docks, dock_free_at=[0, 1])
    assert (est.dock[0, 0], est.completion[0, 0]) == (1, 39)


def test_a_detoured_near_robot_loses_to_a_far_full_one():
    # r0 at (4,1), 1 move from the origin, but 30.5 - 5 * 0.2 = 29.5 < 30: 7 moves to (0,4)
    # (SOC 29.1), ceil(70.9 / 3.2) = 23 steps, t_exec 30, then 8 + 4: 42. r1 at (0,2), full:
    # 6 + 4 = 10. Without charging r0 would win with 5.
    est = estimate(((4, 0), (7, 1)), [((4, 1), 0, 30.5), ((0, 2), 0, 100.0)])
    assert est.completion.tolist() == [[42, 10]] and est.dock.tolist() == [[0, -1]]
    assert est.select_robot(0) == 1
    est = estimate(((4, 0), (7, 1)), [((4, 1), 0, 30.5), ((0, 2), 0, 100.0)], charging=False)
    assert est.completion.tolist() == [[5, 10]] and est.select_robot(0) == 0


def test_exact_threshold_survives_floating_point():
    # 32.8 % with 14 moves ends at exactly 30.0 %, which the charging rule allows ("at or above": docs/model.md, The battery and the docks).
    assert not BATTERY.needs_charge(32.8, 14)
    est = estimate(((7, 0), (0, 0)), [((0, 0), 0, 32.8)])
    assert est.dock[0, 0] == -1


def test_the_warehouse_runs_the_detour_it_estimated(tiny_warehouse):
    """One robot at (4,2) with 31 % and the detour task above: it docks, charges, delivers at 40."""
    wh = tiny_warehouse(SimParams(la=1, charging=True, battery=BATTERY), [(0, 4, 0, 7, 1)], [(4, 2, 31.0)])
    assert wh.next_decision()
    decision = wh.decide(0)
    assert (decision.robot, decision.cost.trto, decision.cost.ttgt) == (0, 8.0, 28.0)
    assert not wh.next_decision()
    summary = wh.summary()
    assert (summary["makespan"], summary["charging_visits"], summary["moves"]) == (40, 1, 18)
    assert wh.fleet.soc[0] == pytest.approx(97.6)


def test_a_robot_on_its_way_aside_is_estimated_from_where_it_goes(tiny_warehouse):
    """r0 at (2,0) takes (2,1)->(3,0) at t = 0; r1 parks on (3,0) and is sent aside when r0 plans
    its carry leg at t = 1, the step task 1 (7,4)->(6,4) arrives and is decided."""
    wh = tiny_warehouse(SimParams(la=1, charging=False), [(0, 2, 1, 3, 0), (1, 7, 4, 6, 4)], [(2, 0), (3, 0)])
    assert wh.next_decision()
    wh.decide(0)
    assert wh.next_decision() and wh.t == 1
    assert wh.fleet.state[1] == RobotState.ASIDE
    t_end, end_cell, _ = wh.fleet.leg_end(1)
    est = wh.view().estimates
    assert est.start[0, 1] == end_cell and est.t_exec[0, 1] == t_end
