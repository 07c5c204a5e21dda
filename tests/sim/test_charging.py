"""When a robot goes to charge (docs/model.md, The battery and the docks; docs/choices.md, "Battery calibration"), with exact
figures on the open 8 x 5 floor of `tiny_warehouse`: d is the Manhattan distance, one dock at (0,4).

Battery 0.2 % per move (3.2 % per step on the dock), threshold 30 %, charge to 100 %, unless a
test says otherwise.
"""

import pytest

from heural.sim.rules.battery import Battery
from heural.sim.episode.fleet import CHARGING, IDLE, TO_DOCK
from heural.sim.rules.params import SimParams

BATTERY = Battery(discharge_per_move=0.2)


def run_fifo(wh) -> list:
    """Play fifo to the end; per decision: (t, robot, its state, and the estimate of the chosen pair)."""
    seen = []
    while wh.next_decision():
        view = wh.view()
        est = view.estimates
        j = est.select_robot(0)
        seen.append((wh.t, j, int(wh.fleet.state[j]), int(est.dock[0, j]), int(est.t_exec[0, j]), int(est.trto[0, j])))
        wh.decide(0, view)
    return seen


# T0 (7,1)->(7,2) next to the robot, then T1 (0,0)->(0,4) waits in the LA: from (7,2) it is 9 moves
# to the origin and 4 to carry, 13 moves = 2.6 %.
TASKS = [(0, 7, 1, 7, 2), (0, 0, 0, 0, 4)]


def test_a_robot_left_idle_charges_when_a_task_in_the_la_would_take_it_below_the_threshold(tiny_warehouse):
    # 32 % at (7,0): T0 takes 2 moves (31.6 %), delivered at 2. T1 would end at 29.0 %, so the robot
    # sets off for the dock at once: 9 moves (29.8 %), there at 11, ceil(70.2 / 3.2) = 22 steps, charged
    # at 33. When T1 is decided at 2 the robot is already on its way: no detour left to estimate.
    wh = tiny_warehouse(SimParams(la=2, battery=BATTERY), TASKS, [(7, 0, 32.0)])
    seen = run_fifo(wh)
    assert seen == [(0, 0, IDLE, -1, 0, 1), (2, 0, TO_DOCK, -1, 33, 4)]
    summary = wh.summary()
    assert (summary["makespan"], summary["charging_visits"], summary["moves"]) == (41, 1, 19)


def test_a_robot_left_idle_stays_when_every_task_in_the_la_leaves_it_at_or_above_the_threshold(tiny_warehouse):
    # 40 % at (7,0): after T0 (39.6 %) T1 would end at 37.0 %: the robot stays and starts T1 at 2.
    wh = tiny_warehouse(SimParams(la=2, battery=BATTERY), TASKS, [(7, 0, 40.0)])
    seen = run_fifo(wh)
    assert seen == [(0, 0, IDLE, -1, 0, 1), (2, 0, IDLE, -1, 2, 9)]
    summary = wh.summary()
    assert (summary["makespan"], summary["charging_visits"], summary["moves"]) == (15, 0, 15)
    assert wh.fleet.soc[0] == pytest.approx(37.0)


def test_a_robot_waiting_for_its_dock_is_estimated_from_the_end_of_its_charge(tiny_warehouse):
    # Two robots next to the one dock each deliver a 2-move task at 2; T2 (7,0)->(7,4) would then take
    # them below the threshold. r0 (31.0 % at (0,3), T2 14 moves away) books the dock first: there at
    # 3 with 30.8 %, ceil(69.2 / 3.2) = 22 steps, charged at 25. r1 (30.8 % at (1,3)) queues behind it
    # and waits there: it sets off at 25, docks at 27 with 30.4 %, 22 steps, charged at 49. T2, decided
    # at 2, sees r1 free at 49 on the dock, not at (1,3) now.
    tasks = [(0, 0, 2, 0, 3), (0, 1, 2, 1, 3), (0, 7, 0, 7, 4)]
    wh = tiny_warehouse(SimParams(la=3, battery=BATTERY), tasks, [(0, 1, 31.4), (1, 1, 31.2)])
    assert wh.next_decision() and wh.t == 0
    wh.decide(0)
    assert wh.next_decision() and wh.t == 0
    wh.decide(0)
    assert wh.next_decision() and wh.t == 2
    assert (wh.fleet.state.tolist(), wh.fleet.waiting.tolist()) == ([TO_DOCK, TO_DOCK], [False, True])
    est = wh.view().estimates
    assert est.t_exec[0].tolist() == [25, 49] and est.dock[0].tolist() == [-1, -1]


def test_a_full_robot_left_idle_is_not_sent_back_to_the_dock(tiny_warehouse):
    # At 5 % a move even a full robot on the dock would end T3 (7,0)->(7,4), 11 + 4 moves, at 25 %:
    # charging cannot help, so it waits on the dock for a decision instead of charging again.
    battery = Battery(discharge_per_move=5.0)
    tasks = [(0, 1, 4, 0, 3), (0, 7, 0, 7, 3), (0, 7, 1, 7, 4), (0, 7, 0, 7, 4)]
    wh = tiny_warehouse(SimParams(la=2, battery=battery), tasks, [(2, 4, 70.0), (7, 2, 100.0)])
    states = []
    while wh.next_decision():
        states.append((wh.t, int(wh.fleet.state[0]), round(float(wh.fleet.soc[0]), 6)))
        wh.decide(0)
    assert wh.summary()["delivered"] == 4
    assert (5, IDLE, 100.0) in states
    assert CHARGING not in [s for t, s, _ in states if t >= 5]
