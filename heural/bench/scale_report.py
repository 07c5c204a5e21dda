"""The scale measurements as data, and the Markdown table and the PNG rendered from them.

`python -m heural.bench scale` measures (heural.bench.scale) and writes what it measured as a
small JSON file; the table and the plot are rendered from that file alone, so a committed
table (results/scale/) is regenerated from committed data without rerunning an hour of
benchmarks: `python -m heural.bench scale --from results/scale/charging.json --plot
docs/scale.png`. The file says how it was measured (the command, the commit, the machine,
the setting) and holds one entry per (planner, fleet): its figures, `{"over": seconds}` for
a run stopped at the time limit, or `{"stuck": message}`.

A run's figures are what the table shows: tasks, makespan, wait steps per move, utilization,
robots waiting for a dock and the share of the docks' steps spent charging (both averaged
over the episode), moves made at 0 % SOC, CPU and wall ms per task, peak MiB. Tasks per step
is tasks over makespan, computed where it is shown. Beside the table, PIBT's figures over
A*'s at each fleet both ran, from the same measurements.
"""

import json
from pathlib import Path

from heural.errors import ConfigError

# A run's figures in the data file; the solver's rows (PIBT alone) have no utilization or docks.
FIGURES = ("tasks", "makespan", "wait_steps_per_move", "utilization", "dock_queue", "docks_charging",
           "empty_moves", "strandings", "ms_per_task", "ms_per_task_wall", "peak_mib")
# The figures the solver's rows (PIBT alone, no warehouse) leave null.
OPTIONAL = ("utilization", "dock_queue", "docks_charging", "empty_moves", "strandings")
# What the data file says about how it was measured.
HEADER = ("command", "commit", "note", "machine", "map", "tasks_per_robot", "limit", "overrides", "solver_steps")


def figures(raw: dict) -> dict:
    """A run's figures from what its process reported (heural.bench.scale.run_one), or its over/stuck entry."""
    if "over" in raw:
        return {"over": raw["over"]}
    if "stuck" in raw:
        return {"stuck": raw["stuck"], "peak_mib": raw["peak_mib"]}
    tasks = raw["tasks"]
    return {"tasks": tasks, "makespan": raw["makespan"],
            "wait_steps_per_move": raw["wait_steps"] / max(raw["moves"], 1),
            **{k: raw.get(k) for k in OPTIONAL},
            "ms_per_task": 1e3 * raw["cpu_seconds"] / max(tasks, 1),
            "ms_per_task_wall": 1e3 * raw["seconds"] / max(tasks, 1), "peak_mib": raw["peak_mib"]}


def tasks_per_step(r: dict) -> float | None:
    """Tasks over makespan: the throughput of a run that finished (None otherwise)."""
    return r["tasks"] / r["makespan"] if "tasks" in r else None


def save(data: dict, path) -> None:
    """Write `data` as JSON, one line per header key and per run, so that a change to one run is a one-line diff."""
    header = [f" {json.dumps(k)}: {json.dumps(data[k])}," for k in HEADER]
    runs = ",\n".join(f"  {json.dumps(r)}" for r in data["runs"])
    Path(path).write_text("{\n" + "\n".join(header) + '\n "runs": [\n' + runs + "\n ]\n}\n")


def load(path) -> dict:
    """A data file written by `save`, every entry checked; anything else is one ConfigError line."""
    try:
        data = json.loads(Path(path).read_text())
    except OSError as err:
        raise ConfigError(f"{path}: cannot be read ({err.strerror})") from None
    except ValueError as err:
        raise ConfigError(f"{path}: not JSON ({err})") from None
    missing = [k for k in (*HEADER, "runs") if not isinstance(data, dict) or k not in data]
    if missing:
        raise ConfigError(f"{path}: not a scale data file: no {', '.join(missing)}")
    if not isinstance(data["runs"], list):
        raise ConfigError(f"{path}: runs must be a list")
    for i, run in enumerate(data["runs"]):
        keys = set(run) - {"planner", "fleet"} if isinstance(run, dict) else set()
        if not (isinstance(run, dict) and {"planner", "fleet"} <= set(run)
                and (keys == set(FIGURES) or keys == {"over"} or keys == {"stuck", "peak_mib"})):
            raise ConfigError(f"{path}: runs[{i}] must hold planner, fleet and either {', '.join(FIGURES)}, "
                              f"or over, or stuck and peak_mib")
        bad = [k for k in keys - {"stuck"} if not _number(run[k], optional=k in OPTIONAL)]
        if bad or not _number(run["fleet"]) or not isinstance(run["planner"], str):
            raise ConfigError(f"{path}: runs[{i}]: {', '.join(sorted(bad)) or 'planner or fleet'} must be a number")
    return data


def _number(value, optional: bool = False) -> bool:
    return (value is None and optional) or (isinstance(value, int | float) and not isinstance(value, bool))


def _row(r: dict) -> list[str]:
    """The table cells after planner and fleet."""
    if "over" in r:
        return ["", "", f"over the limit ({r['over']:g} s)", *[""] * 8]
    if "stuck" in r:
        return ["", "", f"stuck: {r['stuck']}", *[""] * 7, f"{r['peak_mib']:.0f}"]
    sim = r["utilization"] is not None
    return [f"{r['tasks']:,}", f"{r['makespan']:,}", f"{tasks_per_step(r):.3f}", f"{r['wait_steps_per_move']:.2f}",
            *((f"{r['utilization']:.2f}", f"{r['dock_queue']:.1f}", f"{r['docks_charging']:.2f}",
               f"{r['empty_moves']:,}", "" if r["strandings"] is None else f"{r['strandings']:,}") if sim else [""] * 5),
            f"{r['ms_per_task']:.2f} ({r['ms_per_task_wall']:.2f})", f"{r['peak_mib']:.0f}"]


def ratios(runs: list[dict]) -> list[str]:
    """PIBT over A* at every fleet where both finished: tasks per step and CPU ms per task, as Markdown."""
    done = {(r["planner"], r["fleet"]): r for r in runs if "tasks" in r}
    fleets = sorted(f for p, f in done if p == "pibt" and ("astar", f) in done)
    if not fleets:
        return []
    lines = ["PIBT over A* at the same fleet, from the runs above:", "",
             "| robots | tasks / step, PIBT / A* | CPU ms / task, PIBT / A* |", "|---|---|---|"]
    for f in fleets:
        pibt, astar = done["pibt", f], done["astar", f]
        lines.append(f"| {f:,} | {tasks_per_step(pibt) / tasks_per_step(astar):.2f} x "
                     f"| {pibt['ms_per_task'] / astar['ms_per_task']:.2f} x |")
    return lines


def markdown(data: dict, data_path, plot_path) -> str:
    """The whole report: how it was measured, the table, the ratios, where the data and the plot are."""
    note = f", {data['note']}" if data["note"] else ""
    setting = " ".join(data["overrides"]) or "none"
    lines = [f"Measured by `{data['command']}` at commit {data['commit']}{note}.", "",
             f"Machine: {data['machine']}", "",
             f"fifo on {data['map']}, charging at 0.1 % a move with one dock per 8 robots and the `reserve` dock rule, "
             f"{data['tasks_per_robot']} tasks per robot (gauss), "
             f"recording off; overrides: {setting}; each run in a fresh process, at most {data['limit']:g} s; ms per "
             f"task is CPU time (wall time in brackets). `solver`: PIBT alone, {data['solver_steps']:,} steps of "
             f"random goals.", "",
             "| planner | robots | tasks | makespan | tasks / step | wait steps / move | utilization "
             "| waiting for a dock | docks charging | moves at 0 % | strandings | ms / task | peak MiB |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in data["runs"]:
        lines.append("| " + " | ".join([r["planner"], f"{r['fleet']:,}", *_row(r)]) + " |")
    extra = ratios(data["runs"])
    return "\n".join([*lines, "", *extra, *([""] if extra else []), f"data: {data_path}", f"plot: {plot_path}"])


def plot(data: dict, path) -> None:
    """Tasks per step against the fleet, one line per planner, as a PNG at `path`."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    runs = data["runs"]
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    for planner in dict.fromkeys(r["planner"] for r in runs):
        points = [(r["fleet"], tasks_per_step(r)) for r in runs if r["planner"] == planner and "tasks" in r]
        if points:
            ax.plot(*zip(*points), marker="o", label="PIBT alone (no warehouse rules)" if planner == "solver" else planner,
                    linestyle="--" if planner == "solver" else "-")
    ax.set_xscale("log", base=2)
    fleets = sorted({r["fleet"] for r in runs})
    ax.set_xticks(fleets, [f"{f:,}" for f in fleets])
    ax.set_xlabel("robots")
    ax.set_ylabel("tasks per step")
    overrides = data["overrides"]
    ax.set_title(f"{data['map']}, fifo" + (f", {' '.join(overrides)}" if overrides else ", charging at 0.1 % a move")
                 + f" (commit {data['commit']})", fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
