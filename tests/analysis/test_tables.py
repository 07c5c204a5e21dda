"""`python -m analysis.tables` on a small runs folder with known numbers.

Runs `a` and `b` are two agent seeds (old files, without train_fleet / train_tasks) that repeat
the same deterministic baselines; run `c` holds the scaling experiments. Table 1's two charging
cells: list 0 agent 30 and 32 (31.00 ± 1.41), bruteforce 33, fifo 34; list 1 agent 28 and 28,
bruteforce 30, fifo 31. Without charging only bruteforce has a cell (25), so the headline
compares two cells: over bruteforce (31.5 - 29.5) / 31.5 = 6.35 %, over fifo 3 / 32.5 = 9.23 %.
"""

import pandas as pd
import pytest

from analysis.tables import main

BASE = {"train_dataset": "gauss", "test_set": "similar", "test_dataset": "gauss", "layout": "open64",
        "fleet": 10, "la": 5, "charging": True, "tasks": 505, "trto": 10.0, "ttgt": 20.0, "penalty": 0.5,
        "s_per_task": 0.001}


def rows(*cells: dict, seed: int, trained: bool = False) -> pd.DataFrame:
    """eval.parquet rows: BASE overridden by each cell; `trained` adds train_fleet / train_tasks."""
    frame = pd.DataFrame([{**BASE, "seed": seed, **cell} for cell in cells])
    if not trained:
        frame = frame.drop(columns=[c for c in ("train_fleet", "train_tasks") if c in frame])
    return frame


def baselines() -> list[dict]:
    return [{"policy": "bruteforce", "list": 0, "cost": 33.0}, {"policy": "fifo", "list": 0, "cost": 34.0},
            {"policy": "bruteforce", "list": 1, "cost": 30.0}, {"policy": "fifo", "list": 1, "cost": 31.0},
            {"policy": "bruteforce", "list": 0, "cost": 25.0, "charging": False}]


def make_runs(root):
    """Write runs a, b and c (see the module docstring) under `root`."""
    for name, seed, first in (("a", 0, 30.0), ("b", 1, 32.0)):
        (root / name).mkdir(parents=True)
        agent = [{"policy": "ppo", "list": 0, "cost": first, "s_per_task": 0.002},
                 {"policy": "ppo", "list": 1, "cost": 28.0, "s_per_task": 0.002}]
        rows(*agent, *baselines(), seed=seed).to_parquet(root / name / "eval.parquet")
        pd.DataFrame({"episode": [1, 2, 3], "cost": [40.0, 35.0, first],
                      "validation_cost": [None, None, first]}).to_csv(root / name / "train.csv", index=False)
    (root / "c").mkdir()
    rows({"policy": "ppo", "list": 0, "fleet": 15, "train_fleet": 20, "train_tasks": 505, "cost": 40.0},
         {"policy": "ppo", "list": 0, "fleet": 15, "train_fleet": 10, "train_tasks": 505, "cost": 99.0},
         {"policy": "ppo", "list": 0, "fleet": 20, "train_fleet": 20, "train_tasks": 505, "cost": 77.0},
         {"policy": "bruteforce", "list": 0, "fleet": 15, "train_fleet": 15, "train_tasks": 505, "cost": 41.0},
         seed=0, trained=True).to_parquet(root / "c" / "eval.parquet")
    return root


@pytest.fixture
def runs(tmp_path):
    return make_runs(tmp_path / "runs")


@pytest.fixture(scope="module")
def out(tmp_path_factory):
    """The outputs built once from the runs, for the tests that only read them."""
    root = tmp_path_factory.mktemp("tables")
    build(make_runs(root / "runs"), root / "out")
    return root / "out"


def build(runs, out) -> None:
    assert main(["--runs", str(runs), "--out", str(out)]) == 0


def markdown_rows(path) -> list[list[str]]:
    """The table lines of a Markdown file, split into stripped cells."""
    return [[c.strip() for c in line.strip("|").split("|")] for line in path.read_text().splitlines()
            if line.startswith("| ")]


def test_table1_cells_show_agent_mean_and_std_and_baselines_once(out):
    lines = markdown_rows(out / "table1.md")
    header = lines[0]
    first, second = lines[1], lines[2]
    assert header[:4] == ["training", "test set", "list", "ppo (charging)"]
    assert first[:7] == ["gauss", "similar", "0", "31.00 ± 1.41", "33.00", "34.00", ""]
    assert second[:6] == ["", "", "1", "28.00 ± 0.00", "30.00", "31.00"]
    no_charging = header.index("bruteforce (no charging)")
    assert first[no_charging] == "25.00" and first[header.index("ppo (no charging)")] == ""
    # The paper's uniform rows are there, empty; the run time per task closes the table.
    assert lines[16][:3] == ["uniform", "similar", "0"] and set(lines[16][3:]) == {""}
    assert lines[-1][0] == "avg run time (s/task)"
    assert lines[-1][3:6] == ["0.002", "0.001", "0.001"]

    csv = pd.read_csv(out / "table1.csv")
    cell = csv[(csv.training == "gauss") & (csv["test set"] == "similar") & (csv["list"] == 0)].iloc[0]
    assert cell["ppo (charging)"] == 31.0
    assert cell["ppo (charging) std"] == pytest.approx(2**0.5, abs=1e-5)
    assert cell["ppo (charging) seeds"] == 2
    assert cell["bruteforce (charging)"] == 33.0


def test_headline_compares_the_cells_both_have(out):
    head = pd.read_csv(out / "headline.csv").set_index("policy")
    assert head.loc["bruteforce", "cells"] == 2
    assert head.loc["bruteforce", "improvement %"] == pytest.approx(100 * 2 / 31.5, abs=1e-4)
    assert head.loc["fifo", "improvement %"] == pytest.approx(100 * 3 / 32.5, abs=1e-4)
    assert head.loc["bruteforce", "paper %"] == 8.58
    assert ["bruteforce", "2", "29.50", "31.50", "6.35", "8.58"] == markdown_rows(out / "headline.md")[2][:6]


def test_table4_takes_the_20_robot_agent_on_15_robots_only(out):
    table4 = pd.read_csv(out / "table4.csv").set_index("list")
    assert table4.loc[0, "ppo"] == 40.0 and table4.loc[0, "ppo seeds"] == 1
    assert table4.loc[0, "bruteforce"] == 41.0
    assert table4.loc[1, ["ppo", "bruteforce"]].isna().all()
    assert markdown_rows(out / "table4.md")[1][:3] == ["0", "40.00", "41.00"]
    assert pd.read_csv(out / "table3.csv").set_index("list").loc[0, "ppo"] == 77.0


def test_figure3_report_and_no_temporary_files(out):
    assert (out / "figure3.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "![Figure 3" in (out / "REPORT.md").read_text()
    assert not list(out.glob(".*"))


def test_runs_that_disagree_on_a_baseline_are_warned_about(runs, tmp_path, capsys):
    rows({"policy": "fifo", "list": 0, "cost": 35.0}, seed=2).to_parquet(runs / "a" / "eval.parquet")
    build(runs, tmp_path / "out")
    assert "warning: 1 baseline cells differ between runs" in capsys.readouterr().err


@pytest.mark.parametrize("setup, message", [
    (lambda root: None, "error: no eval.parquet under"),
    (lambda root: (root / "eval.parquet").write_bytes(b"not parquet"), "error: cannot read"),
    (lambda root: pd.DataFrame({"policy": ["fifo"]}).to_parquet(root / "eval.parquet"), "lacks columns"),
])
def test_bad_runs_give_one_line_and_exit_2(tmp_path, capsys, setup, message):
    root = tmp_path / "runs"
    root.mkdir()
    setup(root)
    assert main(["--runs", str(root), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and message in err and err.count("\n") == 1
