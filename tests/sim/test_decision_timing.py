"""When decisions are due (docs/model.md, The episode loop; the paper's Algorithm 1), on the open 8 x 5 floor."""

import json

import numpy as np
import pytest

from heural.record.schema import TASKS, TOPICS
from heural.sim.rules.params import SimParams
from heural.sim.episode.warehouse import Warehouse


class Log:
    """A writer stand-in for the recorder that keeps the task events (of the messages it is given to add)."""

    def __init__(self):
        self.events = []

    def add_many(self, topics, steps, datas):
        for topic, data in zip(topics, datas):
            if TOPICS[topic] == TASKS:
                m = json.loads(data)
                self.events.append((m["t"], m["event"], m["task"], m["robot"]))

    def at(self, event) -> list[int]:
        return [t for t, e, _, _ in self.events if e == event]

    def summary(self, t, summary):
        pass


def decision_log(wh: Warehouse, slot=0) -> list[tuple]:
    """(t, LA slots, t_stamps, assigned-but-undelivered before deciding) of every decision."""
    seen = []
    while wh.next_decision():
        view = wh.view()
        seen.append((view.t, view.slots.tolist(), view.t_stamp.tolist(), wh.metrics.decisions - wh.summary()["delivered"]))
        wh.decide(slot, view)
    return seen


def test_decisions_at_t0_take_every_arrived_task_while_robots_are_idle(tiny_warehouse):
    tasks = [(0, 1, 1, 6, 3), (0, 7, 0, 2, 4), (0, 3, 2, 3, 0), (0, 5, 4, 0, 1)]
    seen = decision_log(tiny_warehouse(SimParams(la=3, charging=False), tasks, [(0, 0), (7, 4), (3, 3)]))
    # Three robots, so three decisions at t = 0; the fourth task waits for the first delivery.
    assert [s[:3] for s in seen[:3]] == [(0, [0, 1, 2], [0, 0, 0]), (0, [1, 2, 3], [0, 0, 0]), (0, [2, 3, 2], [0, 0, 0])]
    assert seen[3][0] > 0 and seen[3][3] == 2


def test_a_task_arriving_at_t_gen_enters_the_la_and_is_decided_at_t_gen(tiny_warehouse):
    tasks = [(7, 1, 1, 6, 3), (20, 7, 0, 2, 4), (20, 3, 2, 3, 0)]
    seen = decision_log(tiny_warehouse(SimParams(la=3, charging=False), tasks, [(0, 0), (7, 4)]))
    assert [s[:3] for s in seen] == [(7, [0, 0, 0], [7, 7, 7]), (20, [1, 2, 1], [20, 20, 20]), (20, [2, 2, 2], [20, 20, 20])]


def test_no_decision_while_the_la_is_empty(tiny_warehouse):
    # Both tasks are delivered at 2, long before the next arrival: nothing is decided in between.
    # Task 2 (3,2)->(3,3) goes to robot 0, at (2,0) since 2: 60 + 3 + 1 = 64 (robot 1 at (5,4): 65).
    log = Log()
    wh = tiny_warehouse(SimParams(la=2, charging=False), [(0, 1, 0, 2, 0), (0, 6, 4, 5, 4), (60, 3, 2, 3, 3)],
                        [(0, 0), (7, 4)], log)
    assert [s[0] for s in decision_log(wh)] == [0, 0, 60]
    assert log.at("delivered") == [2, 2, 64]


def test_the_next_decision_comes_at_the_step_a_robot_delivers(tiny_warehouse):
    """One robot at (0, 0), K = 2, all tasks at t = 0, so every later decision waits for a delivery.

    Task 0 (0,1)->(7,1): delivered 1 + 7 = 8. Task 1 (7,3)->(7,4): 8 + 2 + 1 = 11.
    Task 2 (6,4)->(1,4): 11 + 1 + 5 = 17.
    """
    log = Log()
    wh = tiny_warehouse(SimParams(la=2, charging=False), [(0, 0, 1, 7, 1), (0, 7, 3, 7, 4), (0, 6, 4, 1, 4)], [(0, 0)], log)
    seen = decision_log(wh)
    assert [s[0] for s in seen] == [0, 8, 11]
    assert log.at("delivered") == [8, 11, 17]
    assert [s[3] for s in seen] == [0, 0, 0]


@pytest.mark.parametrize("per_robot", [1, 2])
def test_assigned_undelivered_tasks_stay_below_the_cap_at_every_decision(tiny_warehouse, per_robot):
    rng = np.random.default_rng(5)
    cells = [(x, y) for y in range(5) for x in range(8) if (x, y) != (0, 4)]
    pairs = [rng.choice(len(cells), size=2, replace=False) for _ in range(30)]
    t_gen = np.sort(rng.integers(0, 40, size=30))
    tasks = [(int(t), *cells[a], *cells[b]) for t, (a, b) in zip(t_gen, pairs)]
    log = Log()
    wh = tiny_warehouse(SimParams(la=4, charging=False, outstanding_per_robot=per_robot), tasks, [(0, 0), (7, 0), (3, 2)], log)
    seen = decision_log(wh, slot=1)
    cap = 3 * per_robot
    assert max(s[3] for s in seen) == cap - 1
    assert all(s[3] < cap for s in seen)
    # A decision that fills the cap and leaves a task in the LA: the next one comes at the next delivery.
    delivered = log.at("delivered")
    checked = 0
    for before, now in zip(seen, seen[1:]):
        if before[3] == cap - 1 and len(set(before[1])) >= 2:
            assert now[0] == min(t for t in delivered if t > before[0])
            checked += 1
    assert checked >= 5
    assert wh.summary()["delivered"] == 30


def test_service_steps_delay_the_delivery(tiny_warehouse):
    # Task 0 (0,1)->(7,1) from (0, 0): 1 + 7 moves, delivered at 8 with service_steps 0.
    log = Log()
    wh = tiny_warehouse(SimParams(la=1, charging=False, service_steps=3), [(0, 0, 1, 7, 1)], [(0, 0)], log)
    decision_log(wh)
    assert log.at("delivered")[0] > 8
