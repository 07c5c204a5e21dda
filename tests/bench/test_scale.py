"""`python -m heural.bench scale` (heural.bench.scale, heural.bench.scale_report): the figures it derives
from a run, its table and ratios, its data file and the committed tables rendered from theirs, a tiny real
run, a run over its time limit, and bad input as one line."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from heural.bench.scale_report import FIGURES, figures, load, markdown, ratios, save, tasks_per_step
from heural.errors import ConfigError

ROOT = Path(__file__).resolve().parents[2]
# What a run's process reports (heural.bench.scale.run_one).
RAW = {"tasks": 1600, "makespan": 2000, "moves": 9000, "wait_steps": 900, "utilization": 0.5, "dock_queue": 12.3,
       "docks_charging": 0.5, "empty_moves": 0, "strandings": 3, "cpu_seconds": 1.2, "seconds": 2.0, "peak_mib": 700.0}
HEADER = {"command": "python -m heural.bench scale", "commit": "abc1234", "note": "", "machine": "a box",
          "map": "warehouse-10-20-10-2-1.map", "tasks_per_robot": 20, "limit": 60.0, "overrides": [], "solver_steps": 3000}


def data(*runs) -> dict:
    return {**HEADER, "runs": [{"planner": p, "fleet": f, **r} for p, f, r in runs]}


def rows(text: str) -> list[str]:
    return [line for line in text.splitlines() if line.startswith("|")]


def test_a_runs_figures_are_its_counts_over_its_tasks_and_moves():
    r = figures(RAW)
    assert set(r) == set(FIGURES)
    assert tasks_per_step(r) == 1600 / 2000
    assert r["wait_steps_per_move"] == 900 / 9000
    assert r["ms_per_task"] == pytest.approx(0.75) and r["ms_per_task_wall"] == pytest.approx(1.25)
    assert (r["empty_moves"], r["strandings"]) == (0, 3)
    # The solver's rows have no warehouse: no utilization, docks or SOC.
    solver = figures({"tasks": 10, "makespan": 3000, "moves": 0, "wait_steps": 5, "cpu_seconds": 0.1,
                      "seconds": 0.1, "peak_mib": 225.0})
    assert (solver["utilization"], solver["dock_queue"], solver["empty_moves"], solver["strandings"]) == \
        (None, None, None, None)
    assert solver["wait_steps_per_move"] == 5


def test_the_table_shows_each_run_in_its_columns():
    text = markdown(data(("pibt", 1600, figures(RAW)), ("astar", 1600, figures({"over": 60.0})),
                         ("pibt", 3200, figures({"stuck": "step 9: robot 3 ...", "peak_mib": 900.0}))),
                    "d.json", "p.png")
    header, rule, *body = rows(text)
    assert header.count(" | ") == 12 and rule == "|---" * 13 + "|"
    assert body == ["| pibt | 1,600 | 1,600 | 2,000 | 0.800 | 0.10 | 0.50 | 12.3 | 0.50 | 0 | 3 | 0.75 (1.25) | 700 |",
                    "| astar | 1,600 |  |  | over the limit (60 s) |  |  |  |  |  |  |  |  |",
                    "| pibt | 3,200 |  |  | stuck: step 9: robot 3 ... |  |  |  |  |  |  |  | 900 |"]
    lines = text.splitlines()
    assert lines[0] == "Measured by `python -m heural.bench scale` at commit abc1234."
    assert "overrides: none;" in text and "at most 60 s;" in text
    assert lines[-2:] == ["data: d.json", "plot: p.png"]
    # No A* run finished beside a PIBT one: no ratios.
    assert "PIBT over A*" not in text


def test_ratios_are_pibt_over_astar_at_the_fleets_both_finished():
    slow = figures({**RAW, "makespan": 4000, "cpu_seconds": 4.8})
    runs = data(("pibt", 100, figures(RAW)), ("astar", 100, slow), ("pibt", 200, figures(RAW)),
                ("astar", 200, figures({"over": 60.0})))["runs"]
    assert ratios(runs) == ["PIBT over A* at the same fleet, from the runs above:", "",
                            "| robots | tasks / step, PIBT / A* | CPU ms / task, PIBT / A* |", "|---|---|---|",
                            "| 100 | 2.00 x | 0.25 x |"]


def test_a_data_file_reads_back_as_written(tmp_path):
    written = data(("pibt", 100, figures(RAW)), ("astar", 100, figures({"over": 60.0})))
    save(written, tmp_path / "d.json")
    assert load(tmp_path / "d.json") == written
    # One line per run, so that a change to one run is a one-line diff.
    assert sum('"planner"' in line for line in (tmp_path / "d.json").read_text().splitlines()) == 2


@pytest.mark.parametrize("name", ["charging", "no_charging"])
def test_the_committed_tables_are_rendered_from_the_committed_data(name):
    path = f"results/scale/{name}.json"
    plot = {"charging": "docs/scale.png", "no_charging": "docs/scale_nocharging.png"}[name]
    committed = (ROOT / f"results/scale/{name}.md").read_text()
    assert markdown(load(ROOT / path), path, plot) + "\n" == committed


def test_a_tiny_run_prints_the_table_and_writes_the_data_and_the_plot(tmp_path):
    command = [sys.executable, "-m", "heural.bench", "scale", "--fleet", "20", "--tasks-per-robot", "2",
               "--planner", "pibt", "solver", "--plot", str(tmp_path / "scale.png"), "--data", str(tmp_path / "s.json"),
               "--limit", "600", "charging=false"]
    out = subprocess.run(command, capture_output=True, text=True, check=True)
    body = [line.split(" | ") for line in rows(out.stdout)[2:]]
    assert [r[:3] for r in body] == [["| pibt", "20", "40"], ["| solver", "20", body[1][2]]]
    assert all(len(r) == 13 for r in body)
    saved = json.loads((tmp_path / "s.json").read_text())
    pibt = saved["runs"][0]
    assert (pibt["planner"], pibt["fleet"], pibt["tasks"]) == ("pibt", 20, 40)
    # Tasks per step is tasks over makespan; without charging no move is made at 0 %.
    assert body[0][4] == f"{40 / pibt['makespan']:.3f}" and body[0][9:11] == ["0", "0"]
    assert (pibt["empty_moves"], pibt["strandings"]) == (0, 0)
    assert saved["overrides"] == ["charging=false"] and saved["command"].endswith("--limit 600 charging=false")
    assert "overrides: charging=false" in out.stdout
    assert out.stdout.splitlines()[-1] == f"plot: {tmp_path / 'scale.png'}"
    assert (tmp_path / "scale.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # The same table again, from the data file alone.
    again = subprocess.run([sys.executable, "-m", "heural.bench", "scale", "--from", str(tmp_path / "s.json"),
                            "--plot", str(tmp_path / "again.png")], capture_output=True, text=True, check=True)
    assert rows(again.stdout) == rows(out.stdout)


def test_a_bad_data_file_is_one_line_and_exit_code_2(tmp_path):
    (tmp_path / "d.json").write_text(json.dumps({**HEADER, "runs": [{"planner": "pibt", "fleet": 1, "tasks": 3}]}))
    out = subprocess.run([sys.executable, "-m", "heural.bench", "scale", "--from", str(tmp_path / "d.json")],
                         capture_output=True, text=True)
    assert out.returncode == 2
    assert out.stderr.strip().splitlines() == [
        f"error: {tmp_path / 'd.json'}: runs[0] must hold planner, fleet and either {', '.join(FIGURES)}, "
        "or over, or stuck and peak_mib"]


def test_a_run_that_cannot_start_is_one_line_and_exit_code_2():
    out = subprocess.run([sys.executable, "-m", "heural.bench", "scale", "--fleet", "6000", "--planner", "solver"],
                         capture_output=True, text=True)
    assert out.returncode == 2
    assert out.stderr.strip().splitlines()[-1] == (
        "error: scale: solver, 6000 robots: solver: --fleet 6000 on warehouse-10-20-10-2-1.map must be in 1..5698 "
        "(fewer robots than its 5699 free cells)")


@pytest.mark.parametrize("runs, says", [
    (5, "runs must be a list"),
    ([{"planner": "pibt", "fleet": 1, **figures(RAW), "tasks": "many"}], "runs[0]: tasks must be a number"),
    ([{"planner": "pibt", "fleet": 1, **figures(RAW), "utilization": None}], None),
    ([{"planner": "pibt", "fleet": 1, **figures(RAW), "makespan": None}], "runs[0]: makespan must be a number"),
])
def test_a_data_files_figures_must_be_numbers(tmp_path, runs, says):
    (tmp_path / "d.json").write_text(json.dumps({**HEADER, "runs": runs}))
    if says is None:
        assert load(tmp_path / "d.json")["runs"] == runs
    else:
        with pytest.raises(ConfigError) as err:
            load(tmp_path / "d.json")
        assert str(err.value) == f"{tmp_path / 'd.json'}: {says}"
