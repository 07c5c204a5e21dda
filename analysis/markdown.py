"""The tables as Markdown: how a cost, a percentage and a run time are written, and the labels and notes.

The table files (tables.py) and REPORT.md (report.py) show the same numbers, so they format them
with the same functions from here.
"""

import math

import pandas as pd

from analysis.cells import AGENTS
from analysis.stats import ALPHA, CONFIDENCE, Comparison, can_decide, fields, min_p


# Labels and notes


# Table 1's last row: each column's mean run time per task.
RUN_TIME = "avg run time (s/task)"
# The note on every table that shows the paper's agent (and REPORT.md's first paragraph).
AGENT_NOTE = ("Cost x 10^3, lower is better. ppo: the agent (greedy action), mean ± sample std "
              "(ddof 1) over training seeds, the mean alone for one seed; a deterministic baseline has one value, "
              "random and rollout_la_only their mean over their seeds. "
              "greedy_cost and bruteforce_aging are ours, not the paper's. Empty: no run.")


# The note on every table with comparisons (and REPORT.md's).
STATS_NOTE = ("Unit: the task list; a seeded policy (an agent, a randomized rule) is averaged over its seeds within "
              "a list, and n counts the lists. A comparison reads `+3.10 % [+1.20, +5.00], p = 0.004, n = 15`: the "
              f"improvement, its {100 * CONFIDENCE:.0f} % t-interval over the lists (of the ratio's linearisation), "
              f"the two-sided Wilcoxon signed-rank p over the lists, and n. Better or worse needs p < {ALPHA} and an "
              "interval that excludes 0; anything else is written as a tie: `tie (-0.40 % [-1.90, +1.10], p = 0.410, "
              "n = 15)`; one list gives no interval and a tie. See analysis/stats.py for why.")


def few_lists_note(counts) -> list[str]:
    """A note when some comparison rests on so few lists (`counts`) that its p cannot fall below ALPHA."""
    few = sorted({int(n) for n in counts if not pd.isna(n) and n > 0 and not can_decide(int(n))})
    if not few:
        return []
    n = few[-1]
    return [f"With n = {n} lists{' or fewer' if len(few) > 1 else ''} the smallest two-sided Wilcoxon p is 2 / 2^{n} "
            f"= {min_p(n):.4f}, above {ALPHA}: those comparisons are ties whatever their size, because {n} lists "
            "cannot show a difference, not because the costs are equal."]


def lists_counts(table: pd.DataFrame) -> list:
    """Every comparison's n in `table` (its `<prefix> lists` columns)."""
    return [n for prefix in _prefixes(table) for n in table[f"{prefix} lists"]]


def policy_label(policy: str, charging: bool) -> str:
    """Table 1's column name for `policy` with or without charging."""
    return f"{policy} ({'charging' if charging else 'no charging'})"


def seed_note(table: pd.DataFrame) -> str:
    """How many seeds the agent cells average: one number, or the range when cells differ."""
    seeds = pd.concat([table[c] for c in table.columns if c.endswith(" seeds")]).dropna().astype(int)
    if not len(seeds):
        return "No agent cells."
    low, high = seeds.min(), seeds.max()
    return f"Seeds per agent cell: {low}." if low == high else f"Seeds per agent cell: {low}-{high}."


# Values


def cost_text(mean: float, std: float = math.nan, seeds: float = math.nan) -> str:
    """A cost: `mean ± std` for two seeds or more, the mean alone otherwise, empty without a value."""
    if pd.isna(mean):
        return ""
    return f"{mean:.2f} ± {std:.2f}" if seeds >= 2 and not pd.isna(std) else f"{mean:.2f}"


def pct_text(value: float) -> str:
    """A percentage, two decimals."""
    return "" if pd.isna(value) else f"{value:.2f}"


def comparison_text(record: dict, prefix: str) -> str:
    """The comparison in `record`'s columns `<prefix> %`, `<prefix> low`, ... (`analysis.stats.fields`) as
    STATS_NOTE shows it; empty without one."""
    value, low, high, p = (record[f"{prefix} {k}"] for k in ("%", "low", "high", "p"))
    if pd.isna(value):
        return ""
    interval = f" [{low:+.2f}, {high:+.2f}]" if not pd.isna(low) else ""
    lists = int(record[f"{prefix} lists"])
    text = f"{value:+.2f} %{interval}, {'p < 0.001' if p < 0.001 else f'p = {p:.3f}'}, n = {lists}"
    return f"tie ({text})" if record[f"{prefix} verdict"] == "tie" else text


def one_comparison_text(c: Comparison | None) -> str:
    """A comparison outside a table, as comparison_text writes it."""
    return comparison_text(fields("", c), "")


def seconds_text(value: float) -> str:
    """A run time, three significant digits."""
    return "" if pd.isna(value) else f"{value:.3g}"


# Tables


def cost_table_text(table: pd.DataFrame, labels: list[str]) -> pd.DataFrame:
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
            shown[c] = seconds_text(r[c]) if time_row else cost_text(r[c], r.get(f"{c} std", math.nan),
                                                                     r.get(f"{c} seeds", math.nan))
        rows.append(shown)
        previous = key
    return pd.DataFrame(rows, columns=["layout", *labels[1:], *values])


def headline_text(h: pd.DataFrame) -> pd.DataFrame:
    """The headline as text, for headline.md and REPORT.md."""
    records = h.to_dict("records")
    return pd.DataFrame({
        "layout": h.layout, "policy": h.policy, "lists": h.lists,
        "agent cost": h["agent cost"].map(cost_text), "policy cost": h["policy cost"].map(cost_text),
        "improvement": [comparison_text(r, "improvement") for r in records], "paper %": h["paper %"].map(pct_text),
        "s/task": h["s/task"].map(seconds_text), "paper s/task": h["paper s/task"].map(seconds_text)})


# ablations.md's and baselines.md's names of the setting columns and the test set.
SETTING_LABELS = {"la": "LA", "charging": "charging", "fleet": "fleet", "tasks": "tasks",
                  "train_fleet": "trained fleet", "train_tasks": "trained tasks", "train_dataset": "training",
                  "test_set": "test set"}


def _varying(table: pd.DataFrame) -> tuple[list[str], list[str]]:
    """The SETTING_LABELS columns of `table` whose value varies, and 'label value' for those that do not."""
    present = [c for c in SETTING_LABELS if c in table.columns]
    shown = [c for c in present if table[c].nunique() > 1]
    same = [f"{SETTING_LABELS[c]} {_setting(table[c].iloc[0])}" for c in present if c not in shown and len(table)]
    return shown, same


def _prefixes(table: pd.DataFrame) -> list[str]:
    """The prefixes of the comparisons in `table`'s columns (`<prefix> %` beside `<prefix> verdict`)."""
    return [c.removesuffix(" %") for c in table.columns if f"{c.removesuffix(' %')} verdict" in table.columns]


def ablations_text(table: pd.DataFrame) -> tuple[pd.DataFrame, list[str]]:
    """ablations.md's cells (only the setting columns that vary) and 'label value' for the ones that do not."""
    shown, same = _varying(table)
    versus = _prefixes(table)
    records, previous = [], None
    for r in table.to_dict("records"):
        key = (r["layout"], r["variant"])
        record = {"layout": r["layout"], "variant": "" if key == previous else r["variant"].replace(",", ", "),
                  **{SETTING_LABELS[c]: _setting(r[c]) for c in shown},
                  "seeds": "" if pd.isna(r["seeds"]) else int(r["seeds"]),
                  "ppo": cost_text(r["ppo"], r["ppo std"], r["seeds"]),
                  "ppo_sampled": cost_text(r["ppo_sampled"], r["ppo_sampled std"], r["ppo_sampled seeds"]),
                  **{v: comparison_text(r, v) for v in versus}}
        records.append(record)
        previous = key
    columns = ["layout", "variant", *[SETTING_LABELS[c] for c in shown], "seeds", *AGENTS, *versus]
    return pd.DataFrame(records, columns=columns), same


def baselines_text(table: pd.DataFrame) -> tuple[pd.DataFrame, list[str]]:
    """baselines.md's cells (only the setting columns that vary) and 'label value' for the ones that do not."""
    shown, same = _varying(table)
    versus = _prefixes(table)
    records = [{"layout": r["layout"], **{SETTING_LABELS[c]: _setting(r[c]) for c in shown}, "lists": r["lists"],
                **{v: comparison_text(r, v) for v in versus}} for r in table.to_dict("records")]
    columns = ["layout", *[SETTING_LABELS[c] for c in shown], "lists", *versus]
    return pd.DataFrame(records, columns=columns), same


def _setting(value) -> str:
    return ("on" if value else "off") if pd.api.types.is_bool(value) else str(value)


def per_layout_markdown(title: str, notes: list[str], text: pd.DataFrame, labels: int) -> str:
    """A title, notes, then one Markdown table per layout; the first `labels` columns left-aligned."""
    out = [f"# {title}", "", *notes, ""]
    for layout, part in text.groupby("layout", sort=False):
        part = part.drop(columns="layout")
        out += [f"## {layout}", "", "| " + " | ".join(part.columns) + " |",
                "|" + "|".join("---" if j < labels else "---:" for j in range(len(part.columns))) + "|"]
        out += ["| " + " | ".join(map(str, row)) + " |" for row in part.itertuples(index=False)]
        out.append("")
    return "\n".join(out)


def markdown_lines(frame: pd.DataFrame) -> list[str]:
    """`frame` as a plain Markdown table, one line per row (REPORT.md's tables)."""
    lines = ["| " + " | ".join(frame.columns) + " |", "|" + "|".join("---" for _ in frame.columns) + "|"]
    return lines + ["| " + " | ".join(map(str, row)) + " |" for row in frame.itertuples(index=False)]
