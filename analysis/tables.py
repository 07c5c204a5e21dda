"""`make tables`: the analogues of the paper's Tables 1-6, its headline and Figure 3, from runs/.

`python -m analysis.tables [--runs DIR] [--out DIR]` reads every `eval.parquet` under DIR (and
the `train.csv` beside it) and writes, under --out, `tableN.md` / `tableN.csv`,
`headline.md` / `headline.csv`, `ablations.md` / `ablations.csv`, `figure3.png`,
`figure3_ablations.png` (when an ablation has training curves with charging) and `REPORT.md`.
Costs are x 10^3, as stored.

Which agent: eval.parquet's `agent` column is "paper" for the paper's agent and, for an ablation,
the training settings it changes ("trainer.reward_scale=0.01,..."); files without the column
hold the paper's agent. Tables 1-6, the headline and Figure 3 show the paper's agent only; the
ablations table sets every variant beside it.

How cells are aggregated: a cell is one (layout, LA, fleet, tasks, trained fleet and tasks,
charging, training dataset, test set, list, policy, agent). Baselines are deterministic on the fixed
test lists, so each run repeats them: the rows of a baseline cell are averaged into one value
(they are equal; a warning counts the cells where runs disagree, e.g. runs of different code).
The agent (`ppo`, `ppo_sampled`) differs by training seed: the rows of one seed are averaged
the same way, then the cell is the mean over seeds +- their sample standard deviation (ddof 1),
the mean alone for a single seed. Summary rows (run time per task, Table 2's means) are plain
means of the cells above them. The ablations table takes, per seed, the mean over the lists
first, then the mean +- std over seeds.
"""

import io
import math
import os
import sys
from dataclasses import dataclass
from pathlib import Path

import pandas as pd
from matplotlib.figure import Figure

from analysis import paper
from heural.errors import OneLineParser

AGENTS = ("ppo", "ppo_sampled")
# The `agent` of the paper's agent; any other is an ablation.
PAPER = "paper"
# Table columns: the paper's agent and two baselines, then our two extra baselines.
COLUMNS = ("ppo", "bruteforce", "fifo", "greedy_cost", "bruteforce_aging")
LA = 5
DEFAULT_LAYOUT = "open64"
# Table 1's rows in the paper's order: training dataset -> its test sets, lists 0-4.
TEST_SETS = {
    "gauss": ("similar", "moderately_different", "totally_different"),
    "uniform": ("similar", "different"),
}
TEST_SET_ORDER = ("similar", "moderately_different", "totally_different", "different")
LISTS = range(5)
COMPONENTS = {"trto": "TRTO", "ttgt": "TTGT", "penalty": "penalty", "cost": "total"}
RUN_TIME = "avg run time (s/task)"

CELL = ["layout", "la", "fleet", "tasks", "train_fleet", "train_tasks", "charging",
        "train_dataset", "test_set", "list", "policy", "agent"]
VALUES = ["cost", "trto", "ttgt", "penalty", "s_per_task"]
REQUIRED = (set(CELL) - {"train_fleet", "train_tasks", "agent"}) | {"seed"} | set(VALUES)
# Within one table's selection a cell is fixed by these.
KEY = ["layout", "charging", "train_dataset", "test_set", "list", "policy"]
# Figure 3 draws one panel per trained agent setting.
PANEL = ["layout", "train_dataset", "charging", "train_fleet", "train_tasks"]
# Figure 3's summary in REPORT.md compares the first and last this many training episodes.
EDGE_EPISODES = 30
# The ablations table: one row per agent variant x SETTING x test set; its % columns compare the
# greedy agent with these baselines.
SETTING = ["layout", "charging", "fleet", "tasks", "train_fleet", "train_tasks", "train_dataset"]
VERSUS = ("fifo", "bruteforce", "greedy_cost", "bruteforce_aging")
# figure3_ablations.png smooths each variant's mean training cost over this many episodes.
SMOOTH = 10


class BadInput(Exception):
    """A missing or unreadable input; its message is the one line the user sees (exit 2)."""


@dataclass(frozen=True)
class Setting:
    """The fleet and task count evaluated on, and the ones the agent was trained for."""

    fleet: int
    tasks: int
    train_fleet: int
    train_tasks: int


TABLE1 = Setting(10, 505, 10, 505)
# Tables 3-6: gauss, charging, the similar test lists; the table's number, what it varies, setting.
SCALING = (
    (3, "20 robots, 505 tasks (agent trained with 20 robots)", Setting(20, 505, 20, 505)),
    (4, "15 robots, 505 tasks (the 20-robot agent, not retrained)", Setting(15, 505, 20, 505)),
    (5, "10 robots, 255 tasks (the 505-task agent, not retrained)", Setting(10, 255, 10, 505)),
    (6, "10 robots, 1005 tasks (the 505-task agent, not retrained)", Setting(10, 1005, 10, 505)),
)


# Loading


def load_evals(runs: Path) -> pd.DataFrame:
    """Every eval.parquet under `runs`, one frame with a `run` column (the run's folder)."""
    if not runs.is_dir():
        raise BadInput(f"runs directory {runs} does not exist")
    files = sorted(runs.rglob("eval.parquet"))
    if not files:
        raise BadInput(f"no eval.parquet under {runs}")
    frames = []
    for path in files:
        try:
            d = pd.read_parquet(path)
        except (OSError, ValueError) as e:
            raise BadInput(f"cannot read {path}: {_first_line(e)}") from None
        missing = REQUIRED - set(d.columns)
        if missing:
            raise BadInput(f"{path} lacks columns {', '.join(sorted(missing))}")
        # Files written before train_fleet / train_tasks existed were trained as evaluated.
        for trained, evaluated in (("train_fleet", "fleet"), ("train_tasks", "tasks")):
            if trained not in d.columns:
                d[trained] = d[evaluated]
        if "agent" not in d.columns:
            d["agent"] = d.policy.isin(AGENTS).map({True: PAPER, False: ""})
        frames.append(d[CELL + ["seed"] + VALUES].assign(run=str(path.parent)))
    return pd.concat(frames, ignore_index=True)


def load_training(evals: pd.DataFrame) -> pd.DataFrame:
    """Every train.csv beside an eval.parquet, labelled with its run's PANEL and agent from the eval rows."""
    frames = []
    for run, rows in evals.groupby("run", sort=True):
        path = Path(run) / "train.csv"
        if not path.is_file():
            continue
        try:
            t = pd.read_csv(path)
        except (OSError, ValueError) as e:
            raise BadInput(f"cannot read {path}: {_first_line(e)}") from None
        missing = {"episode", "cost"} - set(t.columns)
        if missing:
            raise BadInput(f"{path} lacks columns {', '.join(sorted(missing))}")
        if "validation_cost" not in t.columns:
            t["validation_cost"] = math.nan
        agent = rows[rows.policy.isin(AGENTS)]
        label = (agent if len(agent) else rows).iloc[0]
        frames.append(t[["episode", "cost", "validation_cost"]].assign(
            run=run, **{k: label[k] for k in [*PANEL, "agent"]}))
    columns = ["episode", "cost", "validation_cost", "run", *PANEL, "agent"]
    return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame(columns=columns)


def _first_line(e: Exception) -> str:
    return (str(e).strip().splitlines() or [type(e).__name__])[0]


# Cells


def seed_samples(evals: pd.DataFrame) -> pd.DataFrame:
    """Per cell and `sample` (the agent's training seed, -1 for a baseline): its rows' mean and cost spread."""
    sample = evals.seed.where(evals.policy.isin(AGENTS), -1)
    groups = evals.assign(sample=sample).groupby(CELL + ["sample"], sort=False)
    return groups[VALUES].mean().assign(spread=groups.cost.max() - groups.cost.min()).reset_index()


def cell_stats(samples: pd.DataFrame) -> tuple[pd.DataFrame, list[str]]:
    """Per cell: `<value>_mean`, `<value>_std` and `seeds` (see the module docstring), and warnings."""
    warnings = []
    for kind, rows in (("baseline", samples[samples["sample"] < 0]), ("agent seed", samples[samples["sample"] >= 0])):
        bad = rows[rows.spread > 1e-9]
        if len(bad):
            e = bad.iloc[0]
            warnings.append(
                f"warning: {len(bad)} {kind} cells differ between runs, averaged (e.g. {e['policy']} "
                f"{e['train_dataset']}/{e['test_set']} list {e['list']}, charging {e['charging']}, "
                f"fleet {e['fleet']}: spread {e['spread']:.3f}); point --runs at one experiment")
    stats = samples.groupby(CELL, sort=False)[VALUES].agg(["mean", "std"])
    stats.columns = [f"{v}_{s}" for v, s in stats.columns]
    stats["seeds"] = samples.groupby(CELL, sort=False).size()
    return stats.reset_index(), warnings


def select(stats: pd.DataFrame, setting: Setting, **equal) -> pd.DataFrame:
    """The LA-5 cells of `setting` (the paper's agent, of its trained fleet and tasks), filtered by `equal`."""
    agent = stats.policy.isin(AGENTS)
    keep = (stats.la == LA) & (stats.fleet == setting.fleet) & (stats.tasks == setting.tasks)
    keep &= ~agent | ((stats.agent == PAPER) & (stats.train_fleet == setting.train_fleet)
                      & (stats.train_tasks == setting.train_tasks))
    for column, value in equal.items():
        keep &= stats[column] == value
    return stats[keep]


def _index(cells: pd.DataFrame) -> dict[tuple, dict]:
    return {tuple(r[k] for k in KEY): r for r in cells.to_dict("records")}


def _put(record: dict, label: str, cell: dict | None, value: str, policy: str) -> None:
    """Write one table cell: its mean, and for the agent its std and seed count."""
    record[label] = cell[f"{value}_mean"] if cell else math.nan
    if policy in AGENTS:
        record[f"{label} std"] = cell[f"{value}_std"] if cell else math.nan
        record[f"{label} seeds"] = cell["seeds"] if cell else math.nan


def _rank(value, order) -> tuple:
    return (order.index(value), "") if value in order else (len(order), str(value))


def _layouts(cells: pd.DataFrame) -> list[str]:
    present = set(cells.layout) or {DEFAULT_LAYOUT}
    return sorted(present, key=lambda name: _rank(name, (DEFAULT_LAYOUT,)))


# The order of rows: the paper's first, then the others by name; lists by number.
ORDERS = {"layout": (DEFAULT_LAYOUT,), "train_dataset": tuple(TEST_SETS), "test_set": TEST_SET_ORDER}


def _rows(cells: pd.DataFrame, columns: list[str], skeleton: list[tuple]) -> list[tuple]:
    """The paper's rows (`skeleton`) for each layout, plus any other row the cells have, in order."""
    columns = ["layout", *columns]
    keys = {(layout, *row) for layout in _layouts(cells) for row in skeleton}
    keys |= set(cells[columns].itertuples(index=False, name=None))

    def order(key: tuple) -> tuple:
        return tuple(_rank(v, ORDERS[c]) if c in ORDERS else (v,) for c, v in zip(columns, key))

    return sorted(keys, key=order)


def _label(policy: str, charging: bool) -> str:
    return f"{policy} ({'charging' if charging else 'no charging'})"


# Tables


def table1(stats: pd.DataFrame) -> pd.DataFrame:
    """Cost per training dataset x test set x list, charging then not, and run time per task last."""
    cells = select(stats, TABLE1)
    found = _index(cells)
    skeleton = [(d, t, i) for d, sets in TEST_SETS.items() for t in sets for i in LISTS]
    records = []
    for layout, train, test_set, i in _rows(cells, ["train_dataset", "test_set", "list"], skeleton):
        record = {"layout": layout, "training": train, "test set": test_set, "list": i}
        for charging in (True, False):
            for p in COLUMNS:
                _put(record, _label(p, charging), found.get((layout, charging, train, test_set, i, p)), "cost", p)
        records.append(record)
    for layout in _layouts(cells):
        record = {"layout": layout, "training": RUN_TIME, "test set": "", "list": None}
        for charging in (True, False):
            for p in COLUMNS:
                block = cells[(cells.layout == layout) & (cells.charging == charging) & (cells.policy == p)]
                record[_label(p, charging)] = block.s_per_task_mean.mean()
        records.append(record)
    return pd.DataFrame(records).astype({"list": "Int64"})


def table2(stats: pd.DataFrame) -> pd.DataFrame:
    """Cost components per similar gauss list with charging, one column per policy, then their means."""
    cells = select(stats, TABLE1, train_dataset="gauss", test_set="similar", charging=True)
    found = _index(cells)
    records = []
    for layout, i in _rows(cells, ["list"], [(i,) for i in LISTS]):
        for value, name in COMPONENTS.items():
            record = {"layout": layout, "list": i, "component": name}
            for p in COLUMNS:
                _put(record, p, found.get((layout, True, "gauss", "similar", i, p)), value, p)
            records.append(record)
    table = pd.DataFrame(records)
    means = table.groupby(["layout", "component"], sort=False)[list(COLUMNS)].mean().reset_index()
    return pd.concat([table, means.assign(list="mean")], ignore_index=True)[table.columns]


def scaling_table(stats: pd.DataFrame, setting: Setting) -> pd.DataFrame:
    """Tables 3-6: cost per similar gauss list with charging, one column per policy."""
    cells = select(stats, setting, train_dataset="gauss", test_set="similar", charging=True)
    found = _index(cells)
    records = []
    for layout, i in _rows(cells, ["list"], [(i,) for i in LISTS]):
        record = {"layout": layout, "list": i}
        for p in COLUMNS:
            _put(record, p, found.get((layout, True, "gauss", "similar", i, p)), "cost", p)
        records.append(record)
    return pd.DataFrame(records)


def headline(stats: pd.DataFrame) -> pd.DataFrame:
    """Per policy over Table 1's cells: the agent's % improvement on it, and its run time per task.

    Improvement over a baseline = (mean baseline cost - mean agent cost) / mean baseline cost x 100,
    both means over the Table 1 cells (dataset x test set x list x charging) where both have a
    result, the agent's cell being its mean over seeds. Positive: the agent is cheaper.
    """
    cells = select(stats, TABLE1)
    where = ["charging", "train_dataset", "test_set", "list"]
    records = []
    for layout in _layouts(cells):
        here = cells[cells.layout == layout]
        agent = here[here.policy == "ppo"].set_index(where).cost_mean
        for p in COLUMNS:
            mine = here[here.policy == p]
            record = {"layout": layout, "policy": p, "cells": len(mine), "agent cost": math.nan,
                      "policy cost": math.nan, "improvement %": math.nan,
                      "paper %": paper.HEADLINE_PCT.get(p, math.nan), "s/task": mine.s_per_task_mean.mean(),
                      "paper s/task": _paper_s_per_task(p)}
            if p != "ppo":
                both = pd.concat([agent, mine.set_index(where).cost_mean], axis=1, join="inner").dropna()
                record["cells"] = len(both)
                if len(both):
                    a, b = both.iloc[:, 0].mean(), both.iloc[:, 1].mean()
                    record.update({"agent cost": a, "policy cost": b, "improvement %": 100 * (b - a) / b})
            records.append(record)
    return pd.DataFrame(records)


def _paper_s_per_task(policy: str) -> float:
    values = [block[policy] for block in paper.TABLE1_S_PER_TASK.values() if policy in block]
    return sum(values) / len(values) if values else math.nan


def paper_improvement(baseline: str) -> float:
    """The headline's definition applied to the paper's own Table 1 (both charging blocks)."""
    at = {"bruteforce": (5, 9), "fifo": (6, 10)}[baseline]
    agent = [row[j] for row in paper.TABLE1 for j in (3, 7)]
    other = [row[j] for row in paper.TABLE1 for j in at]
    a, b = sum(agent) / len(agent), sum(other) / len(other)
    return 100 * (b - a) / b


def ablations(samples: pd.DataFrame, stats: pd.DataFrame) -> pd.DataFrame:
    """Per agent variant x SETTING x test set at LA 5: the agent's cost and its % improvement on each baseline.

    `ppo` / `ppo_sampled`: each seed's mean over the lists, then their mean and std over seeds.
    `vs <baseline> %`: the headline's definition, (mean baseline - mean agent) / mean baseline x 100
    over the lists both have, the greedy agent's list being its mean over seeds. Rows: the
    paper's agent first, then the variants by name, each in Table 1's order of settings.
    """
    row = ["agent", *SETTING, "test_set"]
    agent = samples[samples.policy.isin(AGENTS) & (samples.la == LA)]
    columns = ["variant", *SETTING, "test_set", "seeds", *[f"{p}{s}" for p in AGENTS for s in ("", " std")],
               "ppo_sampled seeds", *[f"vs {b} %" for b in VERSUS]]
    if not len(agent):
        return pd.DataFrame(columns=columns)
    per_seed = agent.groupby([*row, "policy", "sample"]).cost.mean()
    over = per_seed.groupby(level=[*row, "policy"]).agg(["mean", "std", "size"]).unstack("policy")
    over = over.reindex(columns=pd.MultiIndex.from_product([["mean", "std", "size"], AGENTS]))
    table = pd.DataFrame({"seeds": over["size", "ppo"], "ppo": over["mean", "ppo"], "ppo std": over["std", "ppo"],
                          "ppo_sampled": over["mean", "ppo_sampled"], "ppo_sampled std": over["std", "ppo_sampled"],
                          "ppo_sampled seeds": over["size", "ppo_sampled"]})
    greedy = stats[(stats.policy == "ppo") & (stats.la == LA)][[*row, "list", "cost_mean"]]
    where = ["layout", "charging", "fleet", "tasks", "train_dataset", "test_set", "list"]
    for b in VERSUS:
        base = stats[(stats.policy == b) & (stats.la == LA)].groupby(where).cost_mean.mean().rename("baseline")
        both = greedy.join(base, on=where, how="inner").dropna(subset=["cost_mean", "baseline"])
        means = both.groupby(row)[["cost_mean", "baseline"]].mean()
        table[f"vs {b} %"] = 100 * (means.baseline - means.cost_mean) / means.baseline
    records = table.reset_index().rename(columns={"agent": "variant"}).to_dict("records")

    def order(r: dict) -> tuple:
        return (_rank(r["layout"], ORDERS["layout"]), r["variant"] != PAPER, r["variant"],
                _rank(r["train_dataset"], ORDERS["train_dataset"]), not r["charging"], r["fleet"], r["tasks"],
                r["train_fleet"], r["train_tasks"], _rank(r["test_set"], ORDERS["test_set"]))

    return pd.DataFrame(sorted(records, key=order), columns=columns)


# Markdown


def _cost(mean: float, std: float = math.nan, seeds: float = math.nan) -> str:
    if pd.isna(mean):
        return ""
    return f"{mean:.2f} ± {std:.2f}" if seeds >= 2 and not pd.isna(std) else f"{mean:.2f}"


def _pct(value: float) -> str:
    return "" if pd.isna(value) else f"{value:.2f}"


def _seconds(value: float) -> str:
    return "" if pd.isna(value) else f"{value:.3g}"


def _formatted(table: pd.DataFrame, labels: list[str]) -> pd.DataFrame:
    """Cost tables as text: `mean ± std` for the agent, repeats of leading labels left blank."""
    values = [c for c in table.columns if c not in labels and not c.endswith((" std", " seeds"))]
    rows, previous = [], None
    for r in table.to_dict("records"):
        key = [r[c] for c in labels]
        shown = {"layout": r["layout"]}
        for j, c in enumerate(labels[1:], start=1):
            repeat = previous is not None and key[: j + 1] == previous[: j + 1] and j < len(labels) - 1
            shown[c] = "" if repeat or pd.isna(r[c]) else str(r[c])
        time_row = r.get("training") == RUN_TIME
        for c in values:
            shown[c] = _seconds(r[c]) if time_row else _cost(r[c], r.get(f"{c} std", math.nan),
                                                              r.get(f"{c} seeds", math.nan))
        rows.append(shown)
        previous = key
    return pd.DataFrame(rows, columns=["layout", *labels[1:], *values])


def _markdown(title: str, notes: list[str], text: pd.DataFrame, labels: int) -> str:
    """A title, notes, then one Markdown table per layout; the first `labels` columns left-aligned."""
    out = [f"# {title}", "", *notes, ""]
    for layout, part in text.groupby("layout", sort=False):
        part = part.drop(columns="layout")
        out += [f"## {layout}", "", "| " + " | ".join(part.columns) + " |",
                "|" + "|".join("---" if j < labels else "---:" for j in range(len(part.columns))) + "|"]
        out += ["| " + " | ".join(map(str, row)) + " |" for row in part.itertuples(index=False)]
        out.append("")
    return "\n".join(out)


def _headline_text(h: pd.DataFrame) -> pd.DataFrame:
    return pd.DataFrame({
        "layout": h.layout, "policy": h.policy, "cells": h.cells,
        "agent cost": h["agent cost"].map(_cost), "policy cost": h["policy cost"].map(_cost),
        "improvement %": h["improvement %"].map(_pct), "paper %": h["paper %"].map(_pct),
        "s/task": h["s/task"].map(_seconds), "paper s/task": h["paper s/task"].map(_seconds)})


# ablations.md's names of the SETTING columns and the test set.
ABLATION_LABELS = {"charging": "charging", "fleet": "fleet", "tasks": "tasks", "train_fleet": "trained fleet",
                   "train_tasks": "trained tasks", "train_dataset": "training", "test_set": "test set"}


def _ablations_text(table: pd.DataFrame) -> tuple[pd.DataFrame, list[str]]:
    """ablations.md's cells (only the setting columns that vary) and 'label value' for the ones that do not."""
    shown = [c for c in ABLATION_LABELS if table[c].nunique() > 1]
    same = [f"{ABLATION_LABELS[c]} {_setting(table[c].iloc[0])}" for c in ABLATION_LABELS
            if c not in shown and len(table)]
    records, previous = [], None
    for r in table.to_dict("records"):
        key = (r["layout"], r["variant"])
        record = {"layout": r["layout"], "variant": "" if key == previous else r["variant"].replace(",", ", "),
                  **{ABLATION_LABELS[c]: _setting(r[c]) for c in shown},
                  "seeds": "" if pd.isna(r["seeds"]) else int(r["seeds"]),
                  "ppo": _cost(r["ppo"], r["ppo std"], r["seeds"]),
                  "ppo_sampled": _cost(r["ppo_sampled"], r["ppo_sampled std"], r["ppo_sampled seeds"]),
                  **{f"vs {b} %": _pct(r[f"vs {b} %"]) for b in VERSUS}}
        records.append(record)
        previous = key
    columns = ["layout", "variant", *[ABLATION_LABELS[c] for c in shown], "seeds", *AGENTS,
               *[f"vs {b} %" for b in VERSUS]]
    return pd.DataFrame(records, columns=columns), same


def _setting(value) -> str:
    return ("on" if value else "off") if pd.api.types.is_bool(value) else str(value)


ABLATION_NOTE = ("Cost x 10^3, lower is better, LA 5, every test set. One row per agent variant (paper: the paper's "
                 "agent; else the training settings it changes) x setting x test set. ppo (greedy) and "
                 "ppo_sampled: each seed's mean over the lists, then mean ± std (ddof 1) over seeds. vs <baseline> "
                 "%: (mean baseline cost - mean ppo cost) / mean baseline cost x 100 over the lists both have "
                 "(ppo's list: its mean over seeds), positive when the agent is cheaper, as in the headline.")


AGENT_NOTE = ("Cost x 10^3, lower is better. ppo: the agent (greedy action), mean ± sample std "
              "(ddof 1) over training seeds, the mean alone for one seed; baselines are deterministic, one value. "
              "greedy_cost and bruteforce_aging are ours, not the paper's. Empty: no run.")


def _seed_note(table: pd.DataFrame) -> str:
    """How many seeds the agent cells average: one number, or the range when cells differ."""
    seeds = pd.concat([table[c] for c in table.columns if c.endswith(" seeds")]).dropna().astype(int)
    if not len(seeds):
        return "No agent cells."
    low, high = seeds.min(), seeds.max()
    return f"Seeds per agent cell: {low}." if low == high else f"Seeds per agent cell: {low}-{high}."


# Figure 3


def _panel_order(key: tuple) -> tuple:
    """Panels in Table 1's order: layout, training dataset, charging on before off."""
    layout, dataset, charging, fleet, tasks = key
    return _rank(layout, ORDERS["layout"]), _rank(dataset, ORDERS["train_dataset"]), not charging, fleet, tasks


def figure3(train: pd.DataFrame) -> bytes:
    """Training cost per episode, mean ± std over seeds, and validation cost, one panel per PANEL."""
    panels = sorted(train.groupby(PANEL), key=lambda panel: _panel_order(panel[0]))
    ncols = min(2, len(panels))
    nrows = math.ceil(len(panels) / ncols)
    fig = Figure(figsize=(6.5 * ncols, 4 * nrows), layout="constrained")
    axes = list(fig.subplots(nrows, ncols, squeeze=False).flat)
    for ax in axes[len(panels):]:
        ax.set_visible(False)
    for ax, (key, rows) in zip(axes, panels):
        layout, dataset, charging, fleet, tasks = key
        cost = rows.pivot_table(index="episode", columns="run", values="cost")
        mean, std = cost.mean(axis=1), cost.std(axis=1).fillna(0)
        ax.fill_between(mean.index, mean - std, mean + std, alpha=0.3, label="training, ± std")
        ax.plot(mean.index, mean, lw=1, label="training, mean")
        val = rows.dropna(subset=["validation_cost"]).pivot_table(index="episode", columns="run",
                                                                  values="validation_cost")
        if len(val):
            ax.errorbar(val.index, val.mean(axis=1), yerr=val.std(axis=1).fillna(0), fmt="o", ms=3,
                        capsize=2, color="black", label="validation, mean ± std")
        ax.set_title(f"{dataset}, charging {'on' if charging else 'off'}: {layout}, {fleet} robots, "
                     f"{tasks} tasks, {cost.shape[1]} seeds", fontsize=9)
        ax.set_xlabel("episode")
        ax.set_ylabel("cost (×10³)")
        ax.legend(fontsize=8)
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=120)
    return buffer.getvalue()


def figure3_ablations(train: pd.DataFrame) -> bytes:
    """Training cost per episode with charging, one line per agent variant (mean over seeds, a SMOOTH-episode
    rolling mean), one panel per trained setting that has an ablation."""
    key = ["layout", "train_dataset", "train_fleet", "train_tasks"]
    on = train[train.charging.astype(bool)]
    panels = sorted(((k, rows) for k, rows in on.groupby(key) if (rows.agent != PAPER).any()),
                    key=lambda panel: _panel_order((panel[0][0], panel[0][1], True, *panel[0][2:])))
    ncols = min(2, len(panels))
    nrows = math.ceil(len(panels) / ncols)
    fig = Figure(figsize=(6.5 * ncols, 4.5 * nrows), layout="constrained")
    axes = list(fig.subplots(nrows, ncols, squeeze=False).flat)
    for ax in axes[len(panels):]:
        ax.set_visible(False)
    for ax, ((layout, dataset, fleet, tasks), rows) in zip(axes, panels):
        for variant, runs in sorted(rows.groupby("agent"), key=lambda v: (v[0] != PAPER, v[0])):
            mean = runs.pivot_table(index="episode", columns="run", values="cost").mean(axis=1)
            ax.plot(mean.index, mean.rolling(SMOOTH, min_periods=1).mean(), lw=1.5 if variant == PAPER else 1,
                    color="black" if variant == PAPER else None,
                    label=f"{variant.replace(',', ', ')} ({runs.run.nunique()} seeds)")
        ax.set_title(f"{dataset}, charging on: {layout}, {fleet} robots, {tasks} tasks", fontsize=9)
        ax.set_xlabel("episode")
        ax.set_ylabel(f"cost (×10³), mean over seeds, {SMOOTH}-episode rolling mean", fontsize=8)
        ax.legend(fontsize=7)
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=120)
    return buffer.getvalue()


def curve_summary(train: pd.DataFrame) -> pd.DataFrame:
    """Per panel: seeds, episodes, mean cost of the first and last EDGE_EPISODES, last validation."""
    records = []
    for key, rows in sorted(train.groupby(PANEL), key=lambda panel: _panel_order(panel[0])):
        mean = rows.pivot_table(index="episode", columns="run", values="cost").mean(axis=1)
        val = rows.dropna(subset=["validation_cost"]).groupby("episode").validation_cost.mean()
        records.append({**dict(zip(PANEL, key)), "seeds": rows.run.nunique(), "episodes": len(mean),
                        "first": mean.iloc[:EDGE_EPISODES].mean(), "last": mean.iloc[-EDGE_EPISODES:].mean(),
                        "last validation": val.iloc[-1] if len(val) else math.nan})
    return pd.DataFrame(records)


# REPORT.md


def _md(frame: pd.DataFrame) -> list[str]:
    lines = ["| " + " | ".join(frame.columns) + " |", "|" + "|".join("---" for _ in frame.columns) + "|"]
    return lines + ["| " + " | ".join(map(str, row)) + " |" for row in frame.itertuples(index=False)]


def report(runs: Path, evals: pd.DataFrame, t1: pd.DataFrame, t2: pd.DataFrame, scaling: list[pd.DataFrame],
           head: pd.DataFrame, curves: pd.DataFrame, abl: pd.DataFrame, abl_figure: bool,
           warnings: list[str]) -> str:
    """REPORT.md: each of our tables and Figure 3 summarised next to the paper's numbers, then the ablations."""
    agents = evals[evals.policy.isin(AGENTS)]
    agent_seeds = sorted(set(agents[agents.agent == PAPER].seed))
    out = ["# Results next to the paper", "",
           f"Built by `python -m analysis.tables` from {evals.run.nunique()} eval.parquet files under "
           f"`{runs}` (the paper's agent's seeds: {', '.join(map(str, agent_seeds)) or 'none'}; "
           f"{agents[agents.agent != PAPER].agent.nunique()} ablation variants, in the ablations table only). "
           f"{AGENT_NOTE} LA {LA}. Tables: [1](table1.md), [2](table2.md), [3](table3.md), [4](table4.md), "
           f"[5](table5.md), [6](table6.md), [headline](headline.md), [ablations](ablations.md).", ""]
    if warnings:
        out += ["Warnings:", "", *[f"- {w.removeprefix('warning: ')}" for w in warnings], ""]

    out += ["## Headline", "",
            "Improvement of the agent over a baseline = (mean baseline cost - mean agent cost) / mean "
            "baseline cost x 100, both means over the Table 1 cells (training dataset x test set x list x "
            "charging) where both have a result; the agent's cell is its mean over seeds. s/task: mean "
            "over the policy's Table 1 cells (paper: mean of its charging and non-charging run times).", "",
            *_md(_headline_text(head)), "",
            f"The same definition on the paper's own Table 1 gives {paper_improvement('bruteforce'):.2f} % over "
            f"bruteforce and {paper_improvement('fifo'):.2f} % over fifo; its text says "
            f"{paper.HEADLINE_PCT['bruteforce']} % and {paper.HEADLINE_PCT['fifo']} %, which no plain average "
            "of its table reproduces.", ""]

    out += ["## Table 1", "",
            "Column means over the rows that both we and the paper have (ours: cell means; paper: its Table 1).",
            "", *_md(_table1_vs_paper(t1)), ""]

    out += ["## Table 2", "",
            "Means over the five similar gauss lists with charging (ours; the paper's Table 2 is an image "
            "in our copy of its text, which says bruteforce has a lower TRTO than the agent and a "
            "notably higher TTGT).", ""]
    means = t2[t2["list"] == "mean"]
    out += _md(pd.DataFrame({"layout": means.layout, "component": means.component,
                             **{p: means[p].map(_cost) for p in COLUMNS}}))
    out += [""] + _table2_claim(means) + [""]

    out += ["## Tables 3-6", "", "Means over the similar gauss lists with charging (empty: no run). The "
            "paper's numbers are in its text for Table 4 only.", ""]
    rows = []
    for (number, setting, _), table in zip(SCALING, scaling):
        for layout, part in table.groupby("layout", sort=False):
            rows.append({"table": f"[Table {number}](table{number}.md)", "setting": setting,
                         "layout": layout, **{p: _cost(part[p].mean()) for p in COLUMNS}})
    paper4 = {p: _cost(sum(r[j] for r in paper.TABLE4) / len(paper.TABLE4))
              for j, p in enumerate(("ppo", "bruteforce", "fifo"))}
    rows.append({"table": "paper Table 4", "setting": "15 robots, 505 tasks", "layout": "",
                 **{p: paper4.get(p, "") for p in COLUMNS}})
    out += _md(pd.DataFrame(rows)) + [""]

    out += ["## Figure 3", ""]
    if len(curves):
        out += ["![Figure 3: training cost per episode, mean ± std over seeds, and validation cost](figure3.png)",
                "", f"Training cost (x 10^3) averaged over seeds: the first and last {EDGE_EPISODES} episodes, "
                "and the last validation cost. The paper's Figure 3 shows the reward (minus the cost) of 300 "
                "episodes averaged over four seeds, rising and then steady.", ""]
        text = curves.assign(**{c: curves[c].map(_cost) for c in ("first", "last", "last validation")})
        out += _md(text) + [""]
    else:
        out += ["No train.csv beside any eval.parquet: no training curves.", ""]

    out += ["## Ablations", "", *_ablation_summary(abl)]
    if abl_figure:
        out += ["![Training cost per episode with charging, one line per agent variant](figure3_ablations.png)", ""]
    return "\n".join(out)


def _ablation_summary(abl: pd.DataFrame) -> list[str]:
    """The best ablation (highest mean % vs bruteforce over its rows) beside the paper's agent on the same rows."""
    ranked = abl[abl.variant != PAPER].groupby("variant")["vs bruteforce %"].mean().dropna()
    if not len(ranked):
        return ["No ablation with bruteforce cells to compare; every variant is in [ablations.md](ablations.md).", ""]
    best = ranked.idxmax()
    rows = abl[abl.variant == best]
    same = abl[abl.variant == PAPER].merge(rows[[*SETTING, "test_set"]], on=[*SETTING, "test_set"])
    text, constant = _ablations_text(pd.concat([same, rows], ignore_index=True))
    paper_pct = same["vs bruteforce %"].mean()
    paper_text = f"{paper_pct:.2f} %" if not pd.isna(paper_pct) else "no such rows"
    return [f"Every agent variant x setting x test set is in [ablations.md](ablations.md), whose notes define its "
            f"columns. Of {len(ranked)} ablation variants, the best by its mean % vs bruteforce over its rows is "
            f"`{best}` ({ranked[best]:.2f} %; the paper's agent on the same rows: {paper_text}). "
            f"Its rows, after the paper's agent's on the same settings ({', '.join(constant) or 'as shown'}):",
            "", *_md(text), ""]


def _table1_vs_paper(t1: pd.DataFrame) -> pd.DataFrame:
    """Per layout and Table 1 column of the paper: our mean and the paper's over the rows both have."""
    theirs = {row[:3]: row[3:] for row in paper.TABLE1}
    records = []
    for layout, part in t1[t1.training != RUN_TIME].groupby("layout", sort=False):
        for charging, offset in ((True, 0), (False, 4)):
            for p, j in (("ppo", 0), ("bruteforce", 2), ("fifo", 3)):
                column = _label(p, charging)
                both = [(v, theirs[(d, t, i)][offset + j]) for d, t, i, v in
                        zip(part["training"], part["test set"], part["list"], part[column])
                        if (d, t, i) in theirs and not pd.isna(v)]
                records.append({"layout": layout, "column": column, "rows": len(both),
                                "ours": _cost(sum(v for v, _ in both) / len(both)) if both else "",
                                "paper": _cost(sum(v for _, v in both) / len(both)) if both else ""})
        time = t1[(t1.training == RUN_TIME) & (t1.layout == layout)].iloc[0]
        for charging in (True, False):
            for p in ("ppo", "bruteforce", "fifo"):
                records.append({"layout": layout, "column": f"s/task {_label(p, charging)}", "rows": "",
                                "ours": _seconds(time[_label(p, charging)]),
                                "paper": _seconds(paper.TABLE1_S_PER_TASK[charging][p])})
    return pd.DataFrame(records)


def _table2_claim(means: pd.DataFrame) -> list[str]:
    """Our answer to the paper's Table 2 claim: bruteforce's TRTO below the agent's, its TTGT above."""
    lines = []
    for layout, part in means.groupby("layout", sort=False):
        by = part.set_index("component")
        trto, ttgt = by.loc["TRTO"], by.loc["TTGT"]
        if pd.isna(trto.ppo) or pd.isna(trto.bruteforce):
            lines.append(f"{layout}: no agent or bruteforce cells to compare.")
            continue
        lines.append(f"{layout}: bruteforce's TRTO is {'below' if trto.bruteforce < trto.ppo else 'above'} the "
                     f"agent's ({trto.bruteforce:.2f} vs {trto.ppo:.2f}) and its TTGT "
                     f"{'above' if ttgt.bruteforce > ttgt.ppo else 'below'} ({ttgt.bruteforce:.2f} vs {ttgt.ppo:.2f}).")
    return lines


# Output


def _write(path: Path, data: str | bytes) -> None:
    """Write through a temporary file beside `path`, so a killed run leaves no half file."""
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_bytes(data.encode() if isinstance(data, str) else data)
    os.replace(tmp, path)


def _csv(table: pd.DataFrame) -> str:
    return table.to_csv(index=False, float_format="%.6g")


def build(runs: Path, out: Path) -> tuple[pd.DataFrame, list[str]]:
    """Read `runs`, write every output under `out`; returns the headline and the warnings."""
    evals = load_evals(runs)
    train = load_training(evals)
    samples = seed_samples(evals)
    stats, warnings = cell_stats(samples)
    out.mkdir(parents=True, exist_ok=True)

    t1 = table1(stats)
    _write(out / "table1.csv", _csv(t1))
    _write(out / "table1.md", _markdown(
        "Table 1: cost on the test sets, LA 5, 10 robots, 505 tasks",
        [AGENT_NOTE, _seed_note(t1), f"Last row: {RUN_TIME}, the mean over the column's cells."],
        _formatted(t1, ["layout", "training", "test set", "list"]), 3))

    t2 = table2(stats)
    _write(out / "table2.csv", _csv(t2))
    _write(out / "table2.md", _markdown(
        "Table 2: cost components, gauss, charging, similar lists, LA 5, 10 robots, 505 tasks",
        [AGENT_NOTE, _seed_note(t2), "total is the episode cost (equation 1: TRTO + alpha TTGT + beta penalty); "
         "the mean rows average the lists above."],
        _formatted(t2, ["layout", "list", "component"]), 2))

    scaling = []
    for number, varied, setting in SCALING:
        table = scaling_table(stats, setting)
        scaling.append(table)
        _write(out / f"table{number}.csv", _csv(table))
        _write(out / f"table{number}.md", _markdown(
            f"Table {number}: {varied}, gauss, charging, similar lists, LA 5", [AGENT_NOTE, _seed_note(table)],
            _formatted(table, ["layout", "list"]), 1))

    head = headline(stats)
    _write(out / "headline.csv", _csv(head))
    _write(out / "headline.md", _markdown(
        "Headline: the agent's cost improvement over each baseline on Table 1",
        ["Improvement % = (mean baseline cost - mean agent cost) / mean baseline cost x 100 over the Table 1 "
         "cells where both have a result (agent cell: mean over seeds). s/task: mean over the policy's Table 1 "
         "cells. Paper: Section 5.4 and Table 1's last row."],
        _headline_text(head), 1))

    abl = ablations(samples, stats)
    _write(out / "ablations.csv", _csv(abl))
    text, constant = _ablations_text(abl)
    _write(out / "ablations.md", _markdown(
        "Ablations: each agent variant beside the paper's agent and the baselines",
        [ABLATION_NOTE, f"Every row: {', '.join(constant) or 'settings as shown'}."], text,
        text.columns.get_loc("seeds") - 1))

    paper_train = train[train.agent == PAPER]
    curves = curve_summary(paper_train)
    if len(paper_train):
        _write(out / "figure3.png", figure3(paper_train))
    else:
        (out / "figure3.png").unlink(missing_ok=True)
    abl_figure = bool(len(train)) and ((train.agent != PAPER) & train.charging.astype(bool)).any()
    if abl_figure:
        _write(out / "figure3_ablations.png", figure3_ablations(train))
    else:
        (out / "figure3_ablations.png").unlink(missing_ok=True)
    _write(out / "REPORT.md", report(runs, evals, t1, t2, scaling, head, curves, abl, abl_figure, warnings))
    return head, warnings


def main(argv: list[str] | None = None) -> int:
    parser = OneLineParser(prog="python -m analysis.tables", description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=Path, default=Path("runs"), help="folder searched for eval.parquet")
    parser.add_argument("--out", type=Path, default=Path("analysis/out"), help="folder the outputs go to")
    args = parser.parse_args(argv)
    try:
        head, warnings = build(args.runs, args.out)
    except BadInput as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except OSError as e:
        print(f"error: cannot access {e.filename}: {e.strerror}", file=sys.stderr)
        return 2
    for w in warnings:
        print(w, file=sys.stderr)
    for r in head[head.policy.isin(("bruteforce", "fifo"))].to_dict("records"):
        print(f"{r['layout']}: agent vs {r['policy']}: {r['improvement %']:.2f} % (paper {r['paper %']:.2f} %) "
              f"over {r['cells']} cells" if r["cells"] else f"{r['layout']}: agent vs {r['policy']}: no common cells")
    print(f"tables, figures and REPORT.md in {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
