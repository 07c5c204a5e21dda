"""`python -m analysis.episode_figure`: a PNG of one step of a small recorded episode, and its bad inputs."""

import subprocess
import sys
from pathlib import Path

import pytest
from matplotlib.image import imread

from matplotlib.colors import to_rgba
from matplotlib.patches import FancyArrowPatch

from analysis.episode_figure import DRAWN_STATES, LABELLED_FLEET, draw, main
from heural.record import EpisodeWriter, load_episode
from heural.replay import TASK_COLORS, tasks_at
from heural.run import run

# analysis/ is not installed: `python -m analysis...` runs from the repository's root.
ROOT = Path(__file__).parents[2]


@pytest.fixture
def mcap(compose_cfg, tmp_path):
    """A small recorded episode on the sorting centre: obstacles, stations, docks, charging."""
    run(compose_cfg("policy=greedy_cost", "layout=sorting64", "charging=true"), tmp_path / "run")
    return tmp_path / "run" / "episodes" / "greedy_cost_gauss_0.mcap"


@pytest.fixture
def tiny_mcap(tmp_path):
    """Steps 0..2 of one robot on a 4 x 3 floor, written by hand."""
    path = tmp_path / "tiny.mcap"
    with EpisodeWriter(path) as writer:
        writer.episode(config={}, seed=0, policy="fifo", layout="tiny", width=4, height=3, obstacles=[[1, 1]],
                       docks=[[0, 0]], stations=None)
        for t in range(3):
            writer.robots(t, x=[t], y=[0], soc=[90.0], state=[0], task=[-1])
    return path


def test_a_version_1_file_draws_as_its_version_2_twin(tmp_path):
    twins = ROOT / "tests" / "record" / "data"
    pictures = []
    for version in (1, 2):
        out = tmp_path / f"v{version}.png"
        assert main([str(twins / f"tiny_v{version}.mcap"), "--out", str(out), "--step", "20"]) == 0
        pictures.append(out.read_bytes())
    assert pictures[0] == pictures[1]


@pytest.mark.parametrize("options", [[], ["--step", "0", "--trail", "0"]], ids=["middle", "first-step"])
def test_figure_of_the_square_floor_is_a_900_by_800_png(mcap, tmp_path, capsys, options):
    out = tmp_path / "figures" / "episode.png"
    assert main([str(mcap), "--out", str(out), *options]) == 0
    assert capsys.readouterr().out == f"figure: {out}\n"
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert imread(out).shape == (800, 900, 4)


def test_a_robot_far_off_the_floor_is_drawn_without_its_label(tmp_path):
    path, out = tmp_path / "off.mcap", tmp_path / "off.png"
    with EpisodeWriter(path) as writer:
        writer.episode(config={}, seed=0, policy="fifo", layout="tiny", width=4, height=3, obstacles=[], docks=[],
                       stations=None)
        writer.robots(0, x=[10**15, 1], y=[0, 1], soc=[90.0, 50.0], state=[0, 0], task=[-1, -1])
    assert main([str(path), "--out", str(out)]) == 0
    assert imread(out).shape == (717, 900, 4)


@pytest.mark.parametrize("fleet", [3, LABELLED_FLEET + 10])
def test_a_fleet_beyond_the_labelled_size_is_drawn_without_ids(tmp_path, fleet):
    path = tmp_path / "fleet.mcap"
    with EpisodeWriter(path) as writer:
        writer.episode(config={}, seed=0, policy="fifo", layout="tiny", width=fleet, height=2, obstacles=[], docks=[],
                       stations=None)
        writer.robots(0, x=list(range(fleet)), y=[0] * fleet, soc=[90.0] * fleet, state=[0] * fleet,
                      task=[-1] * fleet)
    ax = draw(path).axes[0]
    assert [text.get_text() for text in ax.texts] == ([str(j) for j in range(fleet)] if fleet <= LABELLED_FLEET
                                                      else [])


def test_tasks_chooses_which_task_states_are_drawn_as_arrows(mcap):
    record = load_episode(mcap)
    t = int(record.robots.t[len(record.robots) // 2])
    states = [task.state for task in tasks_at(record.tasks, t).values()]
    assert {"in LA", "assigned"} <= set(states)

    def arrows(task_states):
        ax = draw(mcap, t, task_states=task_states).axes[0]
        return [patch.get_facecolor() for patch in ax.patches if isinstance(patch, FancyArrowPatch)]

    everything = arrows(tuple(DRAWN_STATES.values()))
    assert len(everything) == sum(state in DRAWN_STATES.values() for state in states)
    assert arrows(("in LA",)) == [to_rgba(TASK_COLORS["in LA"])] * states.count("in LA")
    assert arrows(()) == []


def exit_code(argv: list[str]) -> int:
    """main's exit code, also when argparse exits on a usage error."""
    try:
        return main(argv)
    except SystemExit as exit:
        return exit.code


@pytest.mark.parametrize("options, message", [
    (["--step", "3"], "--step 3: the recording holds steps 0..2"),
    (["--trail", "-1"], "--trail -1: must be >= 0"),
    (["--step", "x"], "argument --step: invalid int value: 'x' (see --help)"),
    (["--tasks", "waiting"], "argument --tasks: invalid choice: 'waiting' (choose from 'la', 'assigned', 'picked') "
                             "(see --help)"),
], ids=["step-out-of-range", "negative-trail", "step-not-int", "unknown-task-state"])
def test_bad_options_are_one_line_and_exit_code_2(tiny_mcap, tmp_path, capsys, options, message):
    out = tmp_path / "episode.png"
    assert exit_code([str(tiny_mcap), "--out", str(out), *options]) == 2
    assert capsys.readouterr().err == f"error: {message}\n"
    assert not out.exists()


@pytest.mark.parametrize("content", [None, b"not an mcap file"], ids=["missing", "not-mcap"])
def test_bad_file_is_one_line_and_exit_code_2(tmp_path, content):
    path = tmp_path / "episode.mcap"
    if content is not None:
        path.write_bytes(content)
    out = tmp_path / "episode.png"
    result = subprocess.run([sys.executable, "-m", "analysis.episode_figure", str(path), "--out", str(out)],
                            capture_output=True, text=True, cwd=ROOT)
    assert result.returncode == 2
    (line,) = result.stderr.splitlines()
    assert line.startswith(f"error: {path}")
    assert not out.exists()
