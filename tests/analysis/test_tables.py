"""`python -m analysis.tables` on a small runs folder with known numbers.

Runs `a` and `b` are two seeds of the paper's agent (old files, without train_fleet / train_tasks
or agent) that repeat the same deterministic baselines; run `c` holds the scaling experiments
(its agent marked "paper"). Table 1's two charging cells: list 0 agent 30 and 32 (31.00 ± 1.41),
bruteforce 33, fifo 34; list 1 agent 28 and 28, bruteforce 30, fifo 31. Without charging only
bruteforce has a cell (25), so the headline compares two cells: over bruteforce
(31.5 - 29.5) / 31.5 = 6.35 %, over fifo 3 / 32.5 = 9.23 %.

Run `d` is an ablation (ABLATION) with run a's seed 0 on Table 1's setting: greedy 26 and 24
(25.00; over bruteforce (31.5 - 25) / 31.5 = 20.63 %, over fifo 7.5 / 32.5 = 23.08 %), sampled
27 and 25 (26.00). The tables ignore its agent; its baselines also hold greedy_cost, 30 on both
lists, which the ablation beats by 5 / 30 = 16.67 % and the paper's agent by 0.5 / 30 = 1.67 %.

The unit is the list, each side its mean over seeds there; the interval is the t-interval of the
ratio's linearisation u_l = 100 (R B_l - A_l) / B, R = A / B. With two lists u_1 = -u_0, so the
interval is the estimate ± t(0.975, 1) |u_0|. Agent vs bruteforce: R = 29.5 / 31.5 and
u_0 = 100 (33 R - 31) / 31.5 = -0.302, so 6.35 ± 12.706 x 0.302 = [+2.51, +10.19] %; 2 lists cannot
give a Wilcoxon p below 2 / 4 = 0.5, so it is a tie, and so is every comparison here but the
pooled row of the beyond test, which has 10 lists.

Run `e` holds three rules without charging on the five similar gauss lists: bruteforce_aging
24 on each; bruteforce 25 on each (-4.17 % on bruteforce_aging on every list, so its interval is
that one value, yet p = 2 / 32 = 0.0625: a tie); and lifo 25, 23, 26, 22, 24, symmetric about
bruteforce_aging: u = 100 (24 - lifo) / 24, sd 6.59, so 0 % ± t(0.975, 4) x 6.59 / sqrt(5) =
[-8.18, +8.18] and p = 1.
"""

import math

import pandas as pd
import pytest

from analysis.cells import BadInput, load_evals
from analysis.tables import main

ABLATION = "trainer.reward_scale=0.01,trainer.vf_coef=0.5"
# t(0.975) with one degree of freedom: the two-list intervals' half-width is T1 |u_0|.
T1 = 12.706204736174698
BASE = {"train_dataset": "gauss", "test_set": "similar", "test_dataset": "gauss", "layout": "open64",
        "fleet": 10, "la": 5, "charging": True, "tasks": 505, "trto": 10.0, "ttgt": 20.0, "penalty": 0.5,
        "s_per_task": 0.001}


def rows(*cells: dict, seed: int, trained: bool = False, agent: str | None = None) -> pd.DataFrame:
    """eval.parquet rows: BASE overridden by each cell; `trained` adds train_fleet / train_tasks,
    `agent` the agent column (`agent` on the agent's rows, empty on the baselines')."""
    frame = pd.DataFrame([{**BASE, "seed": seed, **cell} for cell in cells])
    if not trained:
        frame = frame.drop(columns=[c for c in ("train_fleet", "train_tasks") if c in frame])
    if agent is not None:
        frame["agent"] = frame.policy.map(lambda p: agent if p.startswith("ppo") else "")
    return frame


def baselines() -> list[dict]:
    return [{"policy": "bruteforce", "list": 0, "cost": 33.0}, {"policy": "fifo", "list": 0, "cost": 34.0},
            {"policy": "bruteforce", "list": 1, "cost": 30.0}, {"policy": "fifo", "list": 1, "cost": 31.0},
            {"policy": "bruteforce", "list": 0, "cost": 25.0, "charging": False}]


def make_runs(root):
    """Write runs a, b, c and d (see the module docstring) under `root`."""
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
         seed=0, trained=True, agent="paper").to_parquet(root / "c" / "eval.parquet")
    (root / "d").mkdir()
    ablation = [{"policy": "ppo", "list": 0, "cost": 26.0}, {"policy": "ppo", "list": 1, "cost": 24.0},
                {"policy": "ppo_sampled", "list": 0, "cost": 27.0}, {"policy": "ppo_sampled", "list": 1, "cost": 25.0},
                {"policy": "greedy_cost", "list": 0, "cost": 30.0}, {"policy": "greedy_cost", "list": 1, "cost": 30.0}]
    rows(*ablation, *baselines(), seed=0, agent=ABLATION).to_parquet(root / "d" / "eval.parquet")
    pd.DataFrame({"episode": [1, 2, 3], "cost": [38.0, 30.0, 25.0]}).to_csv(root / "d" / "train.csv", index=False)
    (root / "e").mkdir()
    rules = [{"policy": policy, "list": i, "cost": cost, "charging": False}
             for policy, costs in (("bruteforce_aging", [24.0] * 5), ("bruteforce", [25.0] * 5),
                                   ("lifo", [25.0, 23.0, 26.0, 22.0, 24.0]))
             for i, cost in enumerate(costs)]
    rows(*rules, seed=0).to_parquet(root / "e" / "eval.parquet")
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
    # Every policy of the runs has a column (lifo beside fifo), the paper's and ours also when empty.
    assert header[:9] == ["training", "test set", "list", "ppo (charging)", "bruteforce (charging)", "fifo (charging)",
                          "lifo (charging)", "greedy_cost (charging)", "bruteforce_aging (charging)"]
    assert first[:9] == ["gauss", "similar", "0", "31.00 ± 1.41", "33.00", "34.00", "", "30.00", ""]
    assert second[:6] == ["", "", "1", "28.00 ± 0.00", "30.00", "31.00"]
    no_charging = header.index("bruteforce (no charging)")
    assert first[no_charging] == "25.00" and first[header.index("ppo (no charging)")] == ""
    assert first[header.index("lifo (no charging)")] == "25.00"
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


def test_headline_compares_the_lists_both_have(out):
    head = pd.read_csv(out / "headline.csv").set_index("policy")
    assert head.loc["bruteforce", "lists"] == 2 and head.loc["bruteforce", "improvement lists"] == 2
    assert head.loc["bruteforce", "improvement %"] == pytest.approx(100 * 2 / 31.5, abs=1e-4)
    assert head.loc["fifo", "improvement %"] == pytest.approx(100 * 3 / 32.5, abs=1e-4)
    assert head.loc["bruteforce", "paper %"] == 8.58
    half = T1 * 100 * abs(33 * 29.5 / 31.5 - 31) / 31.5
    assert head.loc["bruteforce", ["improvement low", "improvement high"]].tolist() == pytest.approx(
        [100 * 2 / 31.5 - half, 100 * 2 / 31.5 + half], abs=1e-4)
    assert head.loc["bruteforce", "improvement p"] == 0.5 and head.loc["bruteforce", "improvement verdict"] == "tie"
    assert head.loc["greedy_cost", "improvement verdict"] == "tie"
    lines = markdown_rows(out / "headline.md")
    assert lines[0][:6] == ["policy", "lists", "agent cost", "policy cost", "improvement", "paper %"]
    assert lines[1][:2] == ["ppo", "2"]
    assert lines[2][:6] == ["bruteforce", "2", "29.50", "31.50", "tie (+6.35 % [+2.51, +10.19], p = 0.500, n = 2)",
                            "8.58"]
    assert lines[5][:5] == ["greedy_cost", "2", "29.50", "30.00", "tie (+1.67 % [-61.86, +65.20], p = 1.000, n = 2)"]
    # No agent cell beside lifo or bruteforce_aging: no comparison.
    assert [line[:2] + line[4:5] for line in (lines[4], lines[6])] == [["lifo", "0", ""], ["bruteforce_aging", "0", ""]]
    # The headline says what its unit is, and that 2 lists cannot decide.
    text = (out / "headline.md").read_text()
    assert "Unit: the task list" in text
    assert "With n = 2 lists the smallest two-sided Wilcoxon p is 2 / 2^2 = 0.5000, above 0.05" in text


def test_the_command_prints_the_headline_with_its_interval(runs, tmp_path, capsys):
    build(runs, tmp_path / "out")
    printed = capsys.readouterr().out.splitlines()
    assert printed[:2] == [
        "open64: agent vs bruteforce: tie (+6.35 % [+2.51, +10.19], p = 0.500, n = 2) (paper 8.58 %) over 2 lists",
        "open64: agent vs fifo: tie (+9.23 % [+3.82, +14.64], p = 0.500, n = 2) (paper 10.74 %) over 2 lists"]


def test_table4_takes_the_20_robot_agent_on_15_robots_only(out):
    table4 = pd.read_csv(out / "table4.csv").set_index("list")
    assert table4.loc[0, "ppo"] == 40.0 and table4.loc[0, "ppo seeds"] == 1
    assert table4.loc[0, "bruteforce"] == 41.0
    assert table4.loc[1, ["ppo", "bruteforce"]].isna().all()
    assert markdown_rows(out / "table4.md")[1][:3] == ["0", "40.00", "41.00"]
    assert pd.read_csv(out / "table3.csv").set_index("list").loc[0, "ppo"] == 77.0


def test_ablations_table_sets_the_ablation_beside_the_paper_agent(out):
    lines = markdown_rows(out / "ablations.md")
    header = lines[0]
    assert header == ["variant", "fleet", "trained fleet", "seeds", "ppo", "ppo_sampled", "vs bruteforce", "vs fifo",
                      "vs lifo", "vs greedy_cost", "vs bruteforce_aging"]
    # The paper's agent first (Table 1's setting, then run c's), then the ablation with its one seed.
    assert lines[1] == ["paper", "10", "10", "2", "29.50 ± 0.71", "",
                        "tie (+6.35 % [+2.51, +10.19], p = 0.500, n = 2)",
                        "tie (+9.23 % [+3.82, +14.64], p = 0.500, n = 2)", "",
                        "tie (+1.67 % [-61.86, +65.20], p = 1.000, n = 2)", ""]
    assert [row[1:3] for row in lines[2:5]] == [["15", "10"], ["15", "20"], ["20", "20"]]
    # One seed on one list: no interval, a tie, however large the difference.
    assert lines[2][6] == "tie (-141.46 %, p = 1.000, n = 1)" and lines[3][6] == "tie (+2.44 %, p = 1.000, n = 1)"
    assert lines[5] == [ABLATION.replace(",", ", "), "10", "10", "1", "25.00", "26.00",
                        "tie (+20.63 % [+12.95, +28.32], p = 0.500, n = 2)",
                        "tie (+23.08 % [+17.06, +29.09], p = 0.500, n = 2)", "",
                        "tie (+16.67 % [-25.69, +59.02], p = 0.500, n = 2)", ""]
    assert len(lines) == 6
    text = (out / "ablations.md").read_text()
    assert "Every row: charging on, tasks 505, trained tasks 505, training gauss, test set similar." in text
    assert "With n = 2 lists or fewer the smallest two-sided Wilcoxon p is 2 / 2^2 = 0.5000" in text

    csv = pd.read_csv(out / "ablations.csv").set_index("variant")
    assert csv.loc[ABLATION, "seeds"] == 1 and csv.loc[ABLATION, "ppo"] == 25.0
    assert csv.loc[ABLATION, "vs bruteforce %"] == pytest.approx(100 * 6.5 / 31.5, abs=1e-4)
    # Its lists give 26 against 33 and 24 against 30: u_0 = 100 (33 x 25 / 31.5 - 26) / 31.5.
    half = T1 * 100 * abs(33 * 25 / 31.5 - 26) / 31.5
    assert csv.loc[ABLATION, ["vs bruteforce low", "vs bruteforce high"]].tolist() == pytest.approx(
        [100 * 6.5 / 31.5 - half, 100 * 6.5 / 31.5 + half], abs=1e-4)
    assert (csv.loc[ABLATION, "vs bruteforce verdict"], csv.loc[ABLATION, "vs bruteforce lists"]) == ("tie", 2)
    report = (out / "REPORT.md").read_text()
    assert (f"`{ABLATION}` (tie (+20.63 % [+12.95, +28.32], p = 0.500, n = 2); the paper's agent on the same rows: "
            "tie (+6.35 % [+2.51, +10.19], p = 0.500, n = 2))") in report


def test_baselines_table_compares_every_rule_with_bruteforce_aging(out):
    lines = markdown_rows(out / "baselines.md")
    assert lines[0] == ["lists", "bruteforce vs bruteforce_aging", "fifo vs bruteforce_aging",
                        "lifo vs bruteforce_aging", "greedy_cost vs bruteforce_aging"]
    assert lines[1] == ["5", "tie (-4.17 % [-4.17, -4.17], p = 0.062, n = 5)", "",
                        "tie (+0.00 % [-8.18, +8.18], p = 1.000, n = 5)", ""]
    # Settings without bruteforce_aging (with charging; 15 robots) have no row.
    assert len(lines) == 2
    text = (out / "baselines.md").read_text()
    assert "Every row: LA 5, charging off, fleet 10, tasks 505, training gauss, test set similar." in text
    # Every list says bruteforce is worse, but 5 lists cannot: the table says so.
    assert ("With n = 5 lists the smallest two-sided Wilcoxon p is 2 / 2^5 = 0.0625, above 0.05: those comparisons "
            "are ties whatever their size") in text

    csv = pd.read_csv(out / "baselines.csv").iloc[0]
    worse = [csv[f"bruteforce vs bruteforce_aging {k}"] for k in ("%", "low", "high", "p")]
    assert worse == pytest.approx([-100 / 24, -100 / 24, -100 / 24, 0.0625], abs=1e-4)
    assert (csv["bruteforce vs bruteforce_aging verdict"], csv["bruteforce vs bruteforce_aging lists"]) == ("tie", 5)
    u = [100 * (24 - cost) / 24 for cost in (25, 23, 26, 22, 24)]
    half = 2.7764451051977987 * pd.Series(u).std() / math.sqrt(5)
    tie = [csv[f"lifo vs bruteforce_aging {k}"] for k in ("%", "low", "high", "p")]
    assert tie == pytest.approx([0.0, -half, half, 1.0], abs=1e-4)
    assert csv["lifo vs bruteforce_aging verdict"] == "tie"
    assert "| 5 | tie (-4.17 % [-4.17, -4.17], p = 0.062, n = 5) |" in (out / "REPORT.md").read_text()


def test_the_ablation_with_a_paper_seed_stays_out_of_the_tables(out):
    assert markdown_rows(out / "table1.md")[1][3] == "31.00 ± 1.41"
    head = pd.read_csv(out / "headline.csv").set_index("policy")
    assert head.loc["greedy_cost", "improvement %"] == pytest.approx(100 * (30 - 29.5) / 30, abs=1e-4)
    # Run d's seed 0 is not averaged with run a's: no agent cell differs between runs.
    assert "Warnings:" not in (out / "REPORT.md").read_text()


def test_figures_report_and_no_temporary_files(out):
    for figure in ("figure3.png", "figure3_ablations.png"):
        assert (out / figure).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    report = (out / "REPORT.md").read_text()
    assert "![Figure 3" in report and "(figure3_ablations.png)" in report
    assert "| gauss | True | 10 | 505 | 2 | 3 |" in report
    # The paper's own Table 1 compared the same way, its 50 cells the units (one value each).
    assert ("gives +4.99 % [+4.10, +5.87], p < 0.001, n = 50 over bruteforce and "
            "+8.88 % [+8.23, +9.53], p < 0.001, n = 50 over fifo") in report
    assert ("bruteforce's TRTO 10.00 against the agent's 10.00 (the agent vs bruteforce: "
            "tie (+0.00 % [+0.00, +0.00], p = 1.000, n = 2))") in report
    assert not list(out.glob(".*"))


def test_runs_that_disagree_on_a_baseline_are_warned_about(runs, tmp_path, capsys):
    rows({"policy": "fifo", "list": 0, "cost": 35.0}, seed=2).to_parquet(runs / "a" / "eval.parquet")
    build(runs, tmp_path / "out")
    assert "warning: 1 baseline cells differ between runs" in capsys.readouterr().err


@pytest.mark.parametrize("setup, message", [
    (lambda root: None, "error: no eval.parquet under"),
    (lambda root: (root / "eval.parquet").write_bytes(b"not parquet"), "error: cannot read"),
    (lambda root: pd.DataFrame({"policy": ["fifo"]}).to_parquet(root / "eval.parquet"), "lacks columns"),
    (lambda root: rows({"policy": "fifo", "list": 0, "cost": float("inf")}, seed=0).to_parquet(root / "eval.parquet"),
     "has infinite values in cost"),
])
def test_bad_runs_give_one_line_and_exit_2(tmp_path, capsys, setup, message):
    root = tmp_path / "runs"
    root.mkdir()
    setup(root)
    assert main(["--runs", str(root), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and message in err and err.count("\n") == 1


def beyond_runs(root, different_rollout: float = 21.0):
    """Run e's rules, run f (PairNet's two seeds at 22 and 20 on every similar gauss list, the tree teacher's
    PairNet's two at 18, the rollout at 21, the clairvoyant reference at 20) and
    run g: the uniform-trained test sets, bruteforce_aging 24 and the rollout 21 on every list. uniform/different
    plays the gauss lists of gauss/similar again (the rollout there at `different_rollout`); uniform/similar
    the five uniform lists."""
    (root / "f").mkdir(parents=True)
    (root / "g").mkdir()
    (make_runs(root.parent / "all") / "e").rename(root / "e")
    learned = [{"policy": "pairnet", "list": i, "cost": cost, "charging": False, "agent": agent, "seed": seed}
               for agent, seeds in (("default", ((0, 22.0), (1, 20.0))),
                                    ("trainer.teacher_width=3", ((0, 18.0), (1, 18.0))))
               for seed, cost in seeds for i in range(5)]
    planned = [{"policy": policy, "list": i, "cost": cost, "charging": False, "agent": "", "seed": 0}
               for policy, cost in (("rollout", 21.0), ("rollout_tree_full", 20.0)) for i in range(5)]
    pd.DataFrame([{**BASE, **cell} for cell in learned + planned]).to_parquet(root / "f" / "eval.parquet")
    uniform = [{"train_dataset": "uniform", "test_set": test_set, "test_dataset": source, "policy": policy,
                "list": i, "cost": cost, "charging": False, "agent": "", "seed": 0}
               for test_set, source, rollout in (("similar", "uniform", 21.0),
                                                 ("different", "gauss", different_rollout))
               for policy, cost in (("bruteforce_aging", 24.0), ("rollout", rollout)) for i in range(5)]
    pd.DataFrame([{**BASE, **cell} for cell in uniform]).to_parquet(root / "g" / "eval.parquet")
    return root


def test_beyond_sets_each_learned_agent_and_planner_against_bruteforce_aging(tmp_path):
    """PairNet: (24 - 21) / 24 = 12.50 % on every list (its seeds' mean 21), so the interval is that value, and
    5 lists give p = 0.0625: a tie. The `all` row holds each physical list once: the gauss lists of
    gauss/similar and uniform/different once, the uniform lists once, 10 in all, not 15; there the rollout's
    12.50 % on every list has p = 2 / 2^10 and is better."""
    runs = beyond_runs(tmp_path / "runs")
    build(runs, tmp_path / "out")
    lines = markdown_rows(tmp_path / "out" / "beyond.md")
    rows = [dict(zip(lines[0], line)) for line in lines[1:]]
    assert [(r["training"], r["test set"], r["lists"]) for r in rows] == [
        ("gauss", "similar", "5"), ("uniform", "similar", "5"), ("uniform", "different", "5"), ("all", "all", "10")]
    head = rows[0]
    assert (head["fleet"], head["tasks"], head["charging"]) == ("10", "505", "off")
    assert (head["bruteforce_aging"], head["pairnet"], head["rollout"], head["ppo"]) == ("24.00", "21.00 ± 1.41",
                                                                                          "21.00", "")
    assert head["pairnet vs bruteforce_aging"] == "tie (+12.50 % [+12.50, +12.50], p = 0.062, n = 5)"
    # The tree teacher's PairNet is its own column, by its agent label, and does not enter PairNet's.
    assert head["pairnet_tree"] == "18.00 ± 0.00"
    assert head["pairnet_tree vs bruteforce_aging"] == "tie (+25.00 % [+25.00, +25.00], p = 0.062, n = 5)"
    assert head["rollout vs bruteforce_aging"] == "tie (+12.50 % [+12.50, +12.50], p = 0.062, n = 5)"
    # The clairvoyant reference has its own column: (24 - 20) / 24.
    assert (head["rollout_tree_full"], head["rollout_tree_full vs bruteforce_aging"]) == (
        "20.00", "tie (+16.67 % [+16.67, +16.67], p = 0.062, n = 5)")
    # No rollout_la_only run: nothing to set PairNet against.
    assert head["pairnet vs rollout_la_only"] == ""
    pooled = rows[3]
    assert (pooled["bruteforce_aging"], pooled["rollout"], pooled["pairnet"]) == ("24.00", "21.00", "21.00 ± 1.41")
    assert pooled["rollout vs bruteforce_aging"] == "+12.50 % [+12.50, +12.50], p = 0.002, n = 10"
    assert pooled["pairnet vs bruteforce_aging"] == "tie (+12.50 % [+12.50, +12.50], p = 0.062, n = 5)"
    text = (tmp_path / "out" / "beyond.md").read_text()
    assert "Unit: the task list" in text and "With n = 5 lists the smallest two-sided Wilcoxon p" in text
    csv = pd.read_csv(tmp_path / "out" / "beyond.csv")
    assert (csv.loc[0, "pairnet seeds"], csv.loc[0, "pairnet vs ref lists"], csv.loc[0, "pairnet vs ref verdict"]) == (
        2, 5, "tie")
    assert csv.loc[3, "rollout vs ref lists"] == 10
    assert csv.loc[3, "rollout vs ref p"] == pytest.approx(2 / 2**10, abs=1e-7)
    assert csv.loc[3, "rollout vs ref verdict"] == "better"


def test_a_rule_that_plays_one_list_two_ways_is_refused(tmp_path, capsys):
    runs = beyond_runs(tmp_path / "runs", different_rollout=21.5)
    assert main(["--runs", str(runs), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: rollout costs 0.500 apart on one gauss list (0, charging False, fleet 10)")
    assert err.count("\n") == 1


def test_tables_read_one_stream(tmp_path):
    """Runs of the sealed stream and of the development set are never pooled: the sealed one is the default,
    the other is chosen by name, and a mix without the sealed stream must be chosen from."""
    def run(folder: str, stream: str | None, cost: float) -> None:
        frame = rows({"policy": "fifo", "list": 0, "cost": cost}, seed=0)
        if stream is not None:
            frame["stream"] = stream
        (tmp_path / folder).mkdir(parents=True)
        frame.to_parquet(tmp_path / folder / "eval.parquet")

    run("old", None, 30.0)
    assert set(load_evals(tmp_path).stream) == {"development"}
    run("new", "sealed", 31.0)
    assert load_evals(tmp_path).cost.tolist() == [31.0]
    assert load_evals(tmp_path, "development").cost.tolist() == [30.0]
    with pytest.raises(BadInput, match="no run under .* is of the stream '7'; there are development, sealed"):
        load_evals(tmp_path, "7")
    (tmp_path / "new" / "eval.parquet").unlink()
    run("other", "12345", 32.0)
    with pytest.raises(BadInput, match="are of the streams 12345, development: choose one with --stream"):
        load_evals(tmp_path)
