"""warehouse.md / warehouse.csv from a small runs folder with known numbers.

At 100 robots, LA 5, 2,000 tasks, charging, gauss/similar, lists 0-5, sealed stream:
bruteforce_aging costs B = 100, 102, 98, 101, 99, 100 (mean 100) and fifo B + 5 (105, -5 % on it,
worse on all 6 lists: p = 2 / 2^6). PairNet trained at 10 robots and run unchanged, three seeds at
97, 95, 96 on every list: 96.00 ± 1.00, 4 % below bruteforce_aging (the target's 5 % missed);
PairNet trained at 100 robots, two seeds at 93 and 95: 94.00 ± 1.41, 6 % below (met). Both are
below B on every list, so p = 2 / 2^6 = 0.03125 and the interval excludes 0: better. The rollout
planner (one seed, a file without the operator's columns) plays lists 0-2 at 90: 10 % below the
reference's 100 there, n = 3, a tie. bruteforce, greedy_cost and lifo have no run. The rules' file
also holds development-stream rows at 999, which the sealed table never sees. At 400 robots only
fifo 50 and bruteforce_aging 40 on lists 0-1 (fifo -25 %). An open64 run at 10 robots is not in
the table.

The operator's figures: every episode has 2,000 tasks; bruteforce_aging's makespan is 4,000 (0.5
tasks/step), latency mean 1,000 + 10 x list (mean 1,025.0), p95 2,000, utilization 0.6, 0.2 ms/task;
the transferred PairNet's seeds take 0.4, 0.6 and 0.5 ms/task (0.5).
"""

import math

import pandas as pd
import pytest
from scipy.stats import t as student_t

from analysis.tables import main

BASE = {"train_dataset": "gauss", "test_set": "similar", "test_dataset": "gauss", "layout": "movingai", "fleet": 100,
        "la": 5, "charging": True, "tasks": 2000, "train_fleet": 100, "train_tasks": 2000, "agent": "",
        "stream": "sealed", "seed": 0, "trto": 1.0, "ttgt": 2.0, "penalty": 0.0, "s_per_task": 0.0002,
        "makespan": 4000, "latency_p95": 2000.0, "utilization": 0.6}
REFERENCE = [100.0, 102.0, 98.0, 101.0, 99.0, 100.0]


def episode(policy: str, i: int, cost: float, **more) -> dict:
    return {**BASE, "policy": policy, "list": i, "cost": cost, "latency_mean": 1000.0 + 10 * i, **more}


def write(root, name: str, cells: list[dict], drop: tuple = ()) -> None:
    (root / name).mkdir(parents=True)
    pd.DataFrame(cells).drop(columns=list(drop)).to_parquet(root / name / "eval.parquet")


def make_runs(root, second_agent: bool = False):
    """The runs of the module docstring; `second_agent` adds a trained-here seed of another PairNet variant."""
    rules = [episode(p, i, 999.0, stream="development") for p in ("fifo", "bruteforce_aging") for i in range(2)]
    rules += [episode("bruteforce_aging", i, b) for i, b in enumerate(REFERENCE)]
    rules += [episode("fifo", i, b + 5) for i, b in enumerate(REFERENCE)]
    rules += [episode(p, i, cost, fleet=400, train_fleet=400)
              for p, cost in (("fifo", 50.0), ("bruteforce_aging", 40.0)) for i in range(2)]
    write(root, "rules", rules)
    transfer = [episode("pairnet", i, cost, seed=seed, agent="default", train_fleet=10, train_tasks=505,
                        s_per_task=ms / 1e3)
                for seed, cost, ms in ((0, 97.0, 0.4), (1, 95.0, 0.6), (2, 96.0, 0.5)) for i in range(6)]
    transfer += [episode("pairnet_sampled", i, 50.0, seed=0, agent="default", train_fleet=10, train_tasks=505)
                 for i in range(6)]
    write(root, "transfer", transfer)
    here = [episode("pairnet", i, cost, seed=seed, agent="default") for seed, cost in ((0, 93.0), (1, 95.0))
            for i in range(6)]
    if second_agent:
        here += [episode("pairnet", i, 80.0, seed=2, agent="trainer.iterations=2") for i in range(6)]
    write(root, "here", here)
    write(root, "rollout", [episode("rollout", i, 90.0) for i in range(3)],
          drop=("makespan", "latency_mean", "latency_p95", "utilization"))
    write(root, "open64", [episode(p, 0, 30.0, layout="open64", fleet=10, train_fleet=10, tasks=505, train_tasks=505)
                           for p in ("fifo", "bruteforce_aging")])
    return root


@pytest.fixture(scope="module")
def out(tmp_path_factory):
    root = tmp_path_factory.mktemp("warehouse")
    assert main(["--runs", str(make_runs(root / "runs")), "--out", str(root / "out")]) == 0
    return root / "out"


def interval(a: list[float], b: list[float]) -> list[float]:
    """The t-interval of 100 (B - A) / B over lists, from the linearisation u = 100 (R b - a) / B."""
    n, mean_a, mean_b = len(a), sum(a) / len(a), sum(b) / len(b)
    u = [100 * (mean_a / mean_b * y - x) / mean_b for x, y in zip(a, b)]
    sd = math.sqrt(sum((v - sum(u) / n) ** 2 for v in u) / (n - 1))
    half = student_t.ppf(0.975, n - 1) * sd / math.sqrt(n)
    estimate = 100 * (mean_b - mean_a) / mean_b
    return [estimate - half, estimate + half]


def test_csv_holds_each_column_and_its_comparison(out):
    csv = pd.read_csv(out / "warehouse.csv")
    assert csv[["fleet", "lists"]].values.tolist() == [[100, 6], [400, 2]]
    r = csv.iloc[0]
    assert (r["bruteforce_aging"], r["fifo"]) == (100.0, 105.0)
    assert r["fifo vs ref %"] == pytest.approx(-5.0, abs=1e-9)
    assert (r["fifo vs ref verdict"], r["fifo vs ref lists"]) == ("worse", 6)
    # Transferred and trained-here PairNet are kept apart: their own means, stds and seeds.
    transfer, here = "pairnet (transferred)", "pairnet (trained here)"
    assert (r[transfer], r[f"{transfer} std"], r[f"{transfer} seeds"], r[f"{transfer} from"]) == (96.0, 1.0, 3, 10)
    assert (r[here], r[f"{here} seeds"]) == (94.0, 2)
    assert r[f"{here} std"] == pytest.approx(math.sqrt(2), abs=1e-5)
    for column, cost, pct in ((transfer, 96.0, 4.0), (here, 94.0, 6.0)):
        assert r[f"{column} vs ref %"] == pytest.approx(pct, abs=1e-9)
        assert [r[f"{column} vs ref low"], r[f"{column} vs ref high"]] == pytest.approx(
            interval([cost] * 6, REFERENCE), abs=1e-5)
        assert r[f"{column} vs ref p"] == pytest.approx(2 / 2**6, abs=1e-9)
        assert (r[f"{column} vs ref verdict"], r[f"{column} vs ref lists"]) == ("better", 6)
    # The planner over the lists both have.
    assert (r["rollout"], r["rollout vs ref lists"], r["rollout vs ref verdict"]) == (90.0, 3, "tie")
    assert r["rollout vs ref %"] == pytest.approx(10.0, abs=1e-9)
    # A policy without a run: empty cells, n 0.
    for missing in ("bruteforce", "greedy_cost", "lifo"):
        assert math.isnan(r[missing]) and math.isnan(r[f"{missing} vs ref %"]) and r[f"{missing} vs ref lists"] == 0
    assert math.isnan(csv.iloc[1][here]) and csv.iloc[1]["fifo vs ref %"] == pytest.approx(-25.0, abs=1e-9)


def test_operator_figures_are_means_over_lists(out):
    r = pd.read_csv(out / "warehouse.csv").iloc[0]
    ref = "bruteforce_aging"
    assert (r[f"{ref} throughput"], r[f"{ref} latency_mean"], r[f"{ref} latency_p95"]) == (0.5, 1025.0, 2000.0)
    assert r[f"{ref} utilization"] == 0.6
    assert r[f"{ref} ms/task"] == pytest.approx(0.2, abs=1e-9)
    assert r["pairnet (transferred) ms/task"] == pytest.approx(0.5, abs=1e-9)
    # The rollout's file has no operator's columns: its cost is there, its figures empty.
    assert r["rollout ms/task"] == pytest.approx(0.2, abs=1e-9) and math.isnan(r["rollout throughput"])


def test_markdown_lines_and_targets(out):
    text = (out / "warehouse.md").read_text()
    lines = [[c.strip() for c in line.strip("|").split("|")] for line in text.splitlines() if line.startswith("| ")]
    header, rows = lines[0], [dict(zip(lines[0], line)) for line in lines[1:]]
    assert header[:9] == ["fleet", "LA", "tasks", "charging", "test set", "lists", "policy", "seeds", "cost"]
    assert [(r["fleet"], r["policy"], r["cost"]) for r in rows] == [
        ("100", "fifo", "105.00"), ("", "bruteforce_aging", "100.00"), ("", "rollout", "90.00"),
        ("", "pairnet (trained at 10)", "96.00 ± 1.00"), ("", "pairnet (trained here)", "94.00 ± 1.41"),
        ("400", "fifo", "50.00"), ("", "bruteforce_aging", "40.00")]
    assert (rows[0]["test set"], rows[0]["lists"], rows[0]["charging"]) == ("gauss/similar", "6", "on")
    # u = 0.9 (B - 100) = 0, +1.8, -1.8 over lists 0-2: 10 ± t(0.975, 2) 1.8 / sqrt(3); p = 2 / 2^3.
    assert rows[2]["vs bruteforce_aging"] == "tie (+10.00 % [+5.53, +14.47], p = 0.250, n = 3)"
    assert interval([90.0] * 3, REFERENCE[:3]) == pytest.approx([5.53, 14.47], abs=5e-3)
    low, high = interval([94.0] * 6, REFERENCE)
    assert rows[4]["vs bruteforce_aging"] == f"+6.00 % [{low:+.2f}, {high:+.2f}], p = 0.031, n = 6"
    assert [rows[1][k] for k in ("ms/task", "tasks/step", "latency mean", "latency p95", "utilization")] == [
        "0.2", "0.5", "1025.0", "2000.0", "0.6"]
    where = "LA 5, 2000 tasks, charging on, gauss/similar"
    assert f"at 100 robots, {where}, pairnet (trained at 10): missed (+4.00 %" in text
    assert f"at 100 robots, {where}, pairnet (trained here): met (+6.00 %" in text
    assert "5 % below bruteforce_aging at 400 robots: no learned allocator beside bruteforce_aging" in text
    assert "<= 2 ms per decision at 400 robots: no learned allocator run there." in text
    assert "999" not in text and "open64" not in text


def test_warehouse_files_only_with_warehouse_rows(out, tmp_path):
    assert (out / "warehouse.csv").is_file()
    # The same out folder rebuilt from runs without a movingai row: no warehouse table, the old one removed.
    runs = make_runs(tmp_path / "runs")
    for name in ("rules", "transfer", "here", "rollout"):
        (runs / name / "eval.parquet").unlink()
    again = tmp_path / "out"
    assert main(["--runs", str(make_runs(tmp_path / "first")), "--out", str(again)]) == 0
    assert (again / "warehouse.md").is_file()
    assert main(["--runs", str(runs), "--out", str(again)]) == 0
    assert not (again / "warehouse.md").exists() and not (again / "warehouse.csv").exists()
    assert (again / "beyond.md").is_file()


def test_one_column_of_two_trained_agents_is_refused(tmp_path, capsys):
    runs = make_runs(tmp_path / "runs", second_agent=True)
    assert main(["--runs", str(runs), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: pairnet (trained here) at 100 robots on gauss/similar mixes 2 trained agents")
    assert err.count("\n") == 1
