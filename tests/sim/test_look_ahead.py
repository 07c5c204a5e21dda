"""The look-ahead queue (docs/model.md, The look-ahead): fill order, t_stamp at entry, the paper's duplication rule."""

import numpy as np
import pandas as pd
import pytest

from heural.sim.world.datasets import Dataset
from heural.sim.world.distances import DistanceTable
from heural.sim.world.grid import Grid
from heural.sim.world.layout import Layout
from heural.sim.episode import parts
from heural.sim.episode import look_ahead
from heural.sim.episode.look_ahead import LookAhead
from heural.sim.rules.params import SimParams
from heural.sim.setup import Setup
from heural.sim.episode.warehouse import Warehouse


def take(la: LookAhead, slot: int) -> tuple[int, int]:
    """The task in `slot` leaves, as a decision takes it (heural.sim.episode.decision.take): (task, t_stamp)."""
    la.check(slot)
    return tuple(int(v) for v in look_ahead.take(la.ints, la.bounds, slot))


def test_fills_in_arrival_order_up_to_k_and_stamps_the_entry_step():
    la = LookAhead(3, head=4, tail=4)
    assert list(la.arrive(9)) == [4, 5, 6, 7, 8]
    assert list(la.fill(2)) == [4, 5, 6]
    assert la.slots().tolist() == [4, 5, 6] and (la.head, la.tail) == (7, 9) and la.pending == 5
    assert take(la, 1) == (5, 2)
    assert list(la.fill(9)) == [7]
    assert la.slots().tolist() == [4, 6, 7] and la.slot_stamps().tolist() == [2, 2, 9]


def test_arrivals_never_go_back():
    la = LookAhead(2)
    la.arrive(3)
    assert list(la.arrive(2)) == [] and la.tail == 3


def test_no_copies_while_the_buffer_can_fill_the_la():
    la = LookAhead(2)
    la.arrive(3)
    la.fill(0)
    take(la, 0)
    la.fill(0)
    assert la.slots().tolist() == [1, 2]


def test_short_la_with_empty_buffer_pads_with_copies_of_the_oldest_task():
    la = LookAhead(4, head=10, tail=10)
    la.arrive(12)
    la.fill(0)
    la.arrive(13)
    la.fill(3)
    assert la.slots().tolist() == [10, 11, 12, 10] and la.slot_stamps().tolist() == [0, 0, 3, 0]
    # Once the oldest goes, the copies are of the next oldest.
    assert take(la, 0) == (10, 0)
    assert la.slots().tolist() == [11, 12, 11, 11]


def test_choosing_a_copy_takes_the_task_and_all_its_copies():
    la = LookAhead(5, head=3, tail=3)
    la.arrive(5)
    la.fill(1)
    assert la.slots().tolist() == [3, 4, 3, 3, 3]
    assert take(la, 4) == (3, 1)
    assert la.slots().tolist() == [4] * 5 and len(la) == 1 and la.pending == 1
    assert take(la, 2) == (4, 1)
    assert la.slots().tolist() == [] and len(la) == 0


def test_empty_la_has_no_slots_and_take_outside_refuses():
    la = LookAhead(3)
    assert la.slots().tolist() == []
    with pytest.raises(IndexError):
        take(la, 0)
    la.arrive(1)
    la.fill(0)
    with pytest.raises(IndexError):
        take(la, 3)


def test_a_fork_is_independent():
    la = LookAhead(2)
    la.arrive(3)
    la.fill(0)
    copy = parts.fork(la)
    take(copy, 0)
    copy.fill(5)
    assert (la.slots().tolist(), la.slot_stamps().tolist(), la.head) == ([0, 1], [0, 0], 2)
    assert (copy.slots().tolist(), copy.slot_stamps().tolist(), copy.head) == ([1, 2], [0, 5], 3)


def test_t_stamp_in_the_warehouse_is_the_la_entry_not_the_arrival():
    """K = 1, one robot at (0, 0) on an 8 x 5 floor, tasks 0-2 all arrive at t = 0.

    Task 0 (0,1)->(7,1) is taken at 0 and delivered at 1 + 7 = 8; task 1 enters the LA as
    task 0 leaves it (t_stamp 0); task 2 waits in the buffer until task 1 is taken at 8, and
    is taken itself when task 1 (7,2)->(7,3) is delivered at 8 + 1 + 1 = 10.
    """
    grid = Grid.from_passable(np.ones((5, 8), bool))
    free = np.arange(grid.n_free, dtype=np.int32)
    layout = Layout("tiny", grid, np.array([grid.index(0, 4)], dtype=np.int32), free, free, False,
                    np.ones(grid.n_free, bool))
    tasks = pd.DataFrame([(0, 0, 0, 1, 7, 1), (1, 0, 7, 2, 7, 3), (2, 0, 6, 3, 1, 3)],
                         columns=["task_id", "t_gen", "ox", "oy", "dx", "dy"], dtype=np.int64)
    robots = pd.DataFrame({"robot": [0], "x": [0], "y": [0], "soc": [100.0]})
    wh = Warehouse(Setup(layout, DistanceTable(grid), SimParams(la=1, charging=False), 1, 3))
    wh.reset(Dataset(tasks, robots.astype({"robot": np.int64, "x": np.int64, "y": np.int64}), {}))
    seen = []
    while wh.next_decision():
        view = wh.view()
        seen.append((view.t, view.slots.tolist(), view.t_stamp.tolist()))
        wh.decide(0, view)
    assert seen == [(0, [0], [0]), (8, [1], [0]), (10, [2], [8])]
