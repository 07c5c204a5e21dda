"""Each planner on the Moving AI warehouse map, 100 to 1,600 robots: throughput, time and memory, measured.

    python -m heural.bench scale [--fleet N ...] [--planner astar pibt solver] [--limit SECONDS]
                                 [--plot PATH] [--data PATH] [--note TEXT] [--tasks-per-robot 20] [KEY=VALUE ...]
    python -m heural.bench scale --from DATA.json [--plot PATH]

Every run is fifo on `layout=movingai layout.map=warehouse-10-20-10-2-1.map` (161 x 63, 5,699
free cells), charging at 0.1 % a move with one dock per 8 robots (`layout.robots_per_dock=8`:
a busy dock sustains 16 moving robots, docs/model.md, The battery and the docks) and the
`reserve` dock rule, 20 tasks per robot from the first "similar" test list (gauss), recording
off; `KEY=VALUE` overrides go to every run (for instance `charging=false`: the planners on the
same floor without charging). Each (planner, fleet) runs in a fresh
process, so that its peak memory is its own, after a warm-up episode of a few tasks that
loads the compiled kernels. A run still going after `--limit` seconds is stopped and shown
as over the limit; one that raises Stuck, as stuck. Planner `solver` is PIBT alone on a
stream of random goals (heural.bench.solver), the ceiling before any warehouse rule.

Per run: tasks per step (tasks over the makespan), wait steps per move, utilization, how the
docks are used (the robots waiting for one, on average over the episode, and the episode's
`dock_use`, the share of the docks' steps spent charging: heural.sim.episode.metrics),
moves made at 0 % SOC (none since a robot at 0 % cannot move) and the robots that ran flat
(`strandings`: stranded where they stood until their rescue), ms per task (the run's CPU time over its tasks, so that other jobs on a
shared machine do not count; its wall time beside it), peak resident memory. The figures go
to `--data` as JSON with the command, the commit and the machine, and the Markdown table and
the PNG are rendered from them (heural.bench.scale_report); `--from` renders a data file
written before, without measuring. Nothing is asserted: timings are noisy.
The processes import only what their run needs (the solver alone leaves out the configs, the
agent and torch), so that each peak is the run's own.
"""

import json
import resource
import shlex
import subprocess
import sys
import time

import numpy as np

from heural.bench import scale_report
from heural.errors import ConfigError, OneLineParser
from heural.sim.episode.fleet import TO_DOCK
from heural.sim.episode.observer import Observer

FLEETS = (100, 200, 400, 800, 1600)
PLANNERS = ("astar", "pibt", "solver")
MAP = "warehouse-10-20-10-2-1.map"
BASE = ["policy=fifo", "layout=movingai", f"layout.map={MAP}", "charging=true", "battery.discharge_per_move=0.1",
        "battery.dock_rule=reserve", "layout.n_docks=null", "layout.robots_per_dock=8"]
WARM_UP_TASKS = 20
SOLVER_STEPS = 3000


class DockQueue(Observer):
    """Counts the robot-steps spent waiting for a dock (the docks' own use is the episode's `dock_use`)."""

    def __init__(self):
        self.waiting = 0

    def advance(self, wh, events, until: int) -> None:
        f = wh.fleet
        self.waiting += (until - wh.t) * int(np.count_nonzero((f.state == TO_DOCK) & f.waiting))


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
    from heural.schema import DEVELOPMENT_STREAM
    from heural.sim.world.datasets import generate
    from heural.sim.motion.protocol import Stuck

    tasks = tasks_per_robot * fleet
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
        cfg = compose("config", overrides=[*BASE, f"planner={planner}", f"fleet={fleet}", f"tasks={tasks}", *overrides])
    run = build(cfg)
    setup, config = run.setup, run.config
    dataset = load_option("dataset", config.dataset.name)
    seed = list_seed(DEVELOPMENT_STREAM, config.dataset.name, 0)
    policy = make_policy(load_option("policy", "fifo"))
    try:
        run_episode(setup, policy, generate(dataset, WARM_UP_TASKS, setup.layout, fleet, config.charging, seed))
        docks = DockQueue()
        started = time.process_time()
        summary = run_episode(setup, policy, generate(dataset, tasks, setup.layout, fleet, config.charging, seed),
                              docks)
    except Stuck as err:
        return {"stuck": str(err), **_peak()}
    span = summary["makespan"]
    return {"tasks": tasks, "cpu_seconds": time.process_time() - started,
            "dock_queue": docks.waiting / span, "docks_charging": summary["dock_use"],
            **{k: summary[k] for k in ("makespan", "moves", "wait_steps", "utilization", "empty_moves", "strandings",
                                        "seconds")},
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


def commit() -> str:
    """The git commit the measuring tree is at, `-dirty` if it has changes; "unknown" outside a git checkout."""
    try:
        out = subprocess.run(["git", "describe", "--always", "--dirty"], capture_output=True, text=True, check=True)
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
    return out.stdout.strip()


def measure_all(args, argv: list[str]) -> dict:
    """Every (planner, fleet) of `args`, one fresh process each, as a data file's contents (scale_report)."""
    from heural.bench.table import machine

    runs = []
    for planner in args.planner:
        for fleet in args.fleet:
            print(f"scale: {planner}, {fleet} robots", file=sys.stderr, flush=True)
            raw = measure(planner, fleet, args.tasks_per_robot, args.overrides, args.limit)
            runs.append({"planner": planner, "fleet": fleet, **scale_report.figures(raw)})
    return {"command": " ".join(["python -m heural.bench scale", *map(shlex.quote, argv)]), "commit": commit(),
            "note": args.note, "machine": machine(), "map": MAP, "tasks_per_robot": args.tasks_per_robot,
            "limit": args.limit, "overrides": args.overrides, "solver_steps": SOLVER_STEPS, "runs": runs}


def main(argv: list[str]) -> None:
    parser = OneLineParser(prog="python -m heural.bench scale", description=__doc__.splitlines()[0])
    parser.add_argument("--fleet", type=int, nargs="+", default=list(FLEETS), help="fleet sizes, one run each")
    parser.add_argument("--planner", nargs="+", choices=PLANNERS, default=list(PLANNERS), help="planners to run")
    parser.add_argument("--limit", type=float, default=1800.0, help="seconds a run may take before it is stopped")
    parser.add_argument("--plot", default="scale.png", help="where to write the PNG of tasks per step")
    parser.add_argument("--data", default="scale.json", help="where to write the measurements as JSON")
    parser.add_argument("--note", default="", help="a word on how the machine was shared, kept with the data")
    parser.add_argument("--from", dest="source", metavar="DATA", help="render this data file instead of measuring")
    parser.add_argument("--tasks-per-robot", type=int, default=20, help="tasks per episode, per robot")
    parser.add_argument("--one", metavar="PLANNER", help="(internal) one run in this process, as JSON")
    parser.add_argument("overrides", nargs="*", metavar="KEY=VALUE", help="config overrides for every run")
    args = parser.parse_args(argv)
    if args.tasks_per_robot < 1 or args.limit <= 0 or min(args.fleet) < 1:
        parser.error("--tasks-per-robot and --fleet must be >= 1 and --limit > 0")
    if args.one:
        print(json.dumps(run_one(args.one, args.fleet[0], args.tasks_per_robot, args.overrides)))
        return
    if args.source:
        data, path = scale_report.load(args.source), args.source
    else:
        data, path = measure_all(args, argv), args.data
        scale_report.save(data, path)
    scale_report.plot(data, args.plot)
    print(scale_report.markdown(data, path, args.plot))
