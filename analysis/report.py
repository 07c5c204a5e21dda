"""REPORT.md: each of our tables and Figure 3 summarised next to the paper's published numbers.

It takes the tables tables.py built and sets them beside `analysis.paper`, in the same text
`analysis.markdown` gives the table files.
"""

from pathlib import Path

import pandas as pd

from analysis import paper
from analysis.cells import AGENTS, COLUMNS, LA, PAPER, SCALING, SETTING
from analysis.figures import EDGE_EPISODES
from analysis.markdown import (AGENT_NOTE, RUN_TIME, ablations_text, cost_text, headline_text, markdown_lines,
                               policy_label, seconds_text)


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
            *markdown_lines(headline_text(head)), "",
            f"The same definition on the paper's own Table 1 gives {paper_improvement('bruteforce'):.2f} % over "
            f"bruteforce and {paper_improvement('fifo'):.2f} % over fifo; its text says "
            f"{paper.HEADLINE_PCT['bruteforce']} % and {paper.HEADLINE_PCT['fifo']} %, which no plain average "
            "of its table reproduces.", ""]

    out += ["## Table 1", "",
            "Column means over the rows that both we and the paper have (ours: cell means; paper: its Table 1).",
            "", *markdown_lines(_table1_vs_paper(t1)), ""]

    out += ["## Table 2", "",
            "Means over the five similar gauss lists with charging (ours; the paper's Table 2 is an image "
            "in our copy of its text, which says bruteforce has a lower TRTO than the agent and a "
            "notably higher TTGT).", ""]
    means = t2[t2["list"] == "mean"]
    out += markdown_lines(pd.DataFrame({"layout": means.layout, "component": means.component,
                                        **{p: means[p].map(cost_text) for p in COLUMNS}}))
    out += [""] + _table2_claim(means) + [""]

    out += ["## Tables 3-6", "", "Means over the similar gauss lists with charging (empty: no run). The "
            "paper's numbers are in its text for Table 4 only.", ""]
    rows = []
    for (number, setting, _), table in zip(SCALING, scaling):
        for layout, part in table.groupby("layout", sort=False):
            rows.append({"table": f"[Table {number}](table{number}.md)", "setting": setting,
                         "layout": layout, **{p: cost_text(part[p].mean()) for p in COLUMNS}})
    paper4 = {p: cost_text(sum(r[j] for r in paper.TABLE4) / len(paper.TABLE4))
              for j, p in enumerate(("ppo", "bruteforce", "fifo"))}
    rows.append({"table": "paper Table 4", "setting": "15 robots, 505 tasks", "layout": "",
                 **{p: paper4.get(p, "") for p in COLUMNS}})
    out += markdown_lines(pd.DataFrame(rows)) + [""]

    out += ["## Figure 3", ""]
    if len(curves):
        out += ["![Figure 3: training cost per episode, mean ± std over seeds, and validation cost](figure3.png)",
                "", f"Training cost (x 10^3) averaged over seeds: the first and last {EDGE_EPISODES} episodes, "
                "and the last validation cost. The paper's Figure 3 shows the reward (minus the cost) of 300 "
                "episodes averaged over four seeds, rising and then steady.", ""]
        text = curves.assign(**{c: curves[c].map(cost_text) for c in ("first", "last", "last validation")})
        out += markdown_lines(text) + [""]
    else:
        out += ["No train.csv beside any eval.parquet: no training curves.", ""]

    out += ["## Ablations", "", *_ablation_summary(abl)]
    if abl_figure:
        out += ["![Training cost per episode with charging, one line per agent variant](figure3_ablations.png)", ""]
    return "\n".join(out)


def paper_improvement(baseline: str) -> float:
    """The headline's definition applied to the paper's own Table 1 (both charging blocks)."""
    at = {"bruteforce": (5, 9), "fifo": (6, 10)}[baseline]
    agent = [row[j] for row in paper.TABLE1 for j in (3, 7)]
    other = [row[j] for row in paper.TABLE1 for j in at]
    a, b = sum(agent) / len(agent), sum(other) / len(other)
    return 100 * (b - a) / b


def _ablation_summary(abl: pd.DataFrame) -> list[str]:
    """The best ablation (highest mean % vs bruteforce over its rows) beside the paper's agent on the same rows."""
    ranked = abl[abl.variant != PAPER].groupby("variant")["vs bruteforce %"].mean().dropna()
    if not len(ranked):
        return ["No ablation with bruteforce cells to compare; every variant is in [ablations.md](ablations.md).", ""]
    best = ranked.idxmax()
    rows = abl[abl.variant == best]
    same = abl[abl.variant == PAPER].merge(rows[[*SETTING, "test_set"]], on=[*SETTING, "test_set"])
    text, constant = ablations_text(pd.concat([same, rows], ignore_index=True))
    paper_pct = same["vs bruteforce %"].mean()
    paper_text = f"{paper_pct:.2f} %" if not pd.isna(paper_pct) else "no such rows"
    return [f"Every agent variant x setting x test set is in [ablations.md](ablations.md), whose notes define its "
            f"columns. Of {len(ranked)} ablation variants, the best by its mean % vs bruteforce over its rows is "
            f"`{best}` ({ranked[best]:.2f} %; the paper's agent on the same rows: {paper_text}). "
            f"Its rows, after the paper's agent's on the same settings ({', '.join(constant) or 'as shown'}):",
            "", *markdown_lines(text), ""]


def _table1_vs_paper(t1: pd.DataFrame) -> pd.DataFrame:
    """Per layout and Table 1 column of the paper: our mean and the paper's over the rows both have."""
    theirs = {row[:3]: row[3:] for row in paper.TABLE1}
    records = []
    for layout, part in t1[t1.training != RUN_TIME].groupby("layout", sort=False):
        for charging, offset in ((True, 0), (False, 4)):
            for p, j in (("ppo", 0), ("bruteforce", 2), ("fifo", 3)):
                column = policy_label(p, charging)
                both = [(v, theirs[(d, t, i)][offset + j]) for d, t, i, v in
                        zip(part["training"], part["test set"], part["list"], part[column])
                        if (d, t, i) in theirs and not pd.isna(v)]
                records.append({"layout": layout, "column": column, "rows": len(both),
                                "ours": cost_text(sum(v for v, _ in both) / len(both)) if both else "",
                                "paper": cost_text(sum(v for _, v in both) / len(both)) if both else ""})
        time = t1[(t1.training == RUN_TIME) & (t1.layout == layout)].iloc[0]
        for charging in (True, False):
            for p in ("ppo", "bruteforce", "fifo"):
                records.append({"layout": layout, "column": f"s/task {policy_label(p, charging)}", "rows": "",
                                "ours": seconds_text(time[policy_label(p, charging)]),
                                "paper": seconds_text(paper.TABLE1_S_PER_TASK[charging][p])})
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


