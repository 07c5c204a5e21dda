"""The compiled loop's two shortcuts change nothing but speed: parts' fields as rows of blocks, and
A*'s leg starts inside the loop's call (heural.sim.motion.traffic, `Traffic.advance`).

Watched or not, an episode starts most of its legs inside the compiled call, and a watched one
logs each leg's plan there as `Traffic._set_off` logs one started in Python (tests/record pins the
record's content to the recorder that took one call per event): both make the same decisions to
the same figures, and the watched one's log holds a plan for every leg it set off.
"""

import numpy as np
import pytest

from heural.build import build
from heural.config import load_option
from heural.policies import make_policy
from heural.sim.episode.events import PLAN
from heural.sim.episode.fleet import CELL
from heural.sim.episode.observer import Observer
from heural.sim.episode.warehouse import Warehouse
from heural.sim.motion.traffic import Traffic
from heural.sim.world.datasets import generate


class Plans(Observer):
    """Counts the plans logged."""

    def __init__(self):
        self.plans = 0

    def advance(self, wh, events, until):
        self.plans += int((events.rows["kind"] == PLAN).sum())


def play(setup, dataset, observer, starts):
    """(decisions as (t, task, robot), summary) of a FIFO episode; `starts` counts Traffic.start_leg's calls."""
    policy, wh = make_policy(load_option("policy", "fifo")), Warehouse(setup)
    wh.reset(dataset, observer)
    decisions = []
    while wh.next_decision():
        view = wh.view()
        d = wh.decide(policy.choose(view).slot, view)
        decisions.append((d.t, d.task, d.robot))
    return decisions, wh.summary(), starts[0]


# layout -> the most leg starts an episode may leave to Python: on the open floor few plain searches
# fail; the sorting floor's aisles block many (the planner's way around, in Python).
@pytest.mark.parametrize("layout, python_starts", [("open64", 30), ("sorting64", 350)])
def test_legs_started_inside_the_compiled_call_give_the_episode_python_starts_give(compose_cfg, monkeypatch, layout,
                                                                                     python_starts):
    setup = build(compose_cfg(f"layout={layout}", "fleet=30", "tasks=120", "charging=true")).setup
    dataset = generate(load_option("dataset", "gauss"), 120, setup.layout, 30, True, 3)
    starts, start_leg = [0], Traffic.start_leg

    def counted(self, *args):
        starts[0] += 1
        return start_leg(self, *args)

    monkeypatch.setattr(Traffic, "start_leg", counted)
    observer = Plans()
    watched = play(setup, dataset, observer, starts)
    starts[0] = 0
    unwatched = play(setup, dataset, None, starts)
    assert unwatched[:2] == watched[:2] and watched[1]["delivered"] == 120
    # Most legs of either started inside the compiled call; every task's two legs, at least, were logged.
    assert watched[2] <= python_starts and unwatched[2] <= python_starts and observer.plans >= 240


def test_a_forked_or_restored_parts_fields_view_their_own_blocks(compose_cfg):
    setup = build(compose_cfg("fleet=6", "tasks=40", "charging=true")).setup
    dataset = generate(load_option("dataset", "gauss"), 40, setup.layout, 6, True, 5)
    wh = Warehouse(setup)
    wh.reset(dataset)
    for _ in range(5):
        assert wh.next_decision()
        wh.decide(0)
    restored = Warehouse(setup)
    restored.load_state_dict(wh.state_dict())
    for copy in (wh.fork(), restored):
        for part in (copy.fleet, copy.ledger, copy.la):
            original = getattr(wh, {"Fleet": "fleet", "Ledger": "ledger", "LookAhead": "la"}[type(part).__name__])
            for block, names in part.ROWS.items():
                for name in names:
                    assert np.shares_memory(getattr(part, name), getattr(part, block)), name
                    assert not np.shares_memory(getattr(part, name), getattr(original, block)), name
                    np.testing.assert_array_equal(getattr(part, name), getattr(original, name), err_msg=name)
        # A write through a field lands in the block a fork copies.
        copy.fleet.cell[0] = -7
        assert copy.fleet.ints[CELL, 0] == -7 and wh.fleet.cell[0] != -7


def test_a_dock_leg_the_compiled_call_joined_and_left_to_python_is_the_episode_python_plays(compose_cfg, monkeypatch):
    """The compiled call joins a dock's queue, then leaves the leg's start to Python when its plain search
    does not set off (`Traffic.join_dock` then joins no second time): the episode is the one a map without
    the all-pairs table plays, where every join and leg start is Python's."""
    setup = build(compose_cfg("fleet=30", "tasks=200", "charging=true", "battery.discharge_per_move=0.3")).setup
    dataset = generate(load_option("dataset", "gauss"), 200, setup.layout, 30, True, 0)
    joins, join_dock = {"compiled": 0, "python": 0}, Traffic.join_dock

    def counted(self, k, j):
        joins["python" if self._found is None else "compiled"] += 1
        return join_dock(self, k, j)

    monkeypatch.setattr(Traffic, "join_dock", counted)
    compiled = Warehouse(setup)
    compiled.reset(dataset)
    compiled.play(make_policy(load_option("policy", "fifo")))
    assert joins == {"compiled": 4, "python": 0}
    setup.__dict__["all_distances"] = np.zeros((0, 0), dtype=np.uint16)
    python = Warehouse(setup)
    python.reset(dataset)
    python.play(make_policy(load_option("policy", "fifo")))
    assert joins["python"] == python.summary()["charging_visits"] > 50
    assert python.state_dict() == compiled.state_dict() and python.summary() == compiled.summary()
