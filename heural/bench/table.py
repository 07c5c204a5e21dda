"""The simulator's wall time per task and peak memory, as a Markdown table.

Each row runs in a fresh process (so its peak memory is its own): one warm-up episode,
then `--episodes` timed episodes on fixed test lists, recording off unless the row says
so. Reported: the median milliseconds per task, the mean episode cost (x 10^3), the peak
resident memory, and the paper's per-task time as a ratio. Targets are the project's goals
for the simulator's speed; they are printed beside the figures, never asserted, since timings are noisy.
"""

import json
import os
import platform
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numba
import numpy as np
from hydra import compose, initialize_config_dir

from heural.build import build, list_seed
from heural.config import CONF_DIR, load_option
from heural.evaluate import episode_header
from heural.schema import DEVELOPMENT_STREAM
from heural.policies.episode import run_episode
from heural.policies import make_policy
from heural.record import EpisodeWriter, Recorder
from heural.sim.world.datasets import generate

# The paper's Table 1, charging: seconds per task.
PAPER_S_PER_TASK = {"fifo": 0.15, "bruteforce": 0.88}
# The Moving AI warehouse map; at 0.2 % a move a full charge may not cover a task across its
# 161 columns (heural.build.check_battery_covers_trips), so its rows discharge 0.1 % a move.
WAREHOUSE = ["layout=movingai", "layout.map=warehouse-10-20-10-2-1.map", "battery.discharge_per_move=0.1"]


@dataclass(frozen=True)
class Row:
    policy: str
    layout: str
    fleet: int
    tasks: int
    record: bool = False
    target_ms: float | None = None

    def overrides(self) -> list[str]:
        layout = WAREHOUSE if self.layout == "warehouse" else [f"layout={self.layout}"]
        return [f"policy={self.policy}", f"fleet={self.fleet}", f"tasks={self.tasks}", "la=5", "charging=true", *layout]


ROWS = [
    *(Row(policy, layout, 10, 505, target_ms={"fifo": 0.2, "bruteforce": 0.3}.get(policy))
      for layout in ("open64", "sorting64") for policy in ("fifo", "bruteforce", "greedy_cost")),
    Row("fifo", "open64", 10, 505, record=True),
    Row("fifo", "warehouse", 50, 2000),
    Row("fifo", "warehouse", 100, 5000, target_ms=0.5),
]
MEMORY_TARGET_MB = 1024


def measure(row: Row, episodes: int) -> dict:
    """Time `episodes` episodes of `row` after one warm-up; this process's peak memory."""
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
        cfg = compose("config", overrides=row.overrides())
    run = build(cfg)
    setup = run.setup
    policy = make_policy(load_option("policy", row.policy))
    lists = [generate(load_option("dataset", "gauss"), row.tasks, setup.layout, row.fleet, True,
                      list_seed(DEVELOPMENT_STREAM, "gauss", i)) for i in range(episodes + 1)]
    per_task, costs = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for i, dataset in enumerate(lists):
            policy.reset(0)
            started = time.perf_counter()
            if row.record:
                with EpisodeWriter(Path(tmp) / f"{i}.mcap") as rec:
                    rec.episode(**episode_header(run, row.policy))
                    summary = run_episode(setup, policy, dataset, Recorder(rec))
            else:
                summary = run_episode(setup, policy, dataset)
            if i > 0:
                per_task.append((time.perf_counter() - started) / row.tasks)
                costs.append(summary["cost"])
    return {"ms_per_task": 1e3 * statistics.median(per_task), "cost": float(np.mean(costs)),
            "peak_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}


def machine() -> str:
    """One line of what the numbers were measured on."""
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
        mem_kb = int(next(line.split()[1] for line in Path("/proc/meminfo").read_text().splitlines()
                          if line.startswith("MemTotal")))
        memory = f"{mem_kb / 2**20:.0f} GiB"
    except (OSError, StopIteration):
        memory = "? GiB"
    return (f"{cpu}, {os.cpu_count()} cores, {memory}; {platform.system()} {platform.release()}; "
            f"Python {platform.python_version()}, numpy {np.__version__}, numba {numba.__version__}")


def table(results: list[tuple[Row, dict]], episodes: int) -> str:
    lines = [f"Machine: {machine()}", "",
             f"Median over {episodes} episodes after one warm-up; LA 5, charging on; recording off unless said.", "",
             "| policy | layout | robots | tasks | recording | ms / task | target | paper ms / task | paper / ours | cost x 10^3 | peak MiB |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for row, r in results:
        ms = r["ms_per_task"]
        target = f"<= {row.target_ms:g} {'met' if ms <= row.target_ms else 'MISSED'}" if row.target_ms else ""
        paper = PAPER_S_PER_TASK.get(row.policy) if not row.record and row.tasks == 505 else None
        paper_cols = f"{1e3 * paper:g} | {1e3 * paper / ms:,.0f} x" if paper else " | "
        memory = f"{r['peak_mb']:.0f}" + ("" if r["peak_mb"] <= MEMORY_TARGET_MB else " (over 1 GiB)")
        lines.append(f"| {row.policy} | {row.layout} | {row.fleet} | {row.tasks} | {'on' if row.record else 'off'} | "
                     f"{ms:.3f} | {target} | {paper_cols} | {r['cost']:.2f} | {memory} |")
    return "\n".join(lines)


def print_row(i: int, episodes: int) -> None:
    """Measure table row i in this process and print it as JSON (the parent reads it)."""
    print(json.dumps(measure(ROWS[i], episodes)))


def main(episodes: int) -> None:
    """Each row in a fresh process, so that its peak memory is its own."""
    results = []
    for i, row in enumerate(ROWS):
        print(f"bench {i + 1}/{len(ROWS)}: {asdict(row)}", file=sys.stderr, flush=True)
        out = subprocess.run([sys.executable, "-m", "heural.bench", "--row", str(i), "--episodes", str(episodes)],
                             check=True, capture_output=True, text=True)
        results.append((row, json.loads(out.stdout.strip().splitlines()[-1])))
    print(table(results, episodes))
