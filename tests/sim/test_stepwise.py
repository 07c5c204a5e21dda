"""PIBT in the simulator (heural.sim.motion.stepwise, `planner=pibt`).

The goal and dock queues, parking, loading and charging on the open 8 x 5 floor of
`tiny_warehouse`, with figures worked by hand (d is the Manhattan distance, one dock at
(0, 4)); in every case here each robot has one nearest next cell, so no tie-break decides and
the figures hold for every seed. Then Stuck as "no progress", the fleet's fields at every
step, and forks and saved episodes that continue to the bit on the Moving AI warehouse map.
"""

import io

import numpy as np
import pytest
import torch

from heural.build import build, list_seed
from heural.config import load_option
from heural.planning.validator import validate_trace
from heural.policies.baselines import Random
from heural.sim.rules.battery import Battery
from heural.sim.world.datasets import generate
from heural.sim.world.distances import DistanceTable
from heural.sim.episode.events import PLAN, TASK_EVENTS
from heural.sim.episode.fleet import CHARGING, IDLE, TO_DOCK
from heural.sim.world.grid import Grid
from heural.sim.world.layout import Layout
from heural.sim.motion.protocol import Stuck
from heural.sim.episode.observer import Observer
from heural.planning.settings import Pibt
from heural.sim.rules.params import SimParams
from heural.sim.episode.warehouse import Warehouse
from tests.conftest import warehouse_on

SEEDS = range(3)


def pibt(seed: int = Pibt.seed, swap: bool = Pibt.swap, stuck_bound: int = Pibt.stuck_bound, **params) -> SimParams:
    return SimParams(planner=Pibt(seed=seed, swap=swap, stuck_bound=stuck_bound), **params)


def play(wh: Warehouse, until: int | None = None) -> dict:
    """fifo (slot 0) until `until` decisions are taken or the episode ends; the summary."""
    while (until is None or wh.metrics.decisions < until) and wh.next_decision():
        wh.decide(0)
    return wh.summary()


def figures(summary: dict) -> tuple:
    return summary["makespan"], summary["moves"], summary["wait_steps"], summary["delivered"]


class Trace(Observer):
    """Every step's cells and SOC (Fleet.at, as the recorder reads them), every task event, every step
    the fleet's fields are legal."""

    def __init__(self):
        self.frames, self.events, self.t, self.wh = [], [], 0, None

    def reset(self, wh):
        if self.wh is not None:  # a fork takes over: the events its original logged since its last advance
            self._take(self.wh.log.drain())
        self.wh, self.t = wh, wh.t

    def _take(self, events):
        rows = events.rows[events.rows["kind"] < PLAN]
        self.events += [(t, task, TASK_EVENTS[kind], robot) for t, task, kind, robot in
                        zip(*(rows[name].tolist() for name in ("t", "task", "kind", "robot")))]

    def advance(self, wh, events, until):
        self._take(events)
        assert wh.fleet.violations() == []
        cells, socs = wh.fleet.at(np.arange(self.t, until), wh.params.battery, wh.params.charging)
        self.frames += [(c.tolist(), s.tolist()) for c, s in zip(cells, socs)]
        self.t = until


# ----------------------------------------------------------------- the tiny floor
@pytest.mark.parametrize("seed", SEEDS)
def test_a_robot_whose_origin_another_heads_for_waits_for_it_where_it_stands(tiny_warehouse, seed):
    # T0 (3,0)->(3,4) goes to r0 at (2,0), T1 (3,0)->(5,4) to r1 at (4,0), both 1 move from the
    # origin. r0 owns it, so r1 queues, parked. r0 is there at 1 and frees it: r1 heads there at
    # 1 and steps in as r0 steps out, at 2. r0 delivers at 1 + 4 = 5, r1 at 2 + 2 + 4 = 8.
    # Moves 5 + 7; r1 waited one step.
    wh = tiny_warehouse(pibt(seed, la=2, charging=False), [(0, 3, 0, 3, 4), (0, 3, 0, 5, 4)], [(2, 0), (4, 0)])
    play(wh, 2)
    assert wh.fleet.waiting.tolist() == [False, True]
    queued = {cell: wh.traffic.queues.waiting_for(cell) for cell in range(wh.grid.n_free)}
    assert {cell: robots for cell, robots in queued.items() if robots} == {wh.grid.index(3, 0): [1]}
    assert figures(play(wh)) == (8, 12, 1, 2)


@pytest.mark.parametrize("seed", SEEDS)
def test_a_parked_robot_pushed_aside_pays_the_move_and_is_free_where_it_lands(tiny_warehouse, seed):
    # r0 carries T0 (0,0)->(7,0) along row 0; idle r1 on (3,0) is in its way. Pushed, r1 takes the
    # cell farthest from r0's goal among those next to its own, (3,1), as r0 steps onto (3,0):
    # r0 loses no step (makespan 7), r1 pays one move (80 - 0.2 %) and stays there, free.
    wh = tiny_warehouse(pibt(seed, la=1, battery=Battery(discharge_per_move=0.2)), [(0, 0, 0, 7, 0)],
                        [(0, 0), (3, 0, 80.0)])
    assert figures(play(wh)) == (7, 8, 0, 1)
    assert wh.grid.xy[wh.fleet.cell].tolist() == [[7, 0], [3, 1]]
    assert wh.fleet.soc.tolist() == pytest.approx([100 - 7 * 0.2, 79.8])
    assert (wh.ledger.end_cell[1], wh.ledger.end_soc[1]) == (wh.grid.index(3, 1), pytest.approx(79.8))


@pytest.mark.parametrize("seed", SEEDS)
def test_a_robot_loading_is_fixed_and_the_next_one_waits_for_the_cell(tiny_warehouse, seed):
    # service_steps 3. r0 from (0,0): at the origin (0,1) at 1, loads to 4, along row 1 to (7,1) at
    # 11, unloads to 14. r1 from (0,2), given T1 from the same origin, waits till r0 has loaded (4),
    # steps in at 5, loads to 8, reaches (5,1) at 13 behind r0, unloads to 16. Waits: 4 x 3
    # loading steps and r1's 4 steps for the cell.
    wh = tiny_warehouse(pibt(seed, la=2, charging=False, service_steps=3), [(0, 0, 1, 7, 1), (0, 0, 1, 5, 1)],
                        [(0, 0), (0, 2)])
    summary = play(wh)
    assert figures(summary) == (16, 14, 16, 2)
    assert summary["latency_mean"] == (14 + 16) / 2


@pytest.mark.parametrize("seed", SEEDS)
def test_the_second_robot_for_the_dock_waits_where_it_stands_until_the_first_has_charged(tiny_warehouse, seed):
    # As in test_charging: r0 (31.0 % at (0,3) after T0) books the dock at 2, is there at 3 with
    # 30.8 % and charges 22 steps, to 25; r1 (30.8 % at (1,3)) queues behind it, parked, and sets
    # off at 25. T2 (7,0)->(7,4) goes to r0, free at 25 on the dock: 11 + 4 moves, delivered at 40.
    # r1 docks at 27 (30.4 %) and is still charging then.
    tasks = [(0, 0, 2, 0, 3), (0, 1, 2, 1, 3), (0, 7, 0, 7, 4)]
    wh = tiny_warehouse(pibt(seed, la=3, battery=Battery(discharge_per_move=0.2)), tasks, [(0, 1, 31.4), (1, 1, 31.2)])
    play(wh, 2)
    assert wh.next_decision() and wh.t == 2
    assert (wh.fleet.state.tolist(), wh.fleet.waiting.tolist()) == ([TO_DOCK, TO_DOCK], [False, True])
    assert wh.view().estimates.t_exec[0].tolist() == [25, 49]
    summary = play(wh)
    assert figures(summary) == (40, 2 + 1 + 15 + 2 + 2, 23, 3) and summary["charging_visits"] == 2
    assert wh.fleet.state.tolist() == [IDLE, CHARGING] and int(wh.fleet.charge_start[1]) == 27
    assert wh.fleet.soc.tolist() == pytest.approx([100 - 15 * 0.2, 30.4])


def test_the_tiny_floor_trace_is_valid_and_legal_at_every_step(tiny_warehouse):
    rng = np.random.default_rng(5)
    xy = rng.integers(0, [8, 5, 8, 5], size=(60, 4))
    tasks = [(int(t), *cells) for t, cells in zip(np.sort(rng.integers(0, 80, 60)), xy.tolist())
             if cells[:2] != cells[2:] and [0, 4] not in (cells[:2], cells[2:])]
    robots = [(x, y, 31.0 + 9 * x) for x, y in [(1, 0), (3, 1), (5, 2), (7, 3), (2, 4), (6, 0)]]
    trace = Trace()
    wh = tiny_warehouse(pibt(0, la=3, battery=Battery(discharge_per_move=0.5)), tasks, robots)
    wh.watch(trace)
    summary = play(wh)
    assert summary["delivered"] == len(tasks) and summary["charging_visits"] > 0 and summary["empty_moves"] == 0
    cells = np.array([c for c, _ in trace.frames])
    assert len(cells) == summary["makespan"] + 1
    assert validate_trace(wh.grid.xy[cells], wh.grid.passable) == []


# ----------------------------------------------------------------- Stuck
def corridor_warehouse(params: SimParams, tasks, robots) -> Warehouse:
    """Four cells in a row, x 0..3, and a dock walled off at (5, 0): two robots there cannot pass."""
    grid = Grid.from_passable(np.array([[True, True, True, True, False, True]]))
    corridor = np.array([grid.index(x, 0) for x in range(4)], dtype=np.int32)
    component = np.isin(np.arange(grid.n_free), corridor)
    layout = Layout("corridor", grid, np.array([grid.index(5, 0)], dtype=np.int32), corridor, corridor, False, component)
    return warehouse_on(layout, DistanceTable(grid), params, tasks, robots)


@pytest.mark.parametrize("swap", [True, False])
def test_a_robot_that_comes_no_nearer_its_goal_for_longer_than_the_bound_is_stuck(swap):
    # r0 carries (0,0)->(3,0), r1 (3,0)->(0,0): at 2 r0 is on (2,0), 1 from its goal, and neither
    # gets nearer again; past stuck_bound = 10 steps, at 13, the episode stops.
    wh = corridor_warehouse(pibt(la=2, charging=False, stuck_bound=10, swap=swap),
                            [(0, 0, 0, 3, 0), (0, 3, 0, 0, 0)], [(0, 0), (3, 0)])
    with pytest.raises(Stuck, match=r"^step 13: robot 0 at \(2, 0\) has been no nearer its goal \(3, 0\) than d = 1 "
                                    r"for 11 steps \(to_dest\)$"):
        play(wh)


# ----------------------------------------------------------------- forks and saved episodes
@pytest.fixture(scope="module")
def warehouse_map():
    """PIBT on the Moving AI warehouse map: 60 robots, 400 tasks, charging at 0.1 % a move; the first
    similar test list, and the whole episode under fifo, traced."""
    from hydra import compose, initialize_config_dir

    from heural.config import CONF_DIR, load_option

    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
        cfg = compose("config", overrides=["planner=pibt", "layout=movingai", "layout.map=warehouse-10-20-10-2-1.map",
                                           "battery.discharge_per_move=0.1", "fleet=60", "tasks=400"])
    setup = build(cfg).setup
    dataset = generate(load_option("dataset", "gauss"), 400, setup.layout, 60, True, list_seed(7357, "gauss", 0))
    whole = Trace()
    wh = Warehouse(setup)
    wh.reset(dataset, whole)
    summary = play(wh)
    assert summary["delivered"] == 400 and summary["charging_visits"] > 0
    return setup, dataset, whole, summary


@pytest.mark.parametrize("k", [40, 250])
def test_a_pibt_fork_continues_to_the_same_trace_to_the_bit(warehouse_map, k):
    setup, dataset, whole, summary = warehouse_map
    trace = Trace()
    wh = Warehouse(setup)
    wh.reset(dataset, trace)
    play(wh, k)
    assert wh.next_decision()
    fork = wh.fork()
    fork.watch(trace)
    assert play(fork) == summary
    assert trace.frames == whole.frames and trace.events == whole.events


def test_what_a_pibt_fork_does_leaves_the_original_untouched(warehouse_map):
    setup, dataset, _, summary = warehouse_map
    wh = Warehouse(setup)
    wh.reset(dataset)
    play(wh, 150)
    assert wh.next_decision()
    fork = wh.fork()
    policy = Random(1)
    while fork.next_decision():
        fork.decide(policy.choose(fork.view()).slot)
    assert fork.summary()["delivered"] == 400
    assert play(wh) == summary


def test_a_pibt_state_dict_goes_through_torch_save_and_continues_the_same(warehouse_map):
    setup, dataset, _, summary = warehouse_map
    wh = Warehouse(setup)
    wh.reset(dataset)
    play(wh, 200)
    buffer = io.BytesIO()
    torch.save(wh.state_dict(), buffer)
    buffer.seek(0)
    restored = Warehouse(setup)
    restored.load_state_dict(torch.load(buffer, weights_only=True))
    assert play(restored) == summary
