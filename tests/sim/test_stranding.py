"""A robot whose charge runs out on a leg strands where it stands, an obstacle, until its rescue
(docs/model.md, The battery and the docks), under A* and under PIBT, with exact figures on the open
8 x 5 floor of `tiny_warehouse` (d is the Manhattan distance, one dock at (0, 4)).

A tiny battery: 1 % a move, charged to 5 %, threshold 4 %, rescue after 20 steps. r0 stands at
(0, 3) with 5 % (full: it starts any task, heural.sim.episode.loop._next_job) and is given T0 (1, 3)
-> (7, 3), 7 moves: it has 5. r1, at (4, 0) with 50 %, is given T1 from (4, 3) at step 6.
"""

import numpy as np
import pytest

from heural.errors import ConfigError
from heural.planning.settings import Pibt
from heural.planning.validator import validate_episode
from heural.record import EpisodeWriter, Recorder, load_episode
from heural.record.schema import ROBOT_STATES
from heural.sim.episode.fleet import STRANDED
from heural.sim.episode.observer import Observer
from heural.sim.rules.battery import Battery
from heural.sim.rules.params import SimParams

BATTERY = Battery(discharge_per_move=1.0, threshold=4.0, charge_to=5.0, rescue_steps=20)
ROBOTS = [(0, 3, 5.0), (4, 0, 50.0)]
PLANNERS = {"astar": {}, "pibt": {"planner": Pibt()}}


class Trace(Observer):
    """Every step's (x, y), SOC and state per robot; the fleet's fields legal at every stop."""

    def __init__(self):
        self.xy, self.soc, self.state, self.t = [], [], [], 0

    def reset(self, wh):
        self.t = wh.t

    def advance(self, wh, events, until):
        assert wh.fleet.violations() == []
        cells, socs = wh.fleet.at(np.arange(self.t, until), wh.params.battery, wh.params.charging)
        self.xy += [[tuple(xy) for xy in wh.grid.xy[c].tolist()] for c in cells]
        self.soc += socs.tolist()
        self.state += [wh.fleet.state.tolist()] * (until - self.t)
        self.t = until


def play(tiny_warehouse, planner: str, tasks, log=None) -> tuple[dict, Trace]:
    wh = tiny_warehouse(SimParams(la=2, battery=BATTERY, **PLANNERS[planner]), tasks, ROBOTS, log)
    trace = Trace()
    wh.watch(trace)
    while wh.next_decision():
        wh.decide(0)
    return wh.summary(), trace


def column(trace: Trace, robot: int, steps: range, of: str = "xy") -> list:
    return [getattr(trace, of)[t][robot] for t in steps]


@pytest.mark.parametrize("planner", PLANNERS)
def test_a_robot_runs_flat_mid_aisle_strands_there_as_an_obstacle_and_is_rescued(tiny_warehouse, planner):
    # r0 picks T0 at 1 with 4 % and carries it along row 3: flat after 4 moves, on (5, 3) at 5. It
    # stands there, stranded, until its rescue at 25 charges it to the threshold (4 %); it delivers at
    # 27 with 2 %. r1 comes down column 4 to T1's origin (4, 3) at 9 and carries it to (6, 2) around r0,
    # over (4, 2) and (5, 2): d((4, 3), (6, 2)) = 3, no move lost.
    summary, trace = play(tiny_warehouse, planner, [(0, 1, 3, 7, 3), (6, 4, 3, 6, 2)])
    assert (summary["delivered"], summary["makespan"], summary["moves"]) == (2, 27, 13)
    assert (summary["strandings"], summary["stranded_steps"], summary["empty_moves"]) == (1, 20, 0)
    assert column(trace, 0, range(6)) == [(0, 3), (1, 3), (2, 3), (3, 3), (4, 3), (5, 3)]
    assert column(trace, 0, range(6), "soc") == [5.0, 4.0, 3.0, 2.0, 1.0, 0.0]
    stranded = range(5, 25)
    assert set(column(trace, 0, stranded)) == {(5, 3)}
    assert set(column(trace, 0, stranded, "state")) == {STRANDED}
    assert set(column(trace, 0, stranded, "soc")) == {0.0}
    assert (5, 3) not in column(trace, 1, stranded)
    assert column(trace, 1, range(8, 13)) == [(4, 2), (4, 3), (4, 2), (5, 2), (6, 2)]
    assert column(trace, 0, range(25, 28)) == [(5, 3), (6, 3), (7, 3)]
    assert column(trace, 0, range(25, 28), "soc") == [4.0, 3.0, 2.0]


def test_astar_plans_around_a_stranded_robot_and_a_rescued_one_around_the_robot_in_its_way(tiny_warehouse):
    # T1 now ends on (6, 3), right behind r0 on (5, 3): r1 goes around it, 4 moves for d = 2 (at 13).
    # Rescued at 25 with 4 %, r0 finds r1 idle on (6, 3) and takes the 4-move way round to (7, 3): it
    # delivers at 29 with 0 %, and strands there at once on its way to the dock.
    summary, trace = play(tiny_warehouse, "astar", [(0, 1, 3, 7, 3), (6, 4, 3, 6, 3)])
    assert (summary["delivered"], summary["makespan"]) == (2, 29)
    assert (summary["strandings"], summary["stranded_steps"], summary["empty_moves"]) == (2, 40, 0)
    assert column(trace, 1, range(9, 14)) == [(4, 3), (4, 2), (5, 2), (6, 2), (6, 3)]
    assert set(column(trace, 0, range(5, 25))) == {(5, 3)}
    assert column(trace, 0, range(25, 30)) == [(5, 3), (5, 2), (6, 2), (7, 2), (7, 3)]
    assert column(trace, 0, range(25, 30), "soc") == [4.0, 3.0, 2.0, 1.0, 0.0]
    assert trace.state[29][0] == STRANDED


@pytest.mark.parametrize("planner", PLANNERS)
def test_the_record_of_a_stranding_is_valid_and_names_it(tiny_warehouse, tmp_path, planner):
    path = tmp_path / "episode.mcap"
    with EpisodeWriter(path) as rec:
        rec.episode(config={}, seed=0, policy="fifo", layout="tiny", width=8, height=5, obstacles=[], docks=[[0, 4]],
                    stations=None)
        wh = tiny_warehouse(SimParams(la=2, battery=BATTERY, **PLANNERS[planner]),
                            [(0, 1, 3, 7, 3), (6, 4, 3, 6, 2)], ROBOTS, rec)
        while wh.next_decision():
            wh.decide(0)
    record = load_episode(path)
    assert validate_episode(record, wh.grid.passable, 2) == []
    states = record.robots.state[:, 0].tolist()
    assert [t for t, s in enumerate(states) if ROBOT_STATES[s] == "stranded"] == list(range(5, 25))
    assert record.robots.soc[5, 0] == 0.0 and record.robots.soc[25, 0] == 4.0


def test_the_rescue_takes_at_least_a_step():
    with pytest.raises(ConfigError, match=r"^battery.rescue_steps=0: allowed an integer >= 1$"):
        Battery(rescue_steps=0)


def test_pibt_strands_a_parked_robot_pushed_onto_its_last_move_and_pushes_it_no_further(tiny_warehouse):
    # r1 stands idle on (2, 3) with 1 %, in r0's way along row 3 with T0 (1, 3) -> (4, 3): pushed onto
    # (2, 2) at 2, it is flat there and strands (its rescue would end at 22, after the episode).
    wh = tiny_warehouse(SimParams(la=2, battery=BATTERY, planner=Pibt()), [(0, 1, 3, 4, 3)],
                        [(0, 3, 5.0), (2, 3, 1.0)])
    trace = Trace()
    wh.watch(trace)
    while wh.next_decision():
        wh.decide(0)
    summary = wh.summary()
    assert (summary["delivered"], summary["makespan"], summary["moves"]) == (1, 4, 5)
    assert (summary["strandings"], summary["stranded_steps"], summary["empty_moves"]) == (1, 20, 0)
    assert column(trace, 1, range(5)) == [(2, 3), (2, 3), (2, 2), (2, 2), (2, 2)]
    assert column(trace, 1, range(2, 5), "state") == [STRANDED] * 3
    assert column(trace, 0, range(5)) == [(0, 3), (1, 3), (2, 3), (3, 3), (4, 3)]
    assert int(wh.schedule.due[1]) == 22
