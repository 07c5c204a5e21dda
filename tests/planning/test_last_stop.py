"""`last_stop`: how far a robot follows a path on the moves its charge covers, stopping only where it
may stay (heural.planning.reservation; docs/model.md, The battery and the docks)."""

import numpy as np
import pytest

from heural.planning.reservation import ReservationTable, last_stop

# Cells 0..9 of a row; the path waits on 1 for a step: at steps 0..5 it stands on 0, 1, 1, 2, 3, 4.
PATH = np.array([0, 1, 1, 2, 3, 4], dtype=np.int32)


def stop(table: ReservationTable, moves: int, robot: int = 0, t0: int = 0, path: np.ndarray = PATH) -> int:
    return int(last_stop(table.stamp, table.owner, table.base, table.cells, robot, t0, path, moves))


@pytest.mark.parametrize("moves, length", [(0, 1), (1, 3), (2, 4), (3, 5), (4, 6), (9, 6)])
def test_the_robot_follows_the_path_up_to_its_last_covered_move_and_its_waits(moves, length):
    assert stop(ReservationTable(10, 16), moves) == length


def test_it_stops_short_of_a_cell_another_plan_crosses_later():
    # Robot 1 passes cell 2 at step 8, after robot 0 would stop there at 3: robot 0 stops on 1 (its
    # wait there included), and on 2 once robot 1's plan is taken back.
    table = ReservationTable(10, 16)
    token = table.reserve(1, 7, np.array([3, 2, 5], dtype=np.int32), undoable=True)
    assert stop(table, 2) == 3
    table.undo(token)
    assert stop(table, 2) == 4


def test_it_stops_short_of_a_cell_another_robot_will_hold():
    table = ReservationTable(10, 16)
    table.reserve(1, 0, np.array([5, 4, 3], dtype=np.int32))  # robot 1 holds 3 from step 2 on
    assert stop(table, 3) == 4
    assert stop(table, 3, robot=1) == 5


def test_at_worst_it_stays_on_its_start():
    table = ReservationTable(10, 16)
    table.reserve(1, 2, np.array([2, 1, 1, 1], dtype=np.int32))  # robot 1 comes onto cell 1 at 3 and holds it
    assert stop(table, 1) == 1
