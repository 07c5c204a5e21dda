"""The replay as Rerun's web viewer shows it in headless Chromium: robots seen on a real episode, none on one without them.

The slow tests serve real recordings and drive the system's Chromium through Playwright; they
skip when either is absent. The others hold heural.replay_view, which judges the screenshots,
to pictures drawn here in the replay's own colours, and the command's bad input to one line.
"""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from matplotlib.colors import to_rgb

from heural.replay import OBSTACLE_COLOR, TASK_COLORS, soc_colors
from heural.replay import main as replay_main
from heural.replay_check import CHROMIUM_NAMES, main
from heural.replay_view import CORE, Box, FloorView, floor_box, look, robot_mask
from heural.run import run
from tests.commandline import assert_one_line


def blank(height=400, width=600) -> np.ndarray:
    return np.ones((height, width, 3))


def outline(image: np.ndarray, box: Box) -> None:
    """Draw the floor's one-pixel outline as the viewer does, in OBSTACLE_COLOR."""
    color = to_rgb(OBSTACLE_COLOR)
    image[box.top, box.left:box.right + 1] = image[box.bottom, box.left:box.right + 1] = color
    image[box.top:box.bottom + 1, box.left] = image[box.top:box.bottom + 1, box.right] = color


def disc(image: np.ndarray, y: int, x: int, color, radius: int = 4) -> int:
    """Fill a disc in `color` (RGB floats), darkened towards its rim as the viewer shades points; its pixel count."""
    yy, xx = np.mgrid[:image.shape[0], :image.shape[1]]
    r = np.hypot(yy - y, xx - x)
    inside = r <= radius
    image[inside] = np.asarray(color)[None, :] * (1 - 0.3 * r[inside, None] / radius)
    return int(inside.sum())


FLOOR = Box(top=40, bottom=340, left=100, right=420)


def test_the_floor_is_the_largest_outlined_box_also_with_a_dock_on_its_edge_and_lines_beside_it():
    image = blank(height=460)
    outline(image, FLOOR)
    image[120:130, 98:104] = to_rgb("#17becf")  # a dock on the left edge hides 10 rows of it
    for y in range(45, 340, 10):  # destinations along the right edge, and robots at them, hide a third of it
        image[y:y + 3, 418:423] = to_rgb("#e377c2")
    image[30:390, 500] = to_rgb(OBSTACLE_COLOR)  # a time cursor: one long side, no box
    # The time panel's dark bar below: with the floor's sides it makes a box whose sides are 80 % outline,
    # but their last quarter is not.
    image[420:440, 50:590] = to_rgb(OBSTACLE_COLOR)
    assert floor_box(image) == FLOOR
    assert floor_box(blank()) is None


def test_robots_are_counted_by_their_soc_colour_and_tasks_are_not():
    image = blank()
    outline(image, FLOOR)
    robots = sum(disc(image, 100 + 40 * k, 200, soc_colors([soc])[0, :3] / 255) for k, soc in enumerate((5, 50, 95)))
    task = disc(image, 100, 300, to_rgb(TASK_COLORS["picked"]))
    assert task > 0
    mask = robot_mask(FLOOR.inside(image))
    # The pale yellow of 50 % is as saturated as a robot's colour gets: its rim still counts.
    assert mask.sum() == pytest.approx(robots, rel=0.1)
    assert not mask[:, 300 - FLOOR.left - 1 - 4:].any()
    seen = look(image)
    assert (seen.box, seen.robots, seen.robots_seen) == (FLOOR, 3, True)


def test_a_floor_without_robots_or_with_only_lines_of_their_colour_shows_none():
    image = blank()
    outline(image, FLOOR)
    disc(image, 100, 300, to_rgb(TASK_COLORS["in LA"]))
    assert look(image) == FloorView(FLOOR, 0, 0) and not look(image).robots_seen
    # A line 2 pixels wide in a robot's colour (an orange leg under a grey arrow can blend to one) is no robot.
    image[200:202, 150:300] = soc_colors([30])[0, :3] / 255
    assert look(image) == FloorView(FLOOR, 300, 0) and not look(image).robots_seen
    # Nor is a blob 3 pixels across (an arrow's tip under a label's box can blend to one): its core is a pixel.
    image[300:303, 150:153] = soc_colors([30])[0, :3] / 255
    assert look(image).robots == 0
    disc(image, 250, 150, soc_colors([30])[0, :3] / 255, radius=CORE)
    assert look(image).robots == 1 and look(image).robots_seen
    # Robots off the floor, or no floor at all, are not robots on the floor.
    alone = blank()
    disc(alone, 100, 200, soc_colors([95])[0, :3] / 255)
    assert look(alone) == FloorView(None, 0, 0) and not look(alone).robots_seen


@pytest.mark.parametrize("args, fragment", [
    (["missing.rrd"], "missing.rrd: no such file"),
    (["{tmp}/episode.mcap"], "not a Rerun recording (.rrd)"),
    (["{tmp}/episode.rrd", "--timeout", "0"], "--timeout 0: must be positive"),
    (["{tmp}/episode.rrd", "--chromium", "no-such-chromium"], "no Chromium found (no-such-chromium)"),
])
def test_bad_input_is_one_line_and_exit_2(args, fragment, tmp_path, capsys):
    for name in ("episode.mcap", "episode.rrd"):
        (tmp_path / name).write_bytes(b"")
    assert main([arg.format(tmp=tmp_path) for arg in args]) == 2
    captured = capsys.readouterr()
    assert_one_line(captured.err, fragment)
    assert captured.out == ""


def chromium() -> str | None:
    return next(filter(None, map(shutil.which, CHROMIUM_NAMES)), None)


def left_behind(marker: str) -> list[str]:
    """The command lines of processes still running with `marker` in them (a server or a browser the check started)."""
    found = []
    for proc in Path("/proc").iterdir():
        try:
            line = (proc / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
        except OSError:
            continue
        if proc.name.isdigit() and int(proc.name) != os.getpid() and marker in line:
            found.append(line)
    return found


@pytest.fixture
def episode(compose_cfg, tmp_path) -> Path:
    """A short real episode's recording (fifo, 4 robots, 40 tasks on open64, charging) and one with its robots dropped."""
    pytest.importorskip("playwright", reason="the browser extra (Playwright) is not installed")
    if chromium() is None:
        pytest.skip(f"no Chromium on PATH ({', '.join(CHROMIUM_NAMES)})")
    run(compose_cfg(), tmp_path / "run")
    return tmp_path / "run" / "episode.rrd"


@pytest.mark.slow
def test_the_web_viewer_shows_the_robots_of_a_real_episode_and_none_once_they_are_dropped(episode, tmp_path, capsys):
    shot = tmp_path / "shot.png"
    assert main([str(episode), "--screenshot", str(shot)]) == 0
    line = capsys.readouterr().out
    # The episode ends with its 4 robots apart on the floor.
    assert line.startswith("robots seen: 4 robot discs (") and "in the floor view" in line, line
    assert shot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not left_behind(str(tmp_path)) and not left_behind("heural-replay-check-")

    # The same episode cut at 60 % of its record, so that the viewer settles mid-episode with tasks and
    # legs on the floor, and its robots dropped.
    torn = tmp_path / "torn.mcap"
    record = (episode.parent / "episodes" / "fifo_gauss_0.mcap").read_bytes()
    torn.write_bytes(record[:len(record) * 6 // 10])
    assert replay_main([str(torn)]) == 0
    capsys.readouterr()
    robotless = tmp_path / "robotless.rrd"
    subprocess.run([sys.executable, "-m", "rerun_cli", "rrd", "filter", "--drop-entity", "/robots",
                    "--drop-entity", "/robots/trails", "-o", str(robotless), str(torn.with_suffix(".rrd"))],
                   check=True, capture_output=True)
    assert main([str(robotless)]) == 1
    line = capsys.readouterr().out
    # It fails for the robots' sake: the viewer drew the floor, and the floor shows none of them (where
    # an arrow's orange blends with a label's grey, a few pixels take a robot's colour, in no disc).
    assert line.startswith("no robots: 0 robot discs (") and "robot-coloured pixels) in the floor view (" in line, line
    assert not left_behind(str(tmp_path)) and not left_behind("heural-replay-check-")


@pytest.mark.slow
def test_a_check_out_of_time_says_so_and_leaves_no_process_behind(episode, tmp_path, capsys):
    assert main([str(episode), "--timeout", "2"]) == 1
    assert capsys.readouterr().out.startswith(
        "no robots: the viewer drew no floor (the viewer had not settled, stopped at --timeout 2 s)")
    assert not left_behind(str(tmp_path)) and not left_behind("heural-replay-check-")
