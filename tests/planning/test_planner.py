"""`Planner.plan` through parked robots: they are sent aside, or nothing changes (docs/model.md, The planners).

Every successful case is checked with the independent validator on the positions of all
robots over time; every failed case must leave the reservation table exactly as it was.
"""

import numpy as np

from heural.planning.settings import AStar
from heural.planning.planner import Leg, Planner
from heural.planning.reservation import ReservationTable
from heural.planning.validator import validate_trace
from heural.sim.world.distances import DistanceTable
from heural.sim.world.grid import Grid

NO_DOCKS = np.array([], dtype=np.int32)


class Scene:
    """A hand-drawn map ('#' wall), a planner on it and robots placed on cells at step 0."""

    def __init__(self, rows: list[str], robots: dict[int, tuple[int, int]], docks=()):
        self.grid = Grid.from_passable(np.array([[c != "#" for c in row] for row in rows]))
        self.distances = DistanceTable(self.grid)
        docks = np.array([self.c(*xy) for xy in docks], dtype=np.int32) if docks else NO_DOCKS
        self.planner = Planner(self.grid.neighbors, self.distances, docks, AStar(ring=256))
        self.n = max(robots) + 1
        self.cell = {j: self.c(*xy) for j, xy in robots.items()}
        self.table = self.planner.new_table()
        for j, cell in self.cell.items():
            self.table.hold(j, cell, 0)
        # Robot j's legs in time order: where it stands at every step.
        self.legs: dict[int, list[Leg]] = {j: [] for j in robots}

    def c(self, x: int, y: int) -> int:
        cell = self.grid.index(x, y)
        assert cell >= 0, f"({x}, {y}) is not free"
        return cell

    def xy(self, cell) -> tuple[int, int]:
        x, y = self.grid.xy[int(cell)]
        return int(x), int(y)

    def plan(self, robot: int, goal: tuple[int, int], t0: int = 0, movable=None):
        """Plan `robot` from where it stands; every other robot is movable unless told otherwise."""
        if movable is None:
            movable = np.ones(self.n, dtype=np.bool_)
            movable[robot] = False
        result = self.planner.plan(self.table, robot, self.cell[robot], self.c(*goal), t0, movable)
        if result.leg is not None:
            for leg in [result.leg, *result.asides]:
                self.legs[leg.robot].append(leg)
                self.cell[leg.robot] = int(leg.cells[-1])
        return result

    def positions(self, extra: int = 3) -> np.ndarray:
        """[T, n, 2]: every robot's (x, y) at every step, holding its cell between and after legs."""
        t_end = max([leg.t_end for legs in self.legs.values() for leg in legs], default=0) + extra
        pos = np.zeros((t_end + 1, self.n, 2), dtype=np.int64)
        for j in range(self.n):
            legs = self.legs[j]
            cell = legs[0].cells[0] if legs else self.cell[j]
            k = 0
            for t in range(t_end + 1):
                while k < len(legs) and legs[k].t_end < t:
                    cell = legs[k].cells[-1]
                    k += 1
                if k < len(legs) and legs[k].t0 <= t:
                    cell = legs[k].cells[t - legs[k].t0]
                pos[t, j] = self.grid.xy[cell]
        return pos

    def assert_valid(self) -> None:
        errors = validate_trace(self.positions(), self.grid.passable)
        assert errors == [], errors


def assert_table_unchanged(table: ReservationTable, before: tuple) -> None:
    assert all(np.array_equal(a, b) for a, b in zip(snapshot(table), before))


def snapshot(table: ReservationTable) -> tuple:
    """The valid entries (stamp and owner where the stamp is valid) and the per-cell arrays."""
    valid = table.valid()
    return valid, np.where(valid, table.stamp, 0), np.where(valid, table.owner, -1), table.cells.copy()


# ----------------------------------------------------------------- one parked robot in the way
# A 1-wide corridor y = 0 (x 0..8) with one bay (4, 1).
BAY = [
    ".........",
    "####.####",
]


def test_idle_robot_on_the_only_corridor_is_sent_into_the_bay():
    s = Scene(BAY, {0: (0, 0), 1: (4, 0)})
    result = s.plan(0, (8, 0))
    assert result.leg is not None and result.blocked_by == -1
    assert [a.robot for a in result.asides] == [1]
    aside = result.asides[0]
    assert s.xy(aside.cells[0]) == (4, 0) and s.xy(aside.cells[-1]) == (4, 1)
    assert aside.t0 == 0
    assert s.xy(result.leg.cells[-1]) == (8, 0)
    assert len(result.leg.cells) - 1 == 8  # d = 8: robot 1 is gone before robot 0 gets there
    s.assert_valid()
    # The table agrees: robot 1 now holds the bay, robot 0 the goal.
    tb = s.table
    assert tb.hold_robot[s.c(4, 1)] == 1 and tb.hold_robot[s.c(8, 0)] == 0
    assert tb.hold_robot[s.c(4, 0)] == -1 and tb.hold_robot[s.c(0, 0)] == -1


def test_sent_aside_robot_is_no_longer_movable():
    s = Scene(BAY, {0: (0, 0), 1: (4, 0)})
    movable = np.array([False, True])
    result = s.plan(0, (8, 0), movable=movable)
    assert [a.robot for a in result.asides] == [1]
    assert not movable[1]


def test_idle_robot_parked_on_the_goal_is_sent_aside():
    # The goal (8, 0) has a free cell below it.
    s = Scene([".........", "########."], {0: (0, 0), 1: (8, 0)})
    result = s.plan(0, (8, 0))
    assert result.leg is not None
    assert [(a.robot, s.xy(a.cells[-1])) for a in result.asides] == [(1, (8, 1))]
    assert s.xy(result.leg.cells[-1]) == (8, 0)
    s.assert_valid()


def test_robot_on_its_way_to_the_goal_is_not_moved_and_is_named():
    s = Scene([".........", "########."], {0: (0, 0), 1: (8, 0)})
    before = snapshot(s.table)
    result = s.plan(0, (8, 0), movable=np.array([False, False]))
    assert result.leg is None and not result.asides and result.blocked_by == 1
    assert_table_unchanged(s.table, before)


# ----------------------------------------------------------------- two blockers, one behind the other
# Corridor y = 1; a dead-end notch (5, 2), (5, 3) below it and a one-cell notch (5, 0) above.
NOTCH = [
    "#####.####",
    "..........",
    "#####.####",
    "#####.####",
]


def test_two_robots_in_a_dead_end_notch_both_get_out():
    s = Scene(NOTCH, {0: (0, 1), 1: (5, 2), 2: (5, 3)})
    result = s.plan(0, (5, 3))
    assert result.leg is not None
    assert sorted(a.robot for a in result.asides) == [1, 2]
    leg_cells = {int(c) for c in result.leg.cells}
    for aside in result.asides:
        assert int(aside.cells[-1]) not in leg_cells
    assert s.xy(result.leg.cells[-1]) == (5, 3)
    # d = 7; the notch is cleared in time, so no wait is needed.
    assert len(result.leg.cells) - 1 == 7
    s.assert_valid()


def test_robot_at_the_mouth_and_on_the_goal_behind_it_both_get_out_of_a_longer_leg():
    # Robot 0 comes from far along the corridor: both asides have all the time they need.
    s = Scene(NOTCH, {0: (9, 1), 1: (5, 1), 2: (5, 2)})
    result = s.plan(0, (5, 3))
    assert result.leg is not None
    assert sorted(a.robot for a in result.asides) == [1, 2]
    s.assert_valid()


def test_first_blocker_can_leave_only_by_pushing_the_second():
    # Robot 1 on (1, 0) can only get out past robot 2 on (3, 0): it plans through it to the
    # nearest bay (4, 1) and pushes robot 2 on to the other bay (5, 1).
    s = Scene(["........", "####..##"], {0: (0, 0), 1: (1, 0), 2: (3, 0)})
    result = s.plan(0, (7, 0))
    assert result.leg is not None
    assert [(a.robot, s.xy(a.cells[-1])) for a in result.asides] == [(1, (4, 1)), (2, (5, 1))]
    # Robot 1's hold counted up to step t0 + clear_steps = 2: robot 0 enters (1, 0) at 3.
    assert int(np.flatnonzero(result.leg.cells == s.c(1, 0))[0]) == 3
    assert len(result.leg.cells) - 1 == 9
    s.assert_valid()


def test_blocker_whose_only_room_is_past_the_goal_steps_on_through_it():
    # The goal (3, 0) is already held by robot 0 from step 4; robot 1 passes it at step 2.
    s = Scene(["......"], {0: (0, 0), 1: (2, 0)})
    result = s.plan(0, (3, 0))
    assert result.leg is not None
    assert [(a.robot, s.xy(a.cells[-1])) for a in result.asides] == [(1, (4, 0))]
    s.assert_valid()


# Robot 0 comes up the side corridor x = 4 and turns left; (5, 0) and (6, 0) are the only room.
TWO_IN_A_ROW = [
    ".......",
    "####.##",
    "####.##",
]


def test_two_blockers_whose_only_room_is_behind_the_first_ones_nearest_cell():
    # Nearest first, robot 1 takes (5, 0) and walls robot 2 in; spread out, robot 1 skips its
    # nearest cell and takes (6, 0), and robot 2 gets (5, 0).
    s = Scene(TWO_IN_A_ROW, {0: (4, 2), 1: (3, 0), 2: (1, 0)})
    result = s.plan(0, (0, 0))
    assert result.leg is not None
    assert sorted((a.robot, s.xy(a.cells[-1])) for a in result.asides) == [(1, (6, 0)), (2, (5, 0))]
    s.assert_valid()


def test_two_blockers_each_with_room_of_its_own():
    # The same turn with a bay (2, 0) above the corridor: robot 1 goes right, robot 2 up.
    s = Scene(["##.####", ".......", "####.##", "####.##"], {0: (4, 3), 1: (3, 1), 2: (1, 1)})
    result = s.plan(0, (0, 1))
    assert result.leg is not None
    assert [(a.robot, s.xy(a.cells[-1])) for a in result.asides] == [(1, (5, 1)), (2, (2, 0))]
    s.assert_valid()


# ----------------------------------------------------------------- aside impossible: the undo
def test_no_room_aside_fails_and_leaves_the_table_as_it_was():
    # A corridor with no bay: the parked robot cannot leave the leg's way.
    s = Scene(["........."], {0: (0, 0), 1: (4, 0)})
    before = snapshot(s.table)
    movable = np.array([False, True])
    result = s.plan(0, (8, 0), movable=movable)
    assert result.leg is None and not result.asides and result.blocked_by == -1
    assert_table_unchanged(s.table, before)
    assert movable.tolist() == [False, True]


# A corridor y = 0 with one bay (2, 1), and a separate corridor y = 3 where robot 3 has its own plan.
ONE_BAY = [
    ".........",
    "##.######",
    "#########",
    ".........",
]


def test_second_blocker_fails_after_the_first_was_sent_aside_everything_is_undone(monkeypatch):
    s = Scene(ONE_BAY, {0: (0, 0), 1: (3, 0), 2: (6, 0), 3: (0, 3)})
    assert s.plan(3, (8, 3), movable=np.zeros(4, dtype=np.bool_)).leg is not None
    before = snapshot(s.table)
    undone = []
    undo = s.table.undo
    monkeypatch.setattr(s.table, "undo", lambda token: (undone.append(token[0]), undo(token)))
    movable = np.array([False, True, True, False])
    result = s.plan(0, (8, 0), movable=movable)
    assert result.leg is None and not result.asides and result.blocked_by == -1
    # Robot 1 did go into the bay, robot 2 found no room: both reservations taken back, newest
    # first; the same once more with the blockers spread out; then robot 1 alone, when the
    # blockers are sent aside before the leg is planned.
    assert undone == [1, 0, 1, 0, 1]
    assert_table_unchanged(s.table, before)
    assert movable.tolist() == [False, True, True, False]
    # Robot 3's plan is still there: its goal is held, its cells reserved at their steps.
    tb = s.table
    assert tb.hold_robot[s.c(8, 3)] == 3 and tb.vertex_blocked(s.c(4, 3), 4, 0)


def test_after_a_failed_plan_the_table_still_works():
    s = Scene(ONE_BAY, {0: (0, 0), 1: (3, 0), 2: (6, 0)})
    assert s.plan(0, (8, 0)).leg is None
    # A leg that needs only robot 1 moved: it steps on through robot 0's goal (4, 0) to (5, 0),
    # which it passes at step 1, three steps before robot 0 gets there.
    result = s.plan(0, (4, 0))
    assert result.leg is not None and [(a.robot, s.xy(a.cells[-1])) for a in result.asides] == [(1, (5, 0))]
    s.assert_valid()


# ----------------------------------------------------------------- service steps
def test_extend_keeps_the_robot_on_its_goal_for_service_steps():
    s = Scene(BAY, {0: (0, 0), 1: (8, 0)})
    result = s.plan(0, (3, 0))
    leg = result.leg
    assert leg.t_end == 3
    longer = s.planner.extend(s.table, leg, 4)
    goal = s.c(3, 0)
    assert longer.t0 == leg.t0 and longer.t_end == leg.t_end + 4
    assert longer.cells[: len(leg.cells)].tolist() == leg.cells.tolist()
    assert (longer.cells[len(leg.cells) - 1:] == goal).all()
    assert longer.moves == leg.moves
    tb = s.table
    for t in range(leg.t_end, longer.t_end + 1):
        assert tb.vertex_blocked(goal, t, 1)
        assert not tb.vertex_blocked(goal, t, 0)
    assert tb.hold_robot[goal] == 0 and tb.hold_from[goal] == longer.t_end
    assert tb.last[goal] == longer.t_end
    # Robot 1 heading left along the corridor may not cross (3, 0) while robot 0 serves there.
    movable = np.array([False, False])
    assert s.planner.plan(s.table, 1, s.c(8, 0), s.c(0, 0), 0, movable).leg is None


def test_next_leg_after_service_starts_from_the_goal_at_the_extended_end():
    s = Scene(BAY, {0: (0, 0)})
    leg = s.planner.extend(s.table, s.plan(0, (3, 0)).leg, 2)
    s.legs[0][-1] = leg
    result = s.plan(0, (8, 0), t0=leg.t_end)
    assert result.leg.t0 == 5 and s.xy(result.leg.cells[0]) == (3, 0)
    assert len(result.leg.cells) - 1 == 5
    assert s.table.hold_robot[s.c(3, 0)] == -1
    s.assert_valid()
