"""Issue 12's scale table: each planner on the Moving AI warehouse map, 100 to 1,600 robots.

    python -m heural.bench scale [--fleet N ...] [--planner astar pibt solver] [--limit SECONDS]
                                 [--plot PATH] [--tasks-per-robot 20] [KEY=VALUE ...]

Every run is issue 12's: fifo on `layout=movingai layout.map=warehouse-10-20-10-2-1.map`
(161 x 63, 5,699 free cells, 8 docks), charging at 0.1 % a move, 20 tasks per robot from the
first "similar" test list (gauss), recording off; `KEY=VALUE` overrides go to every run (for
instance `charging=false`: the planners without the docks). Each (planner, fleet) runs in a
fresh process, so that its peak memory is its own, after a warm-up episode of a few tasks
that loads the compiled kernels. A run still going after `--limit` seconds is stopped and
shown as over the limit; one that raises Stuck, as stuck. Planner `solver` is PIBT alone on a
stream of random goals (heural.bench.solver), the ceiling before any warehouse rule.

Per run: tasks per step (tasks over the makespan), wait steps per move, utilization, how the
docks are used (the robots waiting for one, on average over the episode, and the share of the
docks' steps spent charging: with charging, 8 docks bound the throughput of a large fleet),
moves made at 0 % SOC, ms per task (the run's CPU time over its tasks, so that other jobs on a
shared machine do not count; its wall time beside it), peak resident memory. Then issue 12's
targets for PIBT, met or missed, and a PNG of tasks per step against the fleet. Nothing is
asserted: timings are noisy.
The processes import only what their run needs (the solver alone leaves out the configs, the
agent and torch), so that each peak is the run's own.
"""

import json
import resource
import subprocess
import sys
import time

import numpy as np

from heural.errors import ConfigError, OneLineParser
from heural.sim.fleet import CHARGING, TO_DOCK
from heural.sim.observer import Observer

FLEETS = (100, 200, 400, 800, 1600)
PLANNERS = ("astar", "pibt", "solver")
MAP = "warehouse-10-20-10-2-1.map"
BASE = ["policy=fifo", "layout=movingai", f"layout.map={MAP}", "charging=true", "battery.discharge_per_move=0.1"]
WARM_UP_TASKS = 20
SOLVER_STEPS = 3000
# Issue 12: today's space-time A* at 800 robots, and the targets for the new planner.
TODAY_TASKS_PER_STEP_800 = 0.368
TARGET_MS_PER_TASK_800 = 1.0
TARGET_PEAK_MIB = 2048


class DockUse(Observer):
    """Counts the robot-steps spent waiting for a dock and charging on one."""

    def __init__(self):
        self.waiting = self.charging = 0

    def advance(self, wh, until: int) -> None:
        f, span = wh.fleet, until - wh.t
        self.waiting += span * int(np.count_nonzero((f.state == TO_DOCK) & f.waiting))
        self.charging += span * int(np.count_nonzero(f.state == CHARGING))


def run_one(planner: str, fleet: int, tasks_per_robot: int, overrides: list[str]) -> dict:
    """One run in this process (the parent reads the JSON it prints)."""
    if planner == "solver":
        from heural.bench.solver import measure

        r = measure(MAP, fleet, SOLVER_STEPS, seed=0)
        return {"tasks": r["tasks"], "makespan": SOLVER_STEPS, "moves": r["moves"], "wait_steps": r["waits"],
                "cpu_seconds": r["cpu_seconds"], "seconds": r["cpu_seconds"], **_peak()}
    from hydra import compose, initialize_config_dir

    from heural.build import build, list_seed
    from heural.config import CONF_DIR, load_option
    from heural.policies import make_policy
    from heural.policies.episode import run_episode
    from heural.sim.datasets import generate
    from heural.sim.motion import Stuck

    tasks = tasks_per_robot * fleet
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
        cfg = compose("config", overrides=[*BASE, f"planner={planner}", f"fleet={fleet}", f"tasks={tasks}", *overrides])
    run = build(cfg)
    setup, config = run.setup, run.config
    dataset = load_option("dataset", config.dataset.name)
    seed = list_seed(config.eval.test_seed, config.dataset.name, 0)
    policy = make_policy(load_option("policy", "fifo"))
    try:
        run_episode(setup, policy, generate(dataset, WARM_UP_TASKS, setup.layout, fleet, config.charging, seed))
        docks = DockUse()
        started = time.process_time()
        summary = run_episode(setup, policy, generate(dataset, tasks, setup.layout, fleet, config.charging, seed),
                              docks)
    except Stuck as err:
        return {"stuck": str(err), **_peak()}
    span = summary["makespan"]
    return {"tasks": tasks, "cpu_seconds": time.process_time() - started,
            "dock_queue": docks.waiting / span, "docks_charging": docks.charging / (len(setup.layout.docks) * span),
            **{k: summary[k] for k in ("makespan", "moves", "wait_steps", "utilization", "empty_moves", "seconds")},
            **_peak()}


def _peak() -> dict:
    return {"peak_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}


def measure(planner: str, fleet: int, tasks_per_robot: int, overrides: list[str], limit: float) -> dict:
    """One run in a fresh process: its figures, or {"over": limit}, or {"stuck": message}."""
    command = [sys.executable, "-m", "heural.bench", "scale", "--one", planner, "--fleet", str(fleet),
               "--tasks-per-robot", str(tasks_per_robot), *overrides]
    try:
        out = subprocess.run(command, capture_output=True, text=True, timeout=limit)
    except subprocess.TimeoutExpired:
        return {"over": limit}
    if out.returncode:
        lines = out.stderr.strip().splitlines() or [f"exit code {out.returncode}"]
        raise ConfigError(f"scale: {planner}, {fleet} robots: {lines[-1].removeprefix('error: ')}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def tasks_per_step(r: dict) -> float | None:
    return r["tasks"] / r["makespan"] if "tasks" in r else None


def ms_per_task(r: dict) -> float:
    return 1e3 * r["cpu_seconds"] / max(r["tasks"], 1)


def table(results: dict, overrides: list[str], tasks_per_robot: int, limit: float) -> str:
    """The Markdown table of `results` {(planner, fleet): figures}, and issue 12's targets."""
    from heural.bench.table import machine

    setting = " ".join(overrides) if overrides else "as issue 12"
    lines = [f"Machine: {machine()}", "",
             f"fifo on {MAP}, charging at 0.1 % a move, {tasks_per_robot} tasks per robot (gauss), recording off; "
             f"overrides: {setting}; each run in a fresh process, at most {limit:g} s; ms per task is CPU time "
             f"(wall time in brackets). `solver`: PIBT alone, {SOLVER_STEPS:,} steps of random goals.", "",
             "| planner | robots | tasks | makespan | tasks / step | wait steps / move | utilization "
             "| waiting for a dock | docks charging | moves at 0 % | ms / task | peak MiB |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for (planner, fleet), r in results.items():
        if "over" in r:
            cells = ["", "", f"over the limit ({r['over']:g} s)", *[""] * 7]
        elif "stuck" in r:
            cells = ["", "", f"stuck: {r['stuck']}", *[""] * 6, f"{r['peak_mib']:.0f}"]
        else:
            sim = "utilization" in r
            cells = [f"{r['tasks']:,}", f"{r['makespan']:,}", f"{tasks_per_step(r):.3f}",
                     f"{r['wait_steps'] / max(r['moves'], 1):.2f}",
                     *((f"{r['utilization']:.2f}", f"{r['dock_queue']:.1f}", f"{r['docks_charging']:.2f}",
                        f"{r['empty_moves']:,}") if sim else [""] * 4),
                     f"{ms_per_task(r):.2f} ({1e3 * r['seconds'] / max(r['tasks'], 1):.2f})", f"{r['peak_mib']:.0f}"]
        lines.append("| " + " | ".join([planner, f"{fleet:,}", *cells]) + " |")
    return "\n".join(lines + ["", *targets({f: r for (p, f), r in results.items() if p == "pibt"})])


def targets(pibt: dict) -> list[str]:
    """Issue 12's targets for the PIBT runs `pibt` {fleet: figures}, each met or MISSED."""
    if not pibt:
        return []

    def verdict(ok: bool) -> str:
        return "met" if ok else "MISSED"

    lines = ["Issue 12's targets, PIBT:"]
    rising = [f for f in sorted(pibt) if f <= 800]
    if len(rising) > 1:
        tps = [tasks_per_step(pibt[f]) for f in rising]
        ok = None not in tps and all(b > a for a, b in zip(tps, tps[1:]))
        shown = ", ".join("-" if v is None else f"{v:.3f}" for v in tps)
        lines.append(f"- throughput rises with every doubling, {rising[0]} to {rising[-1]} robots ({shown}): {verdict(ok)}")
    if 800 in pibt:
        r = pibt[800]
        tps = tasks_per_step(r)
        lines.append(f"- 800 robots, >= 2 x {TODAY_TASKS_PER_STEP_800} tasks / step: "
                     f"{'-' if tps is None else f'{tps:.3f}'}, {verdict(tps is not None and tps >= 2 * TODAY_TASKS_PER_STEP_800)}")
        ms = ms_per_task(r) if tps is not None else None
        lines.append(f"- 800 robots, <= {TARGET_MS_PER_TASK_800:g} ms / task: {'-' if ms is None else f'{ms:.2f}'}, "
                     f"{verdict(ms is not None and ms <= TARGET_MS_PER_TASK_800)}")
    if 1600 in pibt:
        r = pibt[1600]
        why = "finished" if "tasks" in r else ("over the limit" if "over" in r else "stuck")
        lines.append(f"- 1,600 robots finish without Stuck: {why}, {verdict('tasks' in r)}")
    peaks = [r["peak_mib"] for r in pibt.values() if "peak_mib" in r]
    if peaks:
        lines.append(f"- peak memory <= {TARGET_PEAK_MIB} MiB: {max(peaks):.0f}, {verdict(max(peaks) <= TARGET_PEAK_MIB)}")
    return lines


def plot(results: dict, path: str, overrides: list[str]) -> None:
    """Tasks per step against the fleet, one line per planner, as a PNG at `path`."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    for planner in dict.fromkeys(p for p, _ in results):
        points = [(f, tasks_per_step(r)) for (p, f), r in results.items() if p == planner and "tasks" in r]
        if points:
            ax.plot(*zip(*points), marker="o", label="PIBT alone (no warehouse rules)" if planner == "solver" else planner,
                    linestyle="--" if planner == "solver" else "-")
    ax.axhline(2 * TODAY_TASKS_PER_STEP_800, color="grey", linewidth=0.8, linestyle=":", label="issue 12's target at 800")
    ax.set_xscale("log", base=2)
    fleets = sorted({f for _, f in results})
    ax.set_xticks(fleets, [f"{f:,}" for f in fleets])
    ax.set_xlabel("robots")
    ax.set_ylabel("tasks per step")
    ax.set_title(f"{MAP}, fifo" + (f", {' '.join(overrides)}" if overrides else ", charging at 0.1 % a move"), fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv: list[str]) -> None:
    parser = OneLineParser(prog="python -m heural.bench scale", description=__doc__.splitlines()[0])
    parser.add_argument("--fleet", type=int, nargs="+", default=list(FLEETS), help="fleet sizes, one run each")
    parser.add_argument("--planner", nargs="+", choices=PLANNERS, default=list(PLANNERS), help="planners to run")
    parser.add_argument("--limit", type=float, default=1800.0, help="seconds a run may take before it is stopped")
    parser.add_argument("--plot", default="scale.png", help="where to write the PNG of tasks per step")
    parser.add_argument("--tasks-per-robot", type=int, default=20, help="tasks per episode, per robot")
    parser.add_argument("--one", metavar="PLANNER", help="(internal) one run in this process, as JSON")
    parser.add_argument("overrides", nargs="*", metavar="KEY=VALUE", help="config overrides for every run")
    args = parser.parse_args(argv)
    if args.tasks_per_robot < 1 or args.limit <= 0 or min(args.fleet) < 1:
        parser.error("--tasks-per-robot and --fleet must be >= 1 and --limit > 0")
    if args.one:
        print(json.dumps(run_one(args.one, args.fleet[0], args.tasks_per_robot, args.overrides)))
        return
    results = {}
    for planner in args.planner:
        for fleet in args.fleet:
            print(f"scale: {planner}, {fleet} robots", file=sys.stderr, flush=True)
            results[planner, fleet] = measure(planner, fleet, args.tasks_per_robot, args.overrides, args.limit)
    print(table(results, args.overrides, args.tasks_per_robot, args.limit))
    plot(results, args.plot, args.overrides)
    print(f"\nplot: {args.plot}")
