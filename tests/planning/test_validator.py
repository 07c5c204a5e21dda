"""The independent validator catches every rule it states, each on its own hand-made case.

A check that never fails is no check: every rule of `validate_trace` and `validate_episode`
gets a trace that breaks it (and only it), and the valid trace beside it passes clean.
"""

import copy
from dataclasses import fields
from pathlib import Path

import numpy as np
import pytest
import yaml

from heural.planning.validator import validate_episode, validate_trace
from heural.record import EpisodeWriter, Recorder, RobotFrames, load_episode
from heural.sim.world.datasets import generate
from heural.sim.world.distances import DistanceTable
from heural.sim.world.layout import load_layout
from heural.sim.rules.params import SimParams
from heural.sim.setup import Setup
from heural.sim.episode.warehouse import Warehouse
from heural.sim.world.settings import layout_from
from heural.config import load_option

CONF = Path(__file__).resolve().parents[2] / "conf"

# 5 x 3, (2, 1) a wall.
PASSABLE = np.array([
    [True, True, True, True, True],
    [True, True, False, True, True],
    [True, True, True, True, True],
])


def trace(*robots) -> np.ndarray:
    """[T, N, 2] from one list of (x, y) per robot, all of the same length."""
    return np.stack([np.array(r, dtype=np.int64) for r in robots], axis=1)


# Two robots cross the map on rows 0 and 2, one waits a step: no rule broken.
VALID = trace(
    [(0, 0), (1, 0), (2, 0), (2, 0), (3, 0)],
    [(4, 2), (3, 2), (2, 2), (1, 2), (1, 1)],
)


def only(errors: list[str], word: str) -> str:
    assert len(errors) == 1, errors
    assert word in errors[0], errors
    return errors[0]


# ----------------------------------------------------------------- validate_trace
def test_valid_trace_passes():
    assert validate_trace(VALID, PASSABLE) == []


def test_single_robot_single_step_passes():
    assert validate_trace(trace([(0, 0)]), PASSABLE) == []


def test_vertex_collision():
    pos = trace(
        [(0, 0), (1, 0), (1, 1)],
        [(1, 2), (1, 2), (1, 1)],
    )
    message = only(validate_trace(pos, PASSABLE), "share cell")
    assert message.startswith("step 2:") and "[0, 1]" in message and "(1, 1)" in message


def test_vertex_collision_of_two_robots_standing_still():
    pos = trace([(3, 1), (3, 1)], [(3, 1), (3, 1)])
    errors = validate_trace(pos, PASSABLE)
    assert len(errors) == 2 and all("share cell (3, 1)" in e for e in errors)


def test_swap():
    pos = trace(
        [(0, 0), (1, 0), (2, 0)],
        [(3, 0), (2, 0), (1, 0)],
    )
    message = only(validate_trace(pos, PASSABLE), "swap")
    assert message.startswith("step 1->2:") and "robots 0 and 1" in message


def test_swap_found_whatever_the_robot_order():
    # Robot 2 and robot 0 swap while robot 1 stands by.
    pos = trace(
        [(1, 0), (0, 0)],
        [(4, 2), (4, 2)],
        [(0, 0), (1, 0)],
    )
    assert "robots 0 and 2 swap" in only(validate_trace(pos, PASSABLE), "swap")


def test_following_in_a_row_and_rotating_are_not_swaps():
    # Three robots each move onto the cell the one ahead of it leaves.
    follow = trace([(0, 0), (1, 0)], [(1, 0), (2, 0)], [(2, 0), (3, 0)])
    assert validate_trace(follow, PASSABLE) == []
    # Four robots rotate round the 2 x 2 block (0..1, 0..1).
    rotate = trace([(0, 0), (1, 0)], [(1, 0), (1, 1)], [(1, 1), (0, 1)], [(0, 1), (0, 0)])
    assert validate_trace(rotate, PASSABLE) == []


def test_jump_of_two_cells():
    pos = trace([(0, 0), (2, 0), (3, 0)])
    message = only(validate_trace(pos, PASSABLE), "jumps")
    assert message.startswith("step 0->1:") and "[0, 0]" in message and "[2, 0]" in message


def test_diagonal_move_is_a_jump():
    assert "jumps" in only(validate_trace(trace([(0, 0), (1, 1)]), PASSABLE), "jumps")


def test_step_onto_a_blocked_cell():
    pos = trace([(1, 1), (2, 1), (3, 1)])
    assert only(validate_trace(pos, PASSABLE), "blocked cell").startswith("step 1: robot 0 at (2, 1)")


@pytest.mark.parametrize(("last_inside", "outside"), [
    ((0, 0), (-1, 0)), ((4, 0), (5, 0)), ((0, 0), (0, -1)), ((0, 2), (0, 3)),
])
def test_out_of_the_map(last_inside, outside):
    pos = trace([last_inside, outside])
    assert only(validate_trace(pos, PASSABLE), "outside the map").startswith(f"step 1: robot 0 at {outside}")


def test_each_violation_of_a_mixed_trace_is_reported():
    pos = trace(
        [(0, 0), (1, 0), (3, 0), (3, 1)],
        [(1, 0), (0, 0), (0, 0), (2, 1)],
    )
    errors = validate_trace(pos, PASSABLE)
    assert any("swap" in e for e in errors)
    assert any("jumps" in e for e in errors)
    assert any("blocked cell" in e for e in errors)
    assert any("step 1->2: robot 0 jumps" in e for e in errors)


# ----------------------------------------------------------------- validate_episode
@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    """A short recorded episode on open64 with charging: (record, passable, n_tasks)."""
    layout = load_layout(layout_from(yaml.safe_load((CONF / "layout" / "open64.yaml").read_text())))
    distances = DistanceTable(layout.grid)
    n_tasks, fleet = 12, 3
    dataset = generate(load_option("dataset", "uniform"), n_tasks, layout, fleet, True, 5)
    path = tmp_path_factory.mktemp("episode") / "episode.mcap"
    grid = layout.grid
    ys, xs = np.nonzero(~grid.passable)
    wh = Warehouse(Setup(layout, distances, SimParams(la=3, charging=True), fleet, n_tasks))
    with EpisodeWriter(path) as rec:
        rec.episode(config={}, seed=5, policy="fifo", layout=layout.name, width=grid.width, height=grid.height,
                    obstacles=np.stack([xs, ys], 1).tolist(), docks=grid.xy[layout.docks].tolist(), stations=None)
        wh.reset(dataset, Recorder(rec))
        while wh.next_decision():
            wh.decide(0)
    return load_episode(path), grid.passable, n_tasks


def first_event(record, kind: str) -> dict:
    return next(ev for ev in record.tasks if ev["event"] == kind)


def rows(frames: RobotFrames, keep) -> RobotFrames:
    """The frames of the steps `keep` selects (an index array or a slice)."""
    return RobotFrames(*(getattr(frames, f.name)[keep] for f in fields(frames)))


def test_recorded_episode_is_valid(recorded):
    record, passable, n_tasks = recorded
    assert record.complete and record.summary["delivered"] == n_tasks
    assert validate_episode(record, passable, n_tasks) == []
    assert validate_episode(record, passable) == []


def test_task_delivered_twice(recorded):
    record, passable, n_tasks = recorded
    edited = copy.deepcopy(record)
    ev = first_event(edited, "delivered")
    edited.tasks.append(dict(ev))
    errors = validate_episode(edited, passable, n_tasks)
    assert f"task {ev['task']} delivered twice" in errors


def test_task_delivered_at_the_wrong_cell(recorded):
    record, passable, n_tasks = recorded
    edited = copy.deepcopy(record)
    ev = first_event(edited, "delivered")
    x, y = ev["dest"]
    ev["dest"] = [x + 1 if x < 63 else x - 1, y]
    errors = validate_episode(edited, passable, n_tasks)
    assert len(errors) == 1 and errors[0].startswith(f"task {ev['task']} delivered at step {ev['t']}"), errors
    assert f"stands on ({x}, {y})" in errors[0]


def test_task_delivered_by_another_robot(recorded):
    record, passable, n_tasks = recorded
    edited = copy.deepcopy(record)
    ev = first_event(edited, "assigned")
    ev["robot"] = (ev["robot"] + 1) % 3
    errors = validate_episode(edited, passable, n_tasks)
    assert any(f"task {ev['task']} delivered by robot" in e for e in errors), errors


def test_task_never_delivered(recorded):
    record, passable, n_tasks = recorded
    edited = copy.deepcopy(record)
    edited.tasks.remove(first_event(edited, "delivered"))
    errors = validate_episode(edited, passable, n_tasks)
    assert f"{n_tasks - 1} tasks delivered, {n_tasks} expected" in errors
    assert any(e.startswith(f"summary says {n_tasks} delivered") for e in errors)


def test_task_delivered_before_it_was_picked(recorded):
    record, passable, n_tasks = recorded
    edited = copy.deepcopy(record)
    ev = first_event(edited, "picked")
    edited.tasks.remove(ev)
    errors = validate_episode(edited, passable, n_tasks)
    assert any(f"task {ev['task']} delivered at step" in e and "before it was picked" in e for e in errors), errors


@pytest.mark.parametrize("soc", [100.001, -0.5])
def test_soc_outside_0_100(recorded, soc):
    record, passable, n_tasks = recorded
    edited = copy.deepcopy(record)
    edited.robots.soc[len(edited.robots) // 2, 1] = soc
    errors = validate_episode(edited, passable, n_tasks)
    assert len(errors) == 1 and errors[0].startswith("SOC leaves [0, 100]"), errors


def test_collision_in_a_recorded_episode(recorded):
    record, passable, n_tasks = recorded
    edited = copy.deepcopy(record)
    frames = edited.robots
    # Robot 1 stands on robot 0's cell for the whole episode (no jump, only the collision).
    frames.x[:, 1], frames.y[:, 1] = frames.x[:, 0], frames.y[:, 0]
    errors = validate_episode(edited, passable)
    assert any("share cell" in e for e in errors)


def test_gap_in_the_steps(recorded):
    record, passable, n_tasks = recorded
    edited = copy.deepcopy(record)
    edited.robots = rows(edited.robots, np.delete(np.arange(len(edited.robots)), -2))
    errors = validate_episode(edited, passable, n_tasks)
    assert "/robots steps are not 0, 1, 2, ... without gaps" in errors


@pytest.mark.parametrize("event", ["picked", "assigned"])
def test_task_event_twice(recorded, event):
    record, passable, n_tasks = recorded
    edited = copy.deepcopy(record)
    ev = first_event(edited, event)
    edited.tasks.append(dict(ev))
    assert f"task {ev['task']} {event} twice" in validate_episode(edited, passable, n_tasks)


def test_no_summary(recorded):
    record, passable, n_tasks = recorded
    edited = copy.deepcopy(record)
    edited.summary = None
    assert validate_episode(edited, passable, n_tasks) == ["no /summary"]


def test_summary_disagrees_with_the_trace(recorded):
    record, passable, n_tasks = recorded
    edited = copy.deepcopy(record)
    edited.summary["delivered"] = n_tasks + 1
    assert validate_episode(edited, passable, n_tasks) == [f"summary says {n_tasks + 1} delivered, the trace {n_tasks}"]


def test_no_frames(recorded):
    record, passable, n_tasks = recorded
    edited = copy.deepcopy(record)
    edited.robots = rows(edited.robots, slice(0, 0))
    assert validate_episode(edited, passable, n_tasks) == ["no /robots frames"]



def test_move_with_an_empty_battery(recorded):
    record, passable, n_tasks = recorded
    edited = copy.deepcopy(record)
    frames = edited.robots
    moves = np.flatnonzero((frames.x[1:, 0] != frames.x[:-1, 0]) | (frames.y[1:, 0] != frames.y[:-1, 0]))
    k = int(moves[len(moves) // 2])
    # Robot 0 reads 0 % at step k and is on another cell at k + 1: one move on a flat battery.
    frames.soc[k, 0] = 0.0
    errors = validate_episode(edited, passable, n_tasks)
    assert errors == [f"step {k}->{k + 1}: robot 0 moves from ({frames.x[k, 0]}, {frames.y[k, 0]}) to "
                      f"({frames.x[k + 1, 0]}, {frames.y[k + 1, 0]}) with SOC 0"], errors


def test_standing_still_with_an_empty_battery_is_allowed(recorded):
    record, passable, n_tasks = recorded
    edited = copy.deepcopy(record)
    frames = edited.robots
    still = np.flatnonzero((frames.x[1:, 0] == frames.x[:-1, 0]) & (frames.y[1:, 0] == frames.y[:-1, 0]))
    frames.soc[still, 0] = 0.0
    assert validate_episode(edited, passable, n_tasks) == []
