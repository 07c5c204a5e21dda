"""The dock rules (heural.sim.rules.battery, DOCK_RULES; docs/model.md, The battery and the docks): the
booking each makes, the approach the `reserve` rule waits on, the robot on the dock getting out past it,
the reserve in the threshold test, and the docks' use, with exact figures on 8 x 5 floors (d the
Manhattan distance, one dock at (0, 4)). Battery 0.2 % a move (3.2 % a step on the dock), threshold
30 %, charge to 100 %; `reserve=0` where a test is about the queueing and not the margin."""

import numpy as np
import pandas as pd
import pytest

from heural.errors import ConfigError
from heural.planning.settings import Pibt
from heural.sim.episode import ledger
from heural.sim.episode.fleet import CHARGING, IDLE, TO_DOCK
from heural.sim.episode.observer import Observer
from heural.sim.episode.warehouse import Warehouse
from heural.sim.motion.queues import approaches
from heural.sim.rules.battery import Battery
from heural.sim.rules.params import SimParams
from heural.sim.setup import Setup
from heural.sim.world.datasets import Dataset
from heural.sim.world.distances import DistanceTable
from heural.sim.world.grid import Grid
from heural.sim.world.layout import Layout

# Two robots next to the dock each deliver a 2-move task at 2; T2 (7,0)->(7,4) would then take them
# below the threshold, so both charge (tests/sim/test_charging.py's dock queue, under both rules).
TASKS = [(0, 0, 2, 0, 3), (0, 1, 2, 1, 3), (0, 7, 0, 7, 4)]
ROBOTS = [(0, 1, 31.4), (1, 1, 31.2)]
PLANNERS = {"astar": {}, "pibt": {"planner": Pibt()}}


def floor(pocket: bool) -> tuple[Layout, DistanceTable]:
    """The open 8 x 5 floor, or with (1, 4) walled so that the dock's one way out is (0, 3)."""
    passable = np.ones((5, 8), bool)
    passable[4, 1] = not pocket
    grid = Grid.from_passable(passable)
    free = np.arange(grid.n_free, dtype=np.int32)
    dock = grid.index(0, 4)
    stations = free[free != dock]
    return Layout("pocket" if pocket else "open", grid, np.array([dock], dtype=np.int32), stations, stations, False,
                  np.ones(grid.n_free, bool)), DistanceTable(grid)


class Cells(Observer):
    """Where every robot stands at every step, as (x, y)."""

    def __init__(self):
        self.at = {}

    def advance(self, wh, events, until: int) -> None:
        steps = np.arange(wh.t, until)
        cells, _ = wh.fleet.at(steps, wh.params.battery, wh.params.charging)
        for t, row in zip(steps.tolist(), cells.tolist()):
            self.at[t] = [tuple(int(v) for v in wh.grid.xy[c]) for c in row]


def episode(rule: str, planner: str, pocket: bool = False, observer=None) -> Warehouse:
    layout, distances = floor(pocket)
    params = SimParams(la=3, battery=Battery(discharge_per_move=0.2, dock_rule=rule, reserve=0.0), **PLANNERS[planner])
    tasks = pd.DataFrame(TASKS, columns=["t_gen", "ox", "oy", "dx", "dy"], dtype=np.int64)
    tasks.insert(0, "task_id", np.arange(len(TASKS), dtype=np.int64))
    robots = pd.DataFrame({"robot": [0, 1], "x": [r[0] for r in ROBOTS], "y": [r[1] for r in ROBOTS],
                           "soc": [r[2] for r in ROBOTS]})
    wh = Warehouse(Setup(layout, distances, params, len(ROBOTS), len(TASKS)))
    wh.reset(Dataset(tasks, robots, {}), observer)
    return wh


def figures(wh: Warehouse) -> tuple:
    s = wh.summary()
    return s["makespan"], s["moves"], s["wait_steps"], s["charging_visits"], s["dock_use"], s["empty_moves"]


def bat(reserve: bool) -> np.ndarray:
    return np.array([0.2, 3.2, 30.0, 100.0, float(reserve)])


def test_by_the_reserve_rule_a_robot_books_the_dock_where_its_charge_begins_first_counting_its_trip():
    # At step 10 on cell 0 with 50 %: dock 0 is 12 moves away and free, dock 1 5 moves away and booked
    # until 20. By `queue` it would set off for dock 1 at 20 (there at 25), so dock 0 (there at 22)
    # wins: 47.6 % on arrival, ceil(52.4 / 3.2) = 17 steps, charged at 39. By `reserve` it sets off
    # at once and steps on dock 1 at 21, after the robot before it: 49 %, 16 steps, charged at 37.
    dock_rows = np.array([[12], [5]], dtype=np.int64)
    for reserve, (k, end) in ((False, (0, 39)), (True, (1, 37))):
        free_at = np.array([0, 20], dtype=np.int64)
        assert ledger.book_dock(dock_rows, free_at, 0, 50.0, 10, bat(reserve)) == (k, end)
        assert free_at.tolist() == [end if k == 0 else 0, end if k == 1 else 20]


def test_a_charge_that_begins_late_moves_the_docks_later_bookings_with_it():
    # Booked to end at 40; the dock's last booking ends at 60 (a robot after it).
    free_at = np.array([60], dtype=np.int64)
    ledger.docked(free_at, 0, 40, 45)
    assert free_at.tolist() == [65]
    # Early, with a robot booked after it: that robot's booking stands.
    ledger.docked(free_at, 0, 40, 35)
    assert free_at.tolist() == [65]
    # The dock's last booking: the dock is booked until the charge really ends, early or late.
    for end in (35, 47):
        free_at = np.array([40], dtype=np.int64)
        ledger.docked(free_at, 0, 40, end)
        assert free_at.tolist() == [end]


def test_a_docks_approach_is_its_free_neighbour_with_the_most_room():
    # Open floor: (0, 3) and (1, 4) have 3 free neighbours each, (0, 3) has the lower index; in the
    # pocket (0, 3) is the only one. The queue rule and a run without charging have none.
    for pocket in (False, True):
        layout, distances = floor(pocket)
        setup = Setup(layout, distances, SimParams(battery=Battery(dock_rule="reserve")), 2, 3)
        assert [tuple(layout.grid.xy[c].tolist()) for c in approaches(setup)] == [(0, 3)]
    layout, distances = floor(False)
    for params in (SimParams(), SimParams(battery=Battery(dock_rule="reserve"), charging=False)):
        assert approaches(Setup(layout, distances, params, 2, 3)).size == 0


@pytest.mark.parametrize("planner", PLANNERS)
def test_by_the_reserve_rule_the_next_robot_waits_on_the_approach_and_steps_on_as_the_dock_frees(planner):
    # r0 docks at 3 and charges till 25 under both rules. By `queue` r1 waits on (1,3) till then,
    # docks at 27 with 30.4 %: 22 steps, charged at 49. By `reserve` it heads for the approach (0,3)
    # at 2 and waits there: it steps on at 26, charged at 48. T2, decided at 2, sees both.
    for rule, (ends, on_dock, use) in (("queue", ([25, 49], 27, 0.875)), ("reserve", ([25, 48], 26, 0.9))):
        cells = Cells()
        wh = episode(rule, planner, observer=cells)
        for _ in range(3):
            assert wh.next_decision()
            if wh.metrics.decisions < 2:
                wh.decide(0)
        assert wh.t == 2 and wh.fleet.state.tolist() == [TO_DOCK, TO_DOCK]
        assert wh.view().estimates.t_exec[0].tolist() == ends
        wh.decide(0)
        assert not wh.next_decision()
        waits = (0, 3) if rule == "reserve" else (1, 3)
        assert all(cells.at[t][1] == waits for t in range(3, on_dock - 1))
        assert cells.at[on_dock][1] == (0, 4) and cells.at[on_dock - 1][1] != (0, 4)
        # Dock use: charges 3-25 and from the docking to the makespan (40), over 40 dock-steps.
        assert figures(wh) == (40, 22, 23 if rule == "queue" else 22, 2, use, 0)
        assert use == (22 + 40 - on_dock) / 40


@pytest.mark.parametrize("planner, expected", [("astar", (42, 26, 24, 2, 34 / 42, 0)), ("pibt", (40, 24, 22, 2, 0.85, 0))])
def test_the_robot_on_a_pocket_dock_gets_out_past_the_robot_waiting_on_its_approach(planner, expected):
    # (1,4) walled: the dock's one way out is the approach (0,3), where r1 waits while r0 charges (3-25).
    # A* sends the waiting r1 aside to let r0 out, PIBT pushes it; r1 docks at 27 (A*) or 28 (PIBT).
    # There the rule gains nothing over `queue` (r1 docks at 28 too) and A* pays 4 moves of asides.
    cells = Cells()
    wh = episode("reserve", planner, pocket=True, observer=cells)
    while wh.next_decision():
        wh.decide(0)
    assert all(cells.at[t][1] == (0, 3) for t in range(3, 26))
    assert figures(wh) == expected
    assert figures(episode_played("queue", planner)) == (40, 22, 24, 2, 0.85, 0)


def episode_played(rule: str, planner: str) -> Warehouse:
    wh = episode(rule, planner, pocket=True)
    while wh.next_decision():
        wh.decide(0)
    return wh


def test_the_reserve_rule_charges_while_a_trip_would_end_below_the_threshold_plus_its_reserve(tiny_warehouse):
    # 45 % and a 30-move trip at 0.2 % a move: it ends at 39 %, above the threshold (30) but below
    # 30 + 10; the queue rule keeps no reserve, whatever its `reserve` says.
    reserve, queue = (Battery(discharge_per_move=0.2, dock_rule=rule, reserve=10.0) for rule in ("reserve", "queue"))
    assert reserve.needs_charge(45.0, 30) and not queue.needs_charge(45.0, 30)
    assert (reserve.charge_below, queue.charge_below) == (40.0, 30.0)
    # In an episode (tests/sim/test_charging.py, the robot left idle), at 41 %: after T0 (40.6 %), T1 in
    # the LA would end at 38.0 %. The queue rule starts T1; the reserve rule charges first.
    tasks = [(0, 7, 1, 7, 2), (0, 0, 0, 0, 4)]
    states = {}
    for battery in (queue, reserve):
        wh = tiny_warehouse(SimParams(la=2, battery=battery), tasks, [(7, 0, 41.0)])
        seen = []
        while wh.next_decision():
            seen.append((wh.t, int(wh.fleet.state[0])))
            wh.decide(0)
        states[battery.dock_rule] = seen, wh.summary()["charging_visits"]
    assert states == {"queue": ([(0, IDLE), (2, IDLE)], 0), "reserve": ([(0, IDLE), (2, TO_DOCK)], 1)}


@pytest.mark.parametrize("kwargs, message", [
    ({"dock_rule": "fifo"}, "battery.dock_rule='fifo': expected one of queue, reserve"),
    ({"dock_rule": "reserve", "reserve": 70.0}, "battery.reserve=70: allowed a number in [0, charge_to - threshold = 70)"),
    ({"reserve": -1.0}, "battery.reserve=-1: allowed a number >= 0"),
])
def test_a_bad_dock_rule_or_reserve_is_one_line(kwargs, message):
    with pytest.raises(ConfigError) as err:
        Battery(**kwargs)
    assert str(err.value) == message


def test_by_the_reserve_rule_an_idle_robot_pushed_below_its_charging_level_goes_to_charge():
    # A corridor y = 1, x 0..7, with the dock at (0, 0) and a pocket at (0, 2) off its west end. r0
    # (full, at (1,1)) takes T0 (2,1)->(7,1); idle r1 (40.1 % at (4,1)) is in its way and PIBT pushes
    # it west, 5 moves to 39.1 %. By `queue` it stays idle where it lands (the pocket, above the
    # threshold); by `reserve` the first push takes it below 30 + 10 and it goes to the dock: it is
    # charging there when T0 is delivered (at 14, with 19 moves under both rules).
    passable = np.ones((3, 8), bool)
    passable[0, 1:] = passable[2, 1:] = False
    grid = Grid.from_passable(passable)
    free = np.arange(grid.n_free, dtype=np.int32)
    dock = grid.index(0, 0)
    layout = Layout("corridor", grid, np.array([dock], dtype=np.int32), free[free != dock], free[free != dock], False,
                    np.ones(grid.n_free, bool))
    distances = DistanceTable(grid)
    tasks = pd.DataFrame([(0, 0, 2, 1, 7, 1)], columns=["task_id", "t_gen", "ox", "oy", "dx", "dy"], dtype=np.int64)
    robots = pd.DataFrame({"robot": [0, 1], "x": [1, 4], "y": [1, 1], "soc": [100.0, 40.1]})
    ends = {}
    for rule in ("queue", "reserve"):
        params = SimParams(la=1, battery=Battery(discharge_per_move=0.2, dock_rule=rule), planner=Pibt())
        wh = Warehouse(Setup(layout, distances, params, 2, 1))
        wh.reset(Dataset(tasks, robots, {}))
        while wh.next_decision():
            wh.decide(0)
        s = wh.summary()
        ends[rule] = ((s["makespan"], s["moves"], s["charging_visits"]), tuple(grid.xy[wh.fleet.cell[1]].tolist()),
                      round(float(wh.fleet.soc[1]), 6), int(wh.fleet.state[1]))
    assert ends == {"queue": ((14, 19, 0), (0, 2), 39.1, IDLE), "reserve": ((14, 19, 1), (0, 0), 39.1, CHARGING)}


def test_a_top_up_takes_only_the_nearest_dock_where_the_charge_begins_on_arrival():
    # From cell 0 at step 10: dock 0 is 12 moves away, dock 1 5. Dock 1 booked until 20 is not free on
    # arrival (15) by either rule; booked until 14, by `reserve` the robot would step on at 15, as it
    # arrives, and by `queue` it would set off only at 14; booked past both arrivals, no dock is free.
    dock_rows = np.array([[12], [5]], dtype=np.int64)
    cases = {(0, 20): (0, 0), (0, 14): (0, 1), (30, 20): (-1, -1), (0, 0): (1, 1)}
    for (free_0, free_1), by_rule in cases.items():
        for reserve, expected in zip((False, True), by_rule):
            free_at = np.array([free_0, free_1], dtype=np.int64)
            assert ledger.top_up_dock(dock_rows, free_at, 0, 60.0, 10, np.append(bat(reserve), [300, 90.0])) == expected
            assert free_at.tolist() == [free_0, free_1]
    # At or above top_up (within SOC_EPS) it does not top up, wherever docks are free.
    free_at = np.zeros(2, dtype=np.int64)
    for soc in (90.0, 90.0 - 1e-10, 95.0):
        assert ledger.top_up_dock(dock_rows, free_at, 0, soc, 10, np.append(bat(True), [300, 90.0])) == -1


@pytest.mark.parametrize("planner", PLANNERS)
@pytest.mark.parametrize("rule", ["queue", "reserve"])
def test_below_top_up_a_robot_left_with_nothing_to_do_charges_at_a_free_dock(tiny_warehouse, planner, rule):
    # r0 (60 % at (7,0)) delivers T0 (6,0)->(4,0) at 3 with 59.4 %. With top_up 90 it goes to the dock
    # (8 moves, 57.8 %), charges ceil(42.2 / 3.2) = 14 steps (dock use 14 of 43 steps) and takes T1
    # (1,4)->(3,4) at 40 from the dock: 3 moves, delivered at 43 with 99.4 %. Without (top_up 0, or 50,
    # which 59.4 % is above) it stands at (4,0) until 40: 7 + 2 moves, delivered at 49 with 57.6 %.
    ends = {}
    for top_up in (0.0, 50.0, 90.0):
        params = SimParams(la=1, battery=Battery(discharge_per_move=0.2, dock_rule=rule, top_up=top_up),
                           **PLANNERS[planner])
        wh = tiny_warehouse(params, [(0, 6, 0, 4, 0), (40, 1, 4, 3, 4)], [(7, 0, 60.0)])
        while wh.next_decision():
            wh.decide(0)
        s = wh.summary()
        ends[top_up] = (s["makespan"], s["moves"], s["charging_visits"], round(s["dock_use"], 6),
                        round(float(wh.fleet.soc[0]), 6))
    assert ends == {0.0: (49, 12, 0, 0.0, 57.6), 50.0: (49, 12, 0, 0.0, 57.6),
                    90.0: (43, 14, 1, round(14 / 43, 6), 99.4)}


def test_a_top_up_level_above_charge_to_is_one_line():
    with pytest.raises(ConfigError) as err:
        Battery(top_up=101.0)
    assert str(err.value) == "battery.top_up=101: allowed a number in [0, charge_to=100]"
