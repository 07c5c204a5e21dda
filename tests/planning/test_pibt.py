"""PIBT (heural.planning.pibt): exact small cases worked by hand (test_pibt_maps: the shipped maps).

Hand-drawn maps: '#' a wall, '.' free, x the column, y the row. In the exact cases no two
candidate cells tie on distance, pusher and occupancy, so the hash never decides and the
traces hold for every seed. Every run is checked by the independent validator.
"""

import numpy as np
import pytest

from heural.planning.pibt import PIBT
from heural.planning.solver import Solver
from heural.planning.validator import validate_trace
from heural.sim.world.distances import DistanceTable
from heural.sim.world.grid import Grid

SEEDS = range(5)


# ----------------------------------------------------------------- helpers
class Scene:
    """A hand-drawn map and a PIBT on it; robots given as (start, goal), goal None for parked."""

    def __init__(self, rows: list[str], robots: list[tuple[tuple[int, int], tuple[int, int] | None]],
                 first: list[int] | None = None, fixed=(), swap: bool = True, seed: int = 0):
        self.grid = Grid.from_passable(np.array([[c != "#" for c in row] for row in rows]))
        self.solver = PIBT(self.grid.neighbors, DistanceTable(self.grid), swap=swap)
        self.pos = np.array([self.c(start) for start, _ in robots], dtype=np.int32)
        self.goal = np.array([self.c(goal if goal else start) for start, goal in robots], dtype=np.int32)
        self.parked = np.array([goal is None for _, goal in robots])
        self.fixed = np.zeros(len(robots), dtype=bool)
        self.fixed[list(fixed)] = True
        self.solver.reset(self.pos, seed)
        if first is not None:
            # Robots listed in `first` go first among equal elapsed steps, in that order.
            state = self.solver.state_dict()
            state["tie"] = np.argsort(first).astype(np.int32)
            self.solver.load_state_dict(state)
        self.trace = [self.pos.copy()]

    def c(self, xy) -> int:
        cell = self.grid.index(*xy)
        assert cell >= 0, f"{xy} is not free"
        return cell

    def run(self, steps: int, repark: bool = True) -> list[list[tuple[int, int]]]:
        """Step `steps` times; parked robots are parked again where they stand (with `repark`)."""
        for _ in range(steps):
            if repark:
                self.goal[self.parked] = self.pos[self.parked]
            self.pos = self.solver.step(self.pos, self.goal, self.fixed)
            self.trace.append(self.pos.copy())
        assert validate_trace(self.grid.xy[np.array(self.trace)], self.grid.passable) == []
        return [[(int(x), int(y)) for x, y in self.grid.xy[p]] for p in self.trace]


# ----------------------------------------------------------------- exact cases
def test_head_on_in_a_dead_end_corridor_backs_off_to_the_junction():
    """A goes in to (4, 1), B comes out to (0, 1). Pushing B deeper cannot help, so A backs off
    and pulls B after it (steps 2-4) until the 2 x 2 block at the mouth lets them pass; there
    A takes (1, 0), the cell away from B's goal."""
    rows = ["..###",
            "....."]
    expected = [[(2, 1), (4, 1)], [(3, 1), (4, 1)], [(2, 1), (3, 1)], [(1, 1), (2, 1)], [(1, 0), (1, 1)],
                [(1, 1), (0, 1)], [(2, 1), (0, 1)], [(3, 1), (0, 1)], [(4, 1), (0, 1)], [(4, 1), (0, 1)]]
    for seed in SEEDS:
        scene = Scene(rows, [((2, 1), (4, 1)), ((4, 1), (0, 1))], first=[0, 1], seed=seed)
        assert scene.run(9) == expected


def test_without_the_swap_they_stay_nose_to_nose():
    """PIBT as published pushes B to the dead end and stops there for good."""
    scene = Scene(["..###", "....."], [((2, 1), (4, 1)), ((4, 1), (0, 1))], first=[0, 1], swap=False)
    assert scene.run(20)[2:] == [[(3, 1), (4, 1)]] * 19


def test_corridor_swap_through_a_side_pocket():
    """A single corridor, dead at both ends, with one pocket at (3, 0). A reaches the junction
    first (B waits, step 2), backs into the pocket pulling B onto the junction (step 3), and
    the two pass: B home at step 6, A at step 7."""
    rows = ["###.###",
            "......."]
    expected = [[(1, 1), (5, 1)], [(2, 1), (4, 1)], [(3, 1), (4, 1)], [(3, 0), (3, 1)], [(3, 1), (2, 1)],
                [(4, 1), (1, 1)], [(5, 1), (0, 1)], [(6, 1), (0, 1)], [(6, 1), (0, 1)]]
    for seed in SEEDS:
        scene = Scene(rows, [((1, 1), (6, 1)), ((5, 1), (0, 1))], first=[0, 1], seed=seed)
        assert scene.run(8) == expected


def test_priority_inheritance_pushes_a_parked_robot_aside():
    """A's goal (1, 1) holds parked P; P inherits A's priority and steps into the pocket (1, 0),
    its only way out; parked again there, it stays."""
    rows = ["#.",
            ".."]
    robots = [((0, 1), (1, 1)), ((1, 1), None)]
    assert Scene(rows, robots, first=[0, 1]).run(4) == [[(0, 1), (1, 1)]] + [[(1, 1), (1, 0)]] * 4
    # P first: it stays (nobody has asked yet) and A waits; then A has waited a step, P none.
    assert Scene(rows, robots, first=[1, 0]).run(4) == [[(0, 1), (1, 1)]] * 2 + [[(1, 1), (1, 0)]] * 3


def test_of_two_equally_short_ways_a_robot_takes_the_free_one():
    """(1, 0) and (0, 1) are both one step nearer A's goal; A takes the free one and leaves
    parked P alone, whatever the seed."""
    for seed in SEEDS:
        scene = Scene(["..", ".."], [((0, 0), (1, 1)), ((1, 0), None)], first=[0, 1], seed=seed)
        assert scene.run(2) == [[(0, 0), (1, 0)], [(0, 1), (1, 0)], [(1, 1), (1, 0)]]


def test_two_robots_given_one_goal_take_turns_on_it():
    """Why the simulator must not give a parked robot's cell to another as a goal and keep the
    parked robot's goal there: each in turn has waited longer and pushes the other off."""
    scene = Scene(["#.", ".."], [((0, 1), (1, 1)), ((1, 1), (1, 1))], first=[0, 1])
    assert scene.run(6, repark=False) == [[(0, 1), (1, 1)], [(1, 1), (1, 0)]] * 3 + [[(0, 1), (1, 1)]]


@pytest.mark.parametrize("swap", [True, False])
def test_backtracking_when_the_pushed_robot_has_no_way_out(swap):
    """A asks B for (1, 2); B's best, (1, 1), holds parked C, walled in by fixed F; C fails, so
    B backtracks past its own cell (A has taken it) to (2, 2), and A moves."""
    rows = ["#.#",
            "#.#",
            "..."]
    robots = [((0, 2), (1, 2)), ((1, 2), (1, 0)), ((1, 1), None), ((1, 0), None)]
    scene = Scene(rows, robots, first=[0, 1, 2, 3], fixed=[3], swap=swap)
    assert scene.run(1) == [[(0, 2), (1, 2), (1, 1), (1, 0)], [(1, 2), (2, 2), (1, 1), (1, 0)]]


def test_backtracking_to_staying_when_nobody_can_move():
    """On a path, parked B in the dead end cannot leave for A: A tries B's cell, B fails, A stays."""
    scene = Scene(["..."], [((1, 0), (0, 0)), ((0, 0), None)], first=[0, 1])
    assert scene.run(3) == [[(1, 0), (0, 0)]] * 4


def test_a_fixed_robot_is_never_pushed():
    """Parked F stands on the cell A needs; A waits as long as F is fixed. Released, F is pushed
    into the pocket, the cell farther from A's goal, and A goes on."""
    for seed in SEEDS:
        scene = Scene(["...",
                       "#.#"], [((0, 0), (2, 0)), ((1, 0), None)], first=[0, 1], fixed=[1], seed=seed)
        assert scene.run(5) == [[(0, 0), (1, 0)]] * 6
        scene.fixed[:] = False
        assert scene.run(3)[-3:] == [[(1, 0), (1, 1)], [(2, 0), (1, 1)], [(2, 0), (1, 1)]]


def test_a_parked_robot_nobody_needs_stays_put():
    """Neither parked robot is on a shortest path of the two that move, so nobody asks them."""
    for seed in SEEDS:
        robots = [((0, 0), None), ((4, 0), (4, 4)), ((2, 2), None), ((0, 4), (4, 3))]
        trace = Scene(["....."] * 5, robots, seed=seed).run(8)
        assert {cells[0] for cells in trace} == {(0, 0)} and {cells[2] for cells in trace} == {(2, 2)}
        assert trace[-1][1] == (4, 4) and trace[-1][3] == (4, 3)


def test_priorities_count_the_steps_since_the_goal():
    """Robot 0 walks to (2, 0), stays there (its goal unchanged), then walks back to (0, 0);
    parked robot 1 never leaves its goal."""
    scene = Scene(["......."], [((0, 0), (2, 0)), ((6, 0), None)])
    elapsed = []
    for step in range(5):
        if step == 3:
            scene.goal[0] = scene.c((0, 0))
        scene.run(1)
        elapsed.append(scene.solver.state_dict()["elapsed"].tolist())
    assert elapsed == [[1, 0], [0, 0], [0, 0], [1, 0], [0, 0]]


# ----------------------------------------------------------------- bad input
def test_bad_input_is_one_clear_error():
    robots = [((0, 0), (2, 2)), ((2, 0), None)]
    scene = Scene(["...", "#.#", "..."], robots)
    solver, no = scene.solver, np.zeros(2, dtype=bool)
    with pytest.raises(ValueError, match="robot 1 stands on cell 0, which another robot holds"):
        solver.step(np.array([0, 0], dtype=np.int32), scene.goal, no)
    with pytest.raises(ValueError, match=r"must all have shape \(2,\)"):
        solver.step(scene.pos[:1], scene.goal, no)
    with pytest.raises(ValueError, match="goal holds cells outside 0..6"):
        solver.step(scene.pos, np.array([0, 9], dtype=np.int32), no)
    # A step that failed leaves nothing behind: the run goes on as if it had not been tried.
    assert scene.run(6) == Scene(["...", "#.#", "..."], robots).run(6)


def test_an_unreachable_goal_is_named():
    scene = Scene(["..#.."], [((0, 0), (1, 0))])
    with pytest.raises(ValueError, match=r"robot 0 cannot reach its goal 2 from cell 0"):
        scene.solver.step(scene.pos, np.array([2], dtype=np.int32), np.zeros(1, dtype=bool))


def test_pibt_is_a_solver():
    assert isinstance(Scene(["..."], [((0, 0), None)]).solver, Solver)
