"""`make tables`: the analogues of the paper's Tables 1-6, its headline and Figure 3, from runs/.

`python -m analysis.tables [--runs DIR] [--out DIR]` reads every `eval.parquet` under DIR (and
the `train.csv` beside it) and writes, under --out, `tableN.md` / `tableN.csv`,
`headline.md` / `headline.csv`, `ablations.md` / `ablations.csv`, `baselines.md` /
`baselines.csv`, `beyond.md` / `beyond.csv`, `warehouse.md` / `warehouse.csv` (when a run is on the Moving AI
warehouse, `analysis.warehouse`), `figure3.png`, `figure3_ablations.png` (when an ablation has training curves
with charging) and `REPORT.md`. Costs are x 10^3, as stored. Every comparison of two policies
comes with its 95 % t-interval, Wilcoxon p, verdict and n over task lists (`analysis.stats`), in the
CSV as numbers and in the Markdown as text.

This module computes the tables from the cells of `analysis.cells` (whose docstring says which
agent they show and how runs' rows become cells) and `build` writes every output file: the text
comes from `analysis.markdown`, the figures from `analysis.figures`, REPORT.md from
`analysis.report`.
"""

import math
import sys
from pathlib import Path

import pandas as pd

from analysis import paper
from analysis.cells import (AGENTS, SEEDED, DEFAULT_LAYOUT, LA, ORDERS, PAPER, PHYSICAL, REFERENCE, SCALING, SETTING,
                            TABLE1, TEST_SETS, BadInput, Setting, baselines, cell_stats, comparison, load_evals,
                            load_training, paired_units, rank, seed_samples, select, table_policies)
from analysis.beyond import BEYOND_NOTE, beyond_table, beyond_text
from analysis.warehouse import WAREHOUSE_NOTE, targets_text, warehouse_table, warehouse_text
from analysis.figures import curve_summary, figure3, figure3_ablations
from analysis.markdown import (AGENT_NOTE, RUN_TIME, STATS_NOTE, ablations_text, baselines_text, comparison_text,
                               cost_table_text, few_lists_note, headline_text, lists_counts, per_layout_markdown,
                               policy_label, seed_note)
from analysis.report import report
from analysis.stats import fields
from heural.files import atomic_write_bytes
from heural.errors import OneLineParser

# Table 1's lists, 0-4, under each of TEST_SETS.
LISTS = range(5)
COMPONENTS = {"trto": "TRTO", "ttgt": "TTGT", "penalty": "penalty", "cost": "total"}
# Within one table's selection a cell is fixed by these.
KEY = ["layout", "charging", "train_dataset", "test_set", "list", "policy"]


# Rows


def _index(cells: pd.DataFrame) -> dict[tuple, dict]:
    return {tuple(r[k] for k in KEY): r for r in cells.to_dict("records")}


def _put(record: dict, label: str, cell: dict | None, value: str, policy: str) -> None:
    """Write one table cell: its mean, and for the agent its std and seed count."""
    record[label] = cell[f"{value}_mean"] if cell else math.nan
    if policy in AGENTS:
        record[f"{label} std"] = cell[f"{value}_std"] if cell else math.nan
        record[f"{label} seeds"] = cell["seeds"] if cell else math.nan


def _layouts(cells: pd.DataFrame) -> list[str]:
    present = set(cells.layout) or {DEFAULT_LAYOUT}
    return sorted(present, key=lambda name: rank(name, (DEFAULT_LAYOUT,)))


def _rows(cells: pd.DataFrame, columns: list[str], skeleton: list[tuple]) -> list[tuple]:
    """The paper's rows (`skeleton`) for each layout, plus any other row the cells have, in order."""
    columns = ["layout", *columns]
    keys = {(layout, *row) for layout in _layouts(cells) for row in skeleton}
    keys |= set(cells[columns].itertuples(index=False, name=None))

    def order(key: tuple) -> tuple:
        return tuple(rank(v, ORDERS[c]) if c in ORDERS else (v,) for c, v in zip(columns, key))

    return sorted(keys, key=order)


# Tables


def table1(stats: pd.DataFrame) -> pd.DataFrame:
    """Cost per training dataset x test set x list, charging then not, and run time per task last."""
    cells = select(stats, TABLE1)
    found = _index(cells)
    skeleton = [(d, t, i) for d, sets in TEST_SETS.items() for t in sets for i in LISTS]
    policies = table_policies(stats)
    records = []
    for layout, train, test_set, i in _rows(cells, ["train_dataset", "test_set", "list"], skeleton):
        record = {"layout": layout, "training": train, "test set": test_set, "list": i}
        for charging in (True, False):
            for p in policies:
                _put(record, policy_label(p, charging), found.get((layout, charging, train, test_set, i, p)), "cost", p)
        records.append(record)
    for layout in _layouts(cells):
        record = {"layout": layout, "training": RUN_TIME, "test set": "", "list": None}
        for charging in (True, False):
            for p in policies:
                block = cells[(cells.layout == layout) & (cells.charging == charging) & (cells.policy == p)]
                record[policy_label(p, charging)] = block.s_per_task_mean.mean()
        records.append(record)
    return pd.DataFrame(records).astype({"list": "Int64"})


def table2(stats: pd.DataFrame) -> pd.DataFrame:
    """Cost components per similar gauss list with charging, one column per policy, then their means."""
    cells = select(stats, TABLE1, train_dataset="gauss", test_set="similar", charging=True)
    found = _index(cells)
    policies = table_policies(stats)
    records = []
    for layout, i in _rows(cells, ["list"], [(i,) for i in LISTS]):
        for value, name in COMPONENTS.items():
            record = {"layout": layout, "list": i, "component": name}
            for p in policies:
                _put(record, p, found.get((layout, True, "gauss", "similar", i, p)), value, p)
            records.append(record)
    table = pd.DataFrame(records)
    means = table.groupby(["layout", "component"], sort=False)[policies].mean().reset_index()
    return pd.concat([table, means.assign(list="mean")], ignore_index=True)[table.columns]


def scaling_table(stats: pd.DataFrame, setting: Setting) -> pd.DataFrame:
    """Tables 3-6: cost per similar gauss list with charging, one column per policy."""
    cells = select(stats, setting, train_dataset="gauss", test_set="similar", charging=True)
    found = _index(cells)
    records = []
    for layout, i in _rows(cells, ["list"], [(i,) for i in LISTS]):
        record = {"layout": layout, "list": i}
        for p in table_policies(stats):
            _put(record, p, found.get((layout, True, "gauss", "similar", i, p)), "cost", p)
        records.append(record)
    return pd.DataFrame(records)


def headline(samples: pd.DataFrame, stats: pd.DataFrame) -> pd.DataFrame:
    """Per policy over Table 1's lists: the agent's % improvement on it, its interval, p and verdict, and run time.

    Improvement over a baseline = (mean baseline cost - mean agent cost) / mean baseline cost x 100,
    both means over the physical lists of Table 1 (x charging) where both have a result. Table 1's
    cells are dataset x test set x list, but gauss/similar and uniform/different play the same lists
    (as do gauss/totally_different and uniform/similar, `analysis.cells.PHYSICAL`): such a list is
    one unit, the agent's value on it the mean over every seed of both trainings that played it, so
    that no rule's cost on a list is counted twice. The paper counts cells, so its 8.58 % and
    10.74 % weigh those lists twice (the note under the headline says so). Positive: the agent is
    cheaper.
    """
    cells = select(stats, TABLE1)
    units = select(samples, TABLE1)
    where = ["charging", *PHYSICAL]
    records = []
    for layout in _layouts(cells):
        here = units[units.layout == layout]
        agent = here[here.policy == "ppo"]
        for p in table_policies(stats):
            c = None if p == "ppo" else comparison(paired_units(agent, here[here.policy == p], where))
            mine = cells[(cells.layout == layout) & (cells.policy == p)]
            lists = len(mine.drop_duplicates(where)) if p == "ppo" else c.lists if c else 0
            records.append({"layout": layout, "policy": p, "lists": lists,
                            "agent cost": math.nan if c is None else c.mean_a,
                            "policy cost": math.nan if c is None else c.mean_b, **fields("improvement", c),
                            "paper %": paper.HEADLINE_PCT.get(p, math.nan), "s/task": mine.s_per_task_mean.mean(),
                            "paper s/task": _paper_s_per_task(p)})
    return pd.DataFrame(records)


def _paper_s_per_task(policy: str) -> float:
    values = [block[policy] for block in paper.TABLE1_S_PER_TASK.values() if policy in block]
    return sum(values) / len(values) if values else math.nan


# An ablations row: the agent variant, its setting and the test set.
ABLATION_ROW = ["agent", *SETTING, "test_set"]


def ablation_units(samples: pd.DataFrame, baseline: str) -> pd.DataFrame:
    """The greedy agent's units (every variant, setting and test set at LA 5) paired with `baseline`'s.

    A variant's cell is matched with the baseline's on the fleet and tasks evaluated on, not the
    ones it was trained for.
    """
    agent = samples[(samples.policy == "ppo") & (samples.la == LA)]
    base = samples[(samples.policy == baseline) & (samples.la == LA)]
    where = ["layout", "charging", "fleet", "tasks", "train_dataset", "test_set", "list"]
    return paired_units(agent, base, where, by=("agent", "train_fleet", "train_tasks"))


def ablations(samples: pd.DataFrame, units: dict[str, pd.DataFrame]) -> pd.DataFrame:
    """Per agent variant x SETTING x test set at LA 5: the agent's cost and its % improvement on each baseline.

    `ppo` / `ppo_sampled`: each seed's mean over the lists, then their mean and std over seeds.
    `vs <baseline>` (`units`: baseline -> its `ablation_units`): the headline's improvement over
    the lists both have, with its interval, p and verdict over the row's lists. Rows: the
    paper's agent first, then the variants by name, each in Table 1's order of settings.
    """
    agent = samples[samples.policy.isin(AGENTS) & (samples.la == LA)]
    versus = [c for b in units for c in fields(f"vs {b}", None)]
    columns = ["variant", *SETTING, "test_set", "seeds", *[f"{p}{s}" for p in AGENTS for s in ("", " std")],
               "ppo_sampled seeds", *versus]
    if not len(agent):
        return pd.DataFrame(columns=columns)
    per_seed = agent.groupby([*ABLATION_ROW, "policy", "sample"]).cost.mean()
    over = per_seed.groupby(level=[*ABLATION_ROW, "policy"]).agg(["mean", "std", "size"]).unstack("policy")
    over = over.reindex(columns=pd.MultiIndex.from_product([["mean", "std", "size"], AGENTS]))
    table = pd.DataFrame({"seeds": over["size", "ppo"], "ppo": over["mean", "ppo"], "ppo std": over["std", "ppo"],
                          "ppo_sampled": over["mean", "ppo_sampled"], "ppo_sampled std": over["std", "ppo_sampled"],
                          "ppo_sampled seeds": over["size", "ppo_sampled"]}).reset_index()
    for b, u in units.items():
        compared = {key: comparison(part) for key, part in u.groupby(ABLATION_ROW)}
        table = pd.concat([table, pd.DataFrame([fields(f"vs {b}", compared.get(key)) for key in
                                                table[ABLATION_ROW].itertuples(index=False, name=None)])], axis=1)
    records = table.rename(columns={"agent": "variant"}).to_dict("records")

    def order(r: dict) -> tuple:
        return (rank(r["layout"], ORDERS["layout"]), r["variant"] != PAPER, r["variant"],
                rank(r["train_dataset"], ORDERS["train_dataset"]), not r["charging"], r["fleet"], r["tasks"],
                r["train_fleet"], r["train_tasks"], rank(r["test_set"], ORDERS["test_set"]))

    return pd.DataFrame(sorted(records, key=order), columns=columns)


def ablation_summary(units: pd.DataFrame, abl: pd.DataFrame) -> pd.DataFrame:
    """Each variant's improvement on a baseline over all its ablations rows (`units`: that baseline's
    `ablation_units`), and the paper's agent's over the same rows; the best variant first.

    A list is then one (setting, test set, list).
    """
    row = ABLATION_ROW[1:]
    records = []
    for variant, mine in units[units.agent != PAPER].groupby("agent"):
        rows = abl[abl.variant == variant][row]
        paper_units = units[units.agent == PAPER].merge(rows.drop_duplicates(), on=row)
        own, theirs = (comparison(u) for u in (mine, paper_units))
        records.append({"variant": variant, "rows": len(rows), **fields("variant", own), **fields("paper", theirs)})
    columns = ["variant", "rows", *fields("variant", None), *fields("paper", None)]
    return pd.DataFrame(records, columns=columns).sort_values("variant %", ascending=False, kind="stable")


# baselines.md: one row per setting and test set.
BASELINE_ROW = ["layout", "la", "fleet", "tasks", "charging", "train_dataset", "test_set"]


def baseline_table(samples: pd.DataFrame) -> pd.DataFrame:
    """Every baseline against REFERENCE per BASELINE_ROW: the improvement of the baseline over it, positive
    when the baseline is cheaper, with its interval over the lists, p and verdict."""
    rules = samples[~samples.policy.isin(SEEDED)]
    others = [p for p in baselines(rules) if p != REFERENCE]
    columns = [*BASELINE_ROW, "lists", *[c for p in others for c in fields(f"{p} vs {REFERENCE}", None)]]
    records = []
    for key, here in rules.groupby(BASELINE_ROW):
        mine = here[here.policy == REFERENCE]
        if not len(mine):
            continue
        record = {**dict(zip(BASELINE_ROW, key)), "lists": mine["list"].nunique()}
        for p in others:
            units = paired_units(here[here.policy == p], mine, [*BASELINE_ROW, "list"])
            record.update(fields(f"{p} vs {REFERENCE}", comparison(units)))
        records.append(record)

    def order(r: dict) -> tuple:
        return (rank(r["layout"], ORDERS["layout"]), r["la"], r["fleet"], r["tasks"],
                rank(r["train_dataset"], ORDERS["train_dataset"]), not r["charging"],
                rank(r["test_set"], ORDERS["test_set"]))

    return pd.DataFrame(sorted(records, key=order), columns=columns)


# Output


ABLATION_NOTE = ("Cost x 10^3, lower is better, LA 5, every test set. One row per agent variant (paper: the paper's "
                 "agent; else the training settings it changes) x setting x test set. ppo (greedy) and "
                 "ppo_sampled: each seed's mean over the lists, then mean ± std (ddof 1) over seeds. vs <baseline>: "
                 "(mean baseline cost - mean ppo cost) / mean baseline cost x 100 over the lists both have "
                 "(ppo's list: its mean over seeds), positive when the agent is cheaper, as in the headline; "
                 "its interval and p are over the row's lists.")
BASELINE_NOTE = (f"Cost x 10^3 per LA, fleet, tasks, charging, test set. <baseline> vs {REFERENCE}: (mean "
                 f"{REFERENCE} cost - mean baseline cost) / mean {REFERENCE} cost x 100 over the test set's "
                 f"lists, positive when the baseline is cheaper than {REFERENCE}, the strongest rule. Both are "
                 "deterministic but random and rollout_la_only, which are averaged over their seeds on a list.")


def _csv(table: pd.DataFrame) -> str:
    return table.to_csv(index=False, float_format="%.6g")


def build(runs: Path, out: Path, stream: str | None = None) -> tuple[pd.DataFrame, list[str]]:
    """Read `runs` of one test `stream` (analysis.cells.load_evals), write every output under `out`; returns the
    headline and the warnings."""
    evals = load_evals(runs, stream)
    train = load_training(evals)
    samples = seed_samples(evals)
    stats, warnings = cell_stats(samples)
    out.mkdir(parents=True, exist_ok=True)

    t1 = table1(stats)
    atomic_write_bytes(out / "table1.csv", _csv(t1))
    atomic_write_bytes(out / "table1.md", per_layout_markdown(
        "Table 1: cost on the test sets, LA 5, 10 robots, 505 tasks",
        [AGENT_NOTE, seed_note(t1), f"Last row: {RUN_TIME}, the mean over the column's cells."],
        cost_table_text(t1, ["layout", "training", "test set", "list"]), 3))

    t2 = table2(stats)
    atomic_write_bytes(out / "table2.csv", _csv(t2))
    atomic_write_bytes(out / "table2.md", per_layout_markdown(
        "Table 2: cost components, gauss, charging, similar lists, LA 5, 10 robots, 505 tasks",
        [AGENT_NOTE, seed_note(t2), "total is the episode cost (equation 1: TRTO + alpha TTGT + beta penalty); "
         "the mean rows average the lists above."],
        cost_table_text(t2, ["layout", "list", "component"]), 2))

    scaling = []
    for number, varied, setting in SCALING:
        table = scaling_table(stats, setting)
        scaling.append(table)
        atomic_write_bytes(out / f"table{number}.csv", _csv(table))
        atomic_write_bytes(out / f"table{number}.md", per_layout_markdown(
            f"Table {number}: {varied}, gauss, charging, similar lists, LA 5", [AGENT_NOTE, seed_note(table)],
            cost_table_text(table, ["layout", "list"]), 1))

    head = headline(samples, stats)
    atomic_write_bytes(out / "headline.csv", _csv(head))
    atomic_write_bytes(out / "headline.md", per_layout_markdown(
        "Headline: the agent's cost improvement over each baseline on Table 1",
        ["Improvement = (mean baseline cost - mean agent cost) / mean baseline cost x 100 over Table 1's "
         "physical lists x charging where both have a result; unit: the task list, n: those lists. "
         "Gauss/similar and uniform/different hold the same lists, as do gauss/totally_different and "
         "uniform/similar: such a list is one unit, the agent's value on it the mean over every seed of both "
         "trainings that played it, so no rule's cost is counted twice (the paper's 8.58 % and 10.74 % count "
         "Table 1's cells, which weigh those lists twice). "
         "s/task: mean over the policy's Table 1 cells. Paper: Section 5.4 and Table 1's last row.", STATS_NOTE,
         *few_lists_note(head["improvement lists"])],
        headline_text(head), 1))

    units = {b: ablation_units(samples, b) for b in baselines(samples)}
    abl = ablations(samples, units)
    atomic_write_bytes(out / "ablations.csv", _csv(abl))
    text, constant = ablations_text(abl)
    atomic_write_bytes(out / "ablations.md", per_layout_markdown(
        "Ablations: each agent variant beside the paper's agent and the baselines",
        [ABLATION_NOTE, STATS_NOTE, *few_lists_note(lists_counts(abl)),
         f"Every row: {', '.join(constant) or 'settings as shown'}."], text,
        text.columns.get_loc("seeds") - 1))
    summary = ablation_summary(units["bruteforce"], abl)

    rules = baseline_table(samples)
    atomic_write_bytes(out / "baselines.csv", _csv(rules))
    text, constant = baselines_text(rules)
    atomic_write_bytes(out / "baselines.md", per_layout_markdown(
        f"Baselines: every rule against {REFERENCE}",
        [BASELINE_NOTE, STATS_NOTE, *few_lists_note(lists_counts(rules)),
         f"Every row: {', '.join(constant) or 'settings as shown'}."], text,
        text.columns.get_loc("lists") - 1))

    room = beyond_table(samples)
    atomic_write_bytes(out / "beyond.csv", _csv(room))
    atomic_write_bytes(out / "beyond.md", per_layout_markdown(
        f"Beyond the paper: every policy against {REFERENCE}, the strongest rule",
        [BEYOND_NOTE, STATS_NOTE, *few_lists_note(lists_counts(room))], beyond_text(room), 6))

    scale = warehouse_table(evals)
    if len(scale):
        atomic_write_bytes(out / "warehouse.csv", _csv(scale))
        atomic_write_bytes(out / "warehouse.md", per_layout_markdown(
            f"Warehouse scale: every allocator against {REFERENCE}",
            [f"{WAREHOUSE_NOTE} The lists are of the {evals.stream.iloc[0]} stream.", STATS_NOTE,
             *few_lists_note(lists_counts(scale)), *targets_text(scale)],
            warehouse_text(scale), 7))
    else:
        for name in ("warehouse.csv", "warehouse.md"):
            (out / name).unlink(missing_ok=True)

    paper_train = train[train.agent == PAPER]
    curves = curve_summary(paper_train)
    if len(paper_train):
        atomic_write_bytes(out / "figure3.png", figure3(paper_train))
    else:
        (out / "figure3.png").unlink(missing_ok=True)
    abl_figure = bool(len(train)) and ((train.agent != PAPER) & train.charging.astype(bool)).any()
    if abl_figure:
        atomic_write_bytes(out / "figure3_ablations.png", figure3_ablations(train))
    else:
        (out / "figure3_ablations.png").unlink(missing_ok=True)
    atomic_write_bytes(out / "REPORT.md", report(runs, evals, samples, t1, t2, scaling, head, curves, abl, summary, rules,
                                     abl_figure, warnings))
    return head, warnings


def main(argv: list[str] | None = None) -> int:
    parser = OneLineParser(prog="python -m analysis.tables", description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=Path, default=Path("runs"), help="folder searched for eval.parquet")
    parser.add_argument("--out", type=Path, default=Path("analysis/out"), help="folder the outputs go to")
    parser.add_argument("--stream", help="the test stream whose runs are read: sealed (the default when there is "
                                         "one), development, or another eval.test_seed's number")
    args = parser.parse_args(argv)
    try:
        head, warnings = build(args.runs, args.out, args.stream)
    except BadInput as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except OSError as e:
        print(f"error: cannot access {e.filename}: {e.strerror}", file=sys.stderr)
        return 2
    for w in warnings:
        print(w, file=sys.stderr)
    for r in head[head.policy.isin(("bruteforce", "fifo"))].to_dict("records"):
        print(f"{r['layout']}: agent vs {r['policy']}: {comparison_text(r, 'improvement')} (paper "
              f"{r['paper %']:.2f} %) over {r['lists']} lists" if r["lists"]
              else f"{r['layout']}: agent vs {r['policy']}: no common list")
    print(f"tables, figures and REPORT.md in {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
