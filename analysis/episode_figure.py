"""`python -m analysis.episode_figure FILE.mcap --out PNG [--step T] [--trail N] [--tasks S ...]`: one step of an episode.

Draws the floor at step T (default: the middle of the recording) from the MCAP record, as
the README shows it: obstacles dark, docks and stations marked, robots coloured by SOC with
their ids, each robot's trail over the last N steps and the rest of its planned leg (dashed),
and the tasks in the LA, assigned or picked (`--tasks` chooses which of the three) as arrows
origin -> destination coloured by state. A fleet of more than LABELLED_FLEET robots is drawn
with smaller markers and no ids: at hundreds of robots the ids cover the floor, and so do the
arrows of every assigned and picked task (`--tasks la` draws the LA's alone).
The state at T is rebuilt by `heural.replay`'s functions, with its colours, so the picture
matches the Rerun replay. The PNG is 900 pixels wide and as high as the floor's shape
needs, 800 for a square floor.
"""

import sys
from pathlib import Path

import numpy as np
from matplotlib.cm import ScalarMappable
from matplotlib.collections import LineCollection
from matplotlib.colors import ListedColormap, Normalize, to_rgba
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import FancyArrowPatch

from heural.files import atomic_write
from heural.errors import ConfigError, OneLineParser, exit_code
from heural.record import EpisodeRecord, load_episode
from heural.replay import (
    DESTINATION_COLOR, DOCK_COLOR, LEG_COLORS, OBSTACLE_COLOR, ORIGIN_COLOR, SOC_CMAP, TASK_COLORS, TRAIL_COLOR,
    TRAIL_STEPS, plan_snapshots, tasks_at, trail,
)

# Figure width and greatest height in inches at DPI: 900 x 800 pixels for a square floor.
WIDTH, MAX_HEIGHT, DPI = 9.0, 8.0, 100
# About the width the floor gets, and the height of the title, axis labels and legend.
FLOOR_WIDTH, MARGINS = 7.3, 1.7
FLOOR_COLOR = "#f4f3ee"
# The task states drawn, by their --tasks names; waiting tasks (often hundreds) would hide the rest.
DRAWN_STATES = {"la": "in LA", "assigned": "assigned", "picked": "picked"}
# Robots drawn with their ids, at ROBOT_SIZE (points^2); a larger fleet gets FLEET_SIZE and no ids.
LABELLED_FLEET, ROBOT_SIZE, FLEET_SIZE = 50, 150, 30


def draw(path: Path, t: int | None = None, trail_steps: int = TRAIL_STEPS,
         task_states: tuple[str, ...] = tuple(DRAWN_STATES.values())) -> Figure:
    """The figure of the episode recorded at `path` at step t (None: the middle recorded step), with the
    tasks in `task_states` (of DRAWN_STATES' values) drawn."""
    record = load_episode(path)
    episode, robots = record.episode, record.robots
    if not len(robots):
        raise ConfigError(f"{path}: no /robots message (the recording ends before the first step)")
    if t is None:
        t = int(robots.t[len(robots) // 2])
    matches = np.flatnonzero(robots.t == t)
    if not len(matches):
        raise ConfigError(f"--step {t}: the recording holds steps {robots.t[0]}..{robots.t[-1]}")
    if trail_steps < 0:
        raise ConfigError(f"--trail {trail_steps}: must be >= 0")
    k = int(matches[0])
    xy = robots.xy
    width, height = episode["width"], episode["height"]

    fig = Figure(figsize=(WIDTH, min(MAX_HEIGHT, FLOOR_WIDTH * height / width + MARGINS)), dpi=DPI,
                 layout="constrained")
    ax = fig.add_subplot()

    # Floor, obstacles, docks, stations
    blocked = np.zeros((height, width), np.int8)
    for x, y in episode["obstacles"]:
        blocked[y, x] = 1
    ax.imshow(blocked, cmap=ListedColormap([FLOOR_COLOR, OBSTACLE_COLOR]), vmin=0, vmax=1,
              extent=(-0.5, width - 0.5, height - 0.5, -0.5), interpolation="nearest", zorder=0)
    legend = []
    if episode["docks"]:
        docks = np.array(episode["docks"])
        ax.scatter(docks[:, 0], docks[:, 1], marker="s", s=60, facecolor="none", edgecolor=DOCK_COLOR,
                   linewidth=2.0, zorder=1)
        legend.append(Line2D([], [], ls="", marker="s", ms=7, mfc="none", mec=DOCK_COLOR, mew=2.0, label="dock"))
    if episode["stations"]:
        for name, marker, color in (("origins", "^", ORIGIN_COLOR), ("destinations", "v", DESTINATION_COLOR)):
            cells = np.array(episode["stations"][name]).reshape(-1, 2)
            ax.scatter(cells[:, 0], cells[:, 1], marker=marker, s=14, color=color, zorder=1)
            legend.append(Line2D([], [], ls="", marker=marker, ms=5, color=color, label=name[:-1]))

    # Trails, fading with age
    if trail_steps > 1:
        past = trail(xy, k, trail_steps)
        segments = np.stack([past[:-1], past[1:]], axis=2).transpose(1, 0, 2, 3).reshape(-1, 2, 2)
        colors = np.tile(to_rgba(TRAIL_COLOR, 1.0), (len(segments), 1))
        colors[:, 3] = np.tile(np.linspace(0.1, 0.8, len(past) - 1), robots.n)
        ax.add_collection(LineCollection(segments, colors=colors, linewidths=3.0, capstyle="butt", zorder=2))
        legend.append(Line2D([], [], color=TRAIL_COLOR, lw=3.0, label=f"trail, {trail_steps} steps"))

    # Planned legs, dashed
    (remaining,) = plan_snapshots(record.plans, [t])
    for leg, cells in remaining.values():
        ax.plot(cells[:, 0], cells[:, 1], ls="--", lw=1.6, color=LEG_COLORS[leg], zorder=3)
    legend += [Line2D([], [], ls="--", lw=1.6, color=color, label=f"plan {leg.replace('_', ' ')}")
               for leg, color in LEG_COLORS.items()]

    # Tasks, origin -> destination
    open_tasks = tasks_at(record.tasks, t)
    for task in open_tasks.values():
        if task.state in task_states:
            ax.add_patch(FancyArrowPatch(task.origin, task.dest, arrowstyle="-|>", mutation_scale=12, lw=1.4,
                                         color=TASK_COLORS[task.state], shrinkA=0, shrinkB=0, zorder=4))
            ax.scatter(*task.origin, s=12, color=TASK_COLORS[task.state], zorder=4)
    legend += [Line2D([], [], lw=1.4, marker=">", ms=5, color=TASK_COLORS[state], label=f"task {state}")
               for state in task_states]

    # Robots, coloured by SOC
    soc_norm = Normalize(0.0, 100.0)
    labelled = robots.n <= LABELLED_FLEET
    ax.scatter(xy[k, :, 0], xy[k, :, 1], c=robots.soc[k], cmap=SOC_CMAP, norm=soc_norm,
               s=ROBOT_SIZE if labelled else FLEET_SIZE, edgecolors="black", linewidths=0.8 if labelled else 0.4,
               zorder=5)
    for robot, (x, y) in enumerate(xy[k] if labelled else ()):
        # Only on the floor: a label far off it (which the validator would refuse) breaks the PNG's renderer.
        if 0 <= x < width and 0 <= y < height:
            ax.text(x, y, str(robot), ha="center", va="center", fontsize=6.5, fontweight="bold", zorder=6)
    fig.colorbar(ScalarMappable(soc_norm, SOC_CMAP), ax=ax, label="robot SOC (%)", shrink=0.75, pad=0.02)

    ax.set_xlim(-0.5, width - 0.5)
    ax.set_ylim(height - 0.5, -0.5)
    ax.set_aspect("equal")
    ax.set_xlabel("x (column)")
    ax.set_ylabel("y (row)")
    fig.legend(handles=legend, loc="outside lower center", ncol=4, frameon=False, fontsize=8)
    ax.set_title(_title(record, t, robots.t[-1], open_tasks), fontsize=10)
    return fig


def _title(record: EpisodeRecord, t: int, last: int, open_tasks: dict) -> str:
    """Two lines: what ran and where, then how far the episode is at step t."""
    episode, config = record.episode, record.episode["config"]
    charging = "on" if config.get("charging") else "off"
    delivered = sum(1 for event in record.tasks if event["event"] == "delivered" and event["t"] <= t)
    cost = sum(d["cost"] for d in record.decisions if d["t"] <= t)
    in_la = sum(1 for task in open_tasks.values() if task.state == "in LA")
    return (f"{episode['policy']} on {episode['layout']}: step {t} of {last}{'' if record.complete else ' (torn)'}\n"
            f"{config.get('fleet')} robots, LA {config.get('la')}, charging {charging}; "
            f"{delivered} of {config.get('tasks')} tasks delivered, {in_la} in LA, cumulative cost {cost:.1f}")


def save(fig: Figure, out: Path) -> None:
    """Write `fig` as the PNG `out`, atomically (heural.files)."""
    atomic_write(out, lambda tmp: fig.savefig(tmp, dpi=DPI, format="png"))


def main(argv: list[str] | None = None) -> int:
    parser = OneLineParser(prog="python -m analysis.episode_figure", description=__doc__.splitlines()[0])
    parser.add_argument("mcap", type=Path, help="an episode's MCAP file, e.g. runs/.../episodes/ppo_gauss_0.mcap")
    parser.add_argument("--out", type=Path, required=True, help="the PNG to write")
    parser.add_argument("--step", type=int, help="the step drawn (default: the middle recorded step)")
    parser.add_argument("--trail", type=int, default=TRAIL_STEPS, help="steps of past positions per robot")
    parser.add_argument("--tasks", nargs="*", choices=list(DRAWN_STATES), default=list(DRAWN_STATES),
                        help="the task states drawn as arrows (default: all three; none: no arrows)")
    args = parser.parse_args(argv)
    states = tuple(DRAWN_STATES[name] for name in args.tasks)
    if code := exit_code(lambda: save(draw(args.mcap, args.step, args.trail, states), args.out)):
        return code
    print(f"figure: {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
