"""warehouse.md: the task allocators at warehouse scale, each against bruteforce_aging, with the operator's figures.

The warehouse experiment runs the rules, the rollout planner and PairNet on the Moving AI
warehouse map at 100 and 400 robots. Its rows are recognised by their layout, `movingai`: the one
layout read from a Moving AI map, and one the paper's experiments (open64, sorting64, at 10-20
robots) never use. A fleet threshold would not do: a small movingai probe is still the
warehouse's floor, and an open64 run at many robots is not. eval.parquet does not name the map,
so a run on another Moving AI map would be listed too: point --runs at one experiment.

beyond.md pools a fleet's PairNet rows whatever fleet they were trained at; here the two questions
are kept apart, so PairNet has two columns: `pairnet (transferred)`, trained at another fleet
(10 robots on open64) and run unchanged (its rows' train_fleet != fleet), and `pairnet (trained
here)`, trained at the fleet it is run on (train_fleet == fleet). Either is PairNet's greedy action
(`pairnet`, as beyond.md); one column of one row must hold one trained agent (one `agent` label,
trained fleet and task count), since a mean over two different agents describes neither.

A row is one layout, fleet, LA, task count, charging setting and test set (training dataset and
test set, which fix the lists' source). Within a row each physical list (`analysis.cells.PHYSICAL`)
appears once, so no pooling is needed; `check_physical` still refuses a rule whose copies of one
list differ. A cell's cost is beyond.md's: the mean over the lists of the policy's mean over its
seeds on the list, ± the std over seeds of each seed's mean over the lists (a seed is what
`analysis.cells.seed_samples` makes one: an agent's training seed, a randomized rule's seed; the
planner's seeds, if several, are averaged within a list like a deterministic rule's copies). Its
comparison with bruteforce_aging is over the lists both have, positive when the policy is cheaper
(`analysis.stats`). The run time is the other tables' s/task (the episode's wall time over its
tasks, simulation included) in ms; every task is one decision, so it bounds the time per decision
from above. The operator's figures, read from the runs' files because `load_evals` keeps only the
tables' values, are means over the lists too: throughput (tasks / makespan, per step), the mean
and 95th-percentile latency of a task (steps) and utilization; empty where a file lacks them.
"""

import math
from pathlib import Path

import pandas as pd

from analysis.cells import (CELL, EARLIER_STREAM, ORDERS, PHYSICAL, RANDOMIZED, REFERENCE, SEEDED, VALUES, BadInput,
                            check_physical, comparison, paired_units, rank)
from analysis.markdown import comparison_text, cost_text, seconds_text
from analysis.stats import fields

LAYOUT = "movingai"
ROW = ["layout", "fleet", "la", "tasks", "charging", "train_dataset", "test_set"]
# The columns, in order: the rules present, the planner, then PairNet run unchanged and trained here.
RULES = ("fifo", REFERENCE, "bruteforce", "greedy_cost", "lifo")
TRANSFERRED, HERE = "pairnet (transferred)", "pairnet (trained here)"
POLICIES = (*RULES, "rollout", TRANSFERRED, HERE)
LEARNED = (TRANSFERRED, HERE)
# What the table reads of each policy beyond its cost, and what the operator's figures are made from.
FIGURES = {"ms/task": "ms/task", "throughput": "tasks/step", "latency_mean": "latency mean",
           "latency_p95": "latency p95", "utilization": "utilization"}
READ = ("makespan", "latency_mean", "latency_p95", "utilization")
# The targets: the learned allocator this far below the reference at these fleets, this fast at the last.
TARGET_PCT = 5.0
TARGET_FLEETS = (100, 400)
TARGET_MS = 2.0


def warehouse_rows(evals: pd.DataFrame) -> pd.DataFrame:
    """`load_evals`' rows of the warehouse experiment (layout LAYOUT) with READ's columns from their runs' files.

    A run's rows in `evals` are its file's rows of the stream read, in the file's order, so the file's
    rows of that stream and layout line up with them one for one.
    """
    rows = evals[evals.layout == LAYOUT]
    parts = []
    for run, mine in rows.groupby("run", sort=False):
        path = Path(run) / "eval.parquet"
        try:
            d = pd.read_parquet(path)
        except (OSError, ValueError) as e:
            raise BadInput(f"cannot read {path}: {str(e).strip().splitlines()[0]}") from None
        stream = d["stream"] if "stream" in d.columns else EARLIER_STREAM
        extra = d[(stream == mine.stream.iloc[0]) & (d.layout == LAYOUT)].reindex(columns=list(READ))
        if len(extra) != len(mine):
            raise BadInput(f"{path} changed while the tables were read: build them again")
        parts.append(extra.set_axis(mine.index).astype(float))
    if not parts:
        return rows.assign(**{c: math.nan for c in READ})
    return rows.join(pd.concat(parts))


def _samples(rows: pd.DataFrame) -> pd.DataFrame:
    """Per cell and sample (`analysis.cells.seed_samples`' definition): the mean cost, s/task and operator's figures."""
    span = rows.makespan.where(rows.makespan > 0)
    rows = rows.assign(sample=rows.seed.where(rows.policy.isin(SEEDED + RANDOMIZED), -1),
                       throughput=rows.tasks / span, **{"ms/task": 1e3 * rows.s_per_task})
    values = [*VALUES, *FIGURES]
    return rows.groupby(CELL + ["sample"], sort=False, dropna=False)[values].mean().reset_index()


def _column(here: pd.DataFrame, policy: str) -> pd.DataFrame:
    """The samples of one column of a row; BadInput if a PairNet column holds more than one trained agent."""
    if policy not in LEARNED:
        return here[here.policy == policy]
    pairnet = here[here.policy == "pairnet"]
    mine = pairnet[(pairnet.train_fleet == pairnet.fleet) == (policy == HERE)]
    agents = mine[["agent", "train_fleet", "train_tasks"]].drop_duplicates()
    if len(agents) > 1:
        r = mine.iloc[0]
        raise BadInput(f"{policy} at {r['fleet']} robots on {r['train_dataset']}/{r['test_set']} mixes "
                       f"{len(agents)} trained agents (agent, trained fleet, tasks: "
                       f"{'; '.join(', '.join(map(str, a)) for a in agents.itertuples(index=False))}); "
                       "point --runs at one experiment")
    return mine


def _cell(rows: pd.DataFrame) -> dict:
    """A column's cost (mean over lists, std over seeds, seed count) and its FIGURES, each a mean over lists."""
    if not len(rows):
        return {"": math.nan, " std": math.nan, " seeds": 0, **{f" {f}": math.nan for f in FIGURES}}
    per_list = rows.groupby(PHYSICAL)[["cost", *FIGURES]].mean()
    per_seed = rows[rows["sample"] >= 0].groupby("sample").cost.mean()
    return {"": per_list.cost.mean(), " std": per_seed.std() if len(per_seed) > 1 else math.nan,
            " seeds": len(per_seed), **{f" {f}": per_list[f].mean() for f in FIGURES}}


def warehouse_table(evals: pd.DataFrame) -> pd.DataFrame:
    """One record per ROW of the warehouse experiment: each of POLICIES' cell (`<policy>`, `<policy> std`,
    `<policy> seeds`, `<policy> <figure>`) and its comparison with REFERENCE (`<policy> vs ref ...`), the lists of
    the row and the trained fleet of the transferred PairNet. Empty (no record) without such rows."""
    samples = _samples(warehouse_rows(evals))
    check_physical(samples)
    records = []
    for key, here in samples.groupby(ROW):
        ref = here[here.policy == REFERENCE]
        record = {**dict(zip(ROW, key)), "lists": len(here.groupby(PHYSICAL))}
        for policy in POLICIES:
            mine = _column(here, policy)
            record.update({f"{policy}{k}": v for k, v in _cell(mine).items()})
            if policy == TRANSFERRED:
                record[f"{TRANSFERRED} from"] = mine.train_fleet.iloc[0] if len(mine) else math.nan
            if policy != REFERENCE:
                record.update(fields(f"{policy} vs ref", comparison(paired_units(mine, ref, PHYSICAL))))
        records.append(record)

    def order(r: dict) -> tuple:
        return (r["layout"], r["fleet"], r["la"], r["tasks"], not r["charging"],
                rank(r["train_dataset"], ORDERS["train_dataset"]), rank(r["test_set"], ORDERS["test_set"]))

    columns = [*ROW, "lists", f"{TRANSFERRED} from",
               *[c for p in POLICIES for c in (p, f"{p} std", f"{p} seeds", *[f"{p} {f}" for f in FIGURES],
                                                *(fields(f"{p} vs ref", None) if p != REFERENCE else ()))]]
    return pd.DataFrame(sorted(records, key=order), columns=columns)


def _label(record: dict, policy: str) -> str:
    """A column's name in the Markdown: the transferred PairNet says which fleet it was trained at."""
    if policy == TRANSFERRED and not pd.isna(record[f"{TRANSFERRED} from"]):
        return f"pairnet (trained at {int(record[f'{TRANSFERRED} from'])})"
    return policy


def warehouse_text(table: pd.DataFrame) -> pd.DataFrame:
    """warehouse.md's cells, one line per row and policy present: its cost, comparison, ms/task and operator's
    figures; a row's settings written on its first line only."""
    lines = []
    for r in table.to_dict("records"):
        setting = {"layout": r["layout"], "fleet": r["fleet"], "LA": r["la"], "tasks": r["tasks"],
                   "charging": "on" if r["charging"] else "off",
                   "test set": f"{r['train_dataset']}/{r['test_set']}", "lists": r["lists"]}
        for policy in (p for p in POLICIES if not pd.isna(r[p])):
            line = {**setting, "policy": _label(r, policy), "seeds": r[f"{policy} seeds"] or "",
                    "cost": cost_text(r[policy], r[f"{policy} std"], r[f"{policy} seeds"]),
                    f"vs {REFERENCE}": "" if policy == REFERENCE else comparison_text(r, f"{policy} vs ref"),
                    **{label: _figure_text(r[f"{policy} {f}"], f) for f, label in FIGURES.items()}}
            lines.append(line)
            setting = {"layout": r["layout"], **{k: "" for k in setting if k != "layout"}}
    columns = ["layout", "fleet", "LA", "tasks", "charging", "test set", "lists", "policy", "seeds", "cost",
               f"vs {REFERENCE}", *FIGURES.values()]
    return pd.DataFrame(lines, columns=columns)


def targets_text(table: pd.DataFrame) -> list[str]:
    """The targets, met or missed, with the figure: each learned column >= TARGET_PCT % below REFERENCE at every
    row of TARGET_FLEETS (met only if the comparison also says better), and <= TARGET_MS ms/task at the last."""
    lines = []
    for fleet in TARGET_FLEETS:
        rows = table[table.fleet == fleet].to_dict("records")
        found = [(r, p) for r in rows for p in LEARNED if not pd.isna(r[f"{p} vs ref %"])]
        if not found:
            lines.append(f"- Target, {TARGET_PCT:g} % below {REFERENCE} at {fleet} robots: no learned allocator "
                         f"beside {REFERENCE} at {fleet} robots.")
        for r, p in found:
            met = r[f"{p} vs ref %"] >= TARGET_PCT and r[f"{p} vs ref verdict"] == "better"
            lines.append(f"- Target, {TARGET_PCT:g} % below {REFERENCE} at {fleet} robots, {_where(r)}, "
                         f"{_label(r, p)}: {'met' if met else 'missed'} ({comparison_text(r, f'{p} vs ref')}).")
    fleet = TARGET_FLEETS[-1]
    found = [(r, p) for r in table[table.fleet == fleet].to_dict("records") for p in LEARNED
             if not pd.isna(r[f"{p} ms/task"])]
    if not found:
        lines.append(f"- Target, <= {TARGET_MS:g} ms per decision at {fleet} robots: no learned allocator run there.")
    for r, p in found:
        ms = r[f"{p} ms/task"]
        lines.append(f"- Target, <= {TARGET_MS:g} ms per decision at {fleet} robots, {_where(r)}, {_label(r, p)}: "
                     f"{'met' if ms <= TARGET_MS else 'missed'} ({seconds_text(ms)} ms/task).")
    return lines


def _figure_text(value: float, figure: str) -> str:
    """A latency in steps to one decimal, any other figure to three significant digits; empty without a value."""
    if pd.isna(value):
        return ""
    return f"{value:.1f}" if figure.startswith("latency") else seconds_text(value)


def _where(r: dict) -> str:
    return (f"LA {r['la']}, {r['tasks']} tasks, charging {'on' if r['charging'] else 'off'}, "
            f"{r['train_dataset']}/{r['test_set']}")


WAREHOUSE_NOTE = (
    "The allocators on the Moving AI warehouse map (layout movingai), each against "
    f"{REFERENCE}. Cost x 10^3, lower is better: the mean over the lists of the policy's mean over its "
    "seeds on a list, ± the std over seeds of each seed's mean over the lists (seeds: how many). "
    "pairnet (trained at N): PairNet (greedy action) trained at N robots and run here unchanged; "
    "pairnet (trained here): PairNet trained at this fleet; rollout: the planner seeing the arrived tasks. "
    f"vs {REFERENCE}: the improvement on it, positive when the policy is cheaper, over the lists both have. "
    "ms/task: the episode's wall time over its tasks (simulation included; one decision a task), mean over the "
    "lists; tasks/step: tasks / makespan; latency (steps from a task's arrival to its delivery) mean and 95th "
    "percentile, and utilization: means over the lists. A policy without a run has no line.")
