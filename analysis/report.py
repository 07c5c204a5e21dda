"""REPORT.md: each of our tables and Figure 3 summarised next to the paper's published numbers.

It takes the tables tables.py built and sets them beside `analysis.paper`, in the same text
`analysis.markdown` gives the table files.
"""

from pathlib import Path

import pandas as pd

from analysis import paper
from analysis.cells import (AGENTS, LA, PAPER, REFERENCE, SCALING, SETTING, TABLE1, comparison, paired_units,
                            select, table_policies)
from analysis.figures import EDGE_EPISODES
from analysis.markdown import (AGENT_NOTE, RUN_TIME, STATS_NOTE, ablations_text, baselines_text, comparison_text,
                               cost_text, headline_text, markdown_lines, one_comparison_text, policy_label,
                               seconds_text)
from analysis.stats import Comparison, compare


def _stream_text(stream: str) -> str:
    """The test stream REPORT.md names: the sealed one is the test set; the development set had choices made on it."""
    return {"sealed": "sealed test stream, on which no choice was made",
            "development": "development set, stream 7357, on which choices were made: not a test result"}.get(
        stream, f"test stream {stream}")


def report(runs: Path, evals: pd.DataFrame, samples: pd.DataFrame, t1: pd.DataFrame, t2: pd.DataFrame,
           scaling: list[pd.DataFrame], head: pd.DataFrame, curves: pd.DataFrame, abl: pd.DataFrame,
           summary: pd.DataFrame, rules: pd.DataFrame, abl_figure: bool, warnings: list[str]) -> str:
    """REPORT.md: each of our tables and Figure 3 summarised next to the paper's numbers, then the ablations
    (`summary`: tables.ablation_summary) and the baselines against REFERENCE (`rules`: tables.baseline_table)."""
    policies = table_policies(evals)
    agents = evals[evals.policy.isin(AGENTS)]
    agent_seeds = sorted(set(agents[agents.agent == PAPER].seed))
    out = ["# Results next to the paper", "",
           f"Built by `python -m analysis.tables` from {evals.run.nunique()} eval.parquet files under "
           f"`{runs}` (the paper's agent's seeds: {', '.join(map(str, agent_seeds)) or 'none'}; "
           f"{agents[agents.agent != PAPER].agent.nunique()} ablation variants, in the ablations table only). "
           f"Test lists: the {_stream_text(evals.stream.iloc[0])}. "
           f"{AGENT_NOTE} LA {LA}. Tables: [1](table1.md), [2](table2.md), [3](table3.md), [4](table4.md), "
           f"[5](table5.md), [6](table6.md), [headline](headline.md), [ablations](ablations.md), "
           f"[baselines](baselines.md).", "", STATS_NOTE, ""]
    if warnings:
        out += ["Warnings:", "", *[f"- {w.removeprefix('warning: ')}" for w in warnings], ""]

    out += ["## Headline", "",
            "Improvement of the agent over a baseline = (mean baseline cost - mean agent cost) / mean "
            "baseline cost x 100, both means over the Table 1 cells (training dataset x test set x list x "
            "charging) where both have a result; the agent's cell is its mean over seeds. s/task: mean "
            "over the policy's Table 1 cells (paper: mean of its charging and non-charging run times).", "",
            *markdown_lines(headline_text(head)), "",
            f"The same definition on the paper's own Table 1 (its agent's mean over seeds per list, so n "
            f"counts its 50 cells) gives {one_comparison_text(paper_comparison('bruteforce'))} over bruteforce and "
            f"{one_comparison_text(paper_comparison('fifo'))} over fifo; its text says {paper.HEADLINE_PCT['bruteforce']} % and {paper.HEADLINE_PCT['fifo']} %, which "
            "no plain average of its table reproduces.", ""]

    out += ["## Table 1", "",
            "Column means over the rows that both we and the paper have (ours: cell means; paper: its Table 1).",
            "", *markdown_lines(_table1_vs_paper(t1)), ""]

    out += ["## Table 2", "",
            "Means over the five similar gauss lists with charging (ours; the paper's Table 2 is an image "
            "in our copy of its text, which says bruteforce has a lower TRTO than the agent and a "
            "notably higher TTGT).", ""]
    means = t2[t2["list"] == "mean"]
    out += markdown_lines(pd.DataFrame({"layout": means.layout, "component": means.component,
                                        **{p: means[p].map(cost_text) for p in policies}}))
    out += [""] + _table2_claim(samples, means) + [""]

    out += ["## Tables 3-6", "", "Means over the similar gauss lists with charging (empty: no run). The "
            "paper's numbers are in its text for Table 4 only.", ""]
    rows = []
    for (number, setting, _), table in zip(SCALING, scaling):
        for layout, part in table.groupby("layout", sort=False):
            rows.append({"table": f"[Table {number}](table{number}.md)", "setting": setting,
                         "layout": layout, **{p: cost_text(part[p].mean()) for p in policies}})
    paper4 = {p: cost_text(sum(r[j] for r in paper.TABLE4) / len(paper.TABLE4))
              for j, p in enumerate(("ppo", "bruteforce", "fifo"))}
    rows.append({"table": "paper Table 4", "setting": "15 robots, 505 tasks", "layout": "",
                 **{p: paper4.get(p, "") for p in policies}})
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

    out += ["## Ablations", "", *_ablation_summary(abl, summary)]
    if abl_figure:
        out += ["![Training cost per episode with charging, one line per agent variant](figure3_ablations.png)", ""]

    out += [f"## Baselines against {REFERENCE}", ""]
    if len(rules):
        text, constant = baselines_text(rules)
        out += [f"Each rule's improvement on {REFERENCE}, the strongest rule, per test set: positive when the rule is "
                f"cheaper; the unit is the test set's list ({', '.join(constant) or 'settings as shown'}). "
                "The same in [baselines.md](baselines.md).", "", *markdown_lines(text.drop(columns="layout")
                                                                  if text.layout.nunique() == 1 else text), ""]
    else:
        out += [f"No run has {REFERENCE} beside another baseline.", ""]
    return "\n".join(out)


def paper_comparison(baseline: str) -> Comparison:
    """The headline's comparison on the paper's own Table 1 (both charging blocks; one value per cell, its
    agent's mean over seeds, as the paper gives no seed's cost)."""
    at = {"bruteforce": (5, 9), "fifo": (6, 10)}[baseline]
    pairs = [(row[j], row[k]) for row in paper.TABLE1 for j, k in zip((3, 7), at)]
    return compare([a for a, _ in pairs], [b for _, b in pairs])


def _ablation_summary(abl: pd.DataFrame, summary: pd.DataFrame) -> list[str]:
    """The best ablation (highest improvement on bruteforce over all its rows) beside the paper's agent there."""
    ranked = summary.dropna(subset=["variant %"])
    if not len(ranked):
        return ["No ablation with bruteforce cells to compare; every variant is in [ablations.md](ablations.md).", ""]
    best = ranked.iloc[0].to_dict()
    rows = abl[abl.variant == best["variant"]]
    same = abl[abl.variant == PAPER].merge(rows[[*SETTING, "test_set"]], on=[*SETTING, "test_set"])
    text, constant = ablations_text(pd.concat([same, rows], ignore_index=True))
    paper_text = comparison_text(best, "paper") or "no such rows"
    return [f"Every agent variant x setting x test set is in [ablations.md](ablations.md), whose notes define its "
            f"columns. Of {len(ranked)} ablation variants, the best by its improvement on bruteforce over all its "
            f"{best['rows']} rows (unit: a row's list, its seeds averaged) is `{best['variant']}` "
            f"({comparison_text(best, 'variant')}; the paper's agent on the same rows: {paper_text}). "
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


def _table2_claim(samples: pd.DataFrame, means: pd.DataFrame) -> list[str]:
    """Our answer to the paper's Table 2 claim (bruteforce's TRTO below the agent's, its TTGT above), compared
    over the lists (the agent's seeds averaged within a list)."""
    units = select(samples, TABLE1, train_dataset="gauss", test_set="similar", charging=True)
    lines = []
    for layout, part in means.groupby("layout", sort=False):
        by = part.set_index("component")
        if pd.isna(by.loc["TRTO", "ppo"]) or pd.isna(by.loc["TRTO", "bruteforce"]):
            lines.append(f"{layout}: no agent or bruteforce cells to compare.")
            continue
        here = units[units.layout == layout]
        said = []
        for value, name in (("trto", "TRTO"), ("ttgt", "TTGT")):
            c = comparison(paired_units(here[here.policy == "ppo"], here[here.policy == "bruteforce"], ["list"],
                                        value=value))
            said.append(f"{name} {by.loc[name, 'bruteforce']:.2f} against the agent's {by.loc[name, 'ppo']:.2f} "
                        f"(the agent vs bruteforce: {one_comparison_text(c)})")
        lines.append(f"{layout}: bruteforce's {said[0]}; its {said[1]}.")
    return lines
