"""beyond.md: how far below the best rule each policy gets on Table 1's setting, the room the paper leaves.

The question is whether a policy that sees what the agent sees can beat
`bruteforce_aging`, the strongest rule. This table answers it for the paper's agent (`ppo`),
PairNet (`pairnet`, the shipped settings, agent label "default"; `pairnet_tree`, taught by the tree
teacher, label "trainer.teacher_width=3"), and the rollout planner
with what the agent sees (`rollout_la_only`), with the arrived tasks (`rollout`), its tree
search one decision deeper (`rollout_tree`) and the clairvoyant reference (`rollout_tree_full`:
every slot searched deeper, every task of the list known; not an online policy), all on
the same lists at LA 5: Table 1's setting (10 robots, 505 tasks, every test set), and any
other fleet or task count evaluated, such as a 10-robot agent run on 15 robots or on 255 and
1,005 tasks, not retrained (the agent's rows at a fleet and task count, whatever it was
trained on). The runs on the Moving AI warehouse map are left to their own table (analysis.warehouse).

A row is one fleet, task count, charging setting, training dataset and test set, or, in an
`all` row, every test set of that fleet, task count and charging setting, each physical list once:
gauss/similar and uniform/different are the same gauss lists, gauss/totally_different and
uniform/similar the same uniform lists (`analysis.cells.PHYSICAL`), so at 10 robots and 505 tasks
the `all` row has 15 lists, not 25. There a rule's copies of a list must agree (else BadInput);
an agent's are different agents (trained on gauss or on uniform) on that list, and the list's
value is the mean over all of them, as over one agent's seeds. A cell's cost is the mean over
the row's lists of the policy's mean on the list, ± the std over seeds (of one training dataset)
of each seed's mean over the lists. Its comparison is the headline's: the improvement on
bruteforce_aging over the lists both have, positive when the policy is cheaper, with the t-interval,
Wilcoxon p and verdict over those lists (`analysis.stats`).
"""

import math

import pandas as pd

from analysis.cells import (LA, ORDERS, PAPER, PHYSICAL, REFERENCE, TABLE1, check_physical, comparison, paired_units,
                            rank)
from analysis.markdown import comparison_text, cost_text
from analysis.stats import fields
from analysis.warehouse import LAYOUT as WAREHOUSE_LAYOUT

# The columns compared with the reference: each a policy and the agent label it is taken with ("" for a rule);
# pairnet_tree is PairNet taught by the tree teacher (trainer.teacher_width=3).
POLICIES = {"ppo": ("ppo", PAPER), "pairnet": ("pairnet", "default"),
            "pairnet_tree": ("pairnet", "trainer.teacher_width=3"), "rollout_la_only": ("rollout_la_only", ""),
            "rollout": ("rollout", ""), "rollout_tree": ("rollout_tree", ""),
            "rollout_tree_full": ("rollout_tree_full", "")}
# A row's keys; "all" in test_set for the row over every test set.
# The second yardstick: the learned agent against the planner that sees what it sees.
AGAINST_PLANNER = ("pairnet", "rollout_la_only")
ROW = ["layout", "fleet", "tasks", "charging", "train_dataset", "test_set"]
SETTING = ROW[:4]
ALL = "all"


def _cost(rows: pd.DataFrame) -> tuple[float, float, int]:
    """Mean over physical lists of the mean on each; the std over seeds of each seed's mean over the lists and the
    seed count, where the seeds are of one training dataset (NaN and 0 for a rule, or agents trained on two,
    whose means are over different lists)."""
    if not len(rows):
        return math.nan, math.nan, 0
    mean = rows.groupby(PHYSICAL).cost.mean().mean()
    seeded = rows[rows["sample"] >= 0]
    if not len(seeded) or seeded.train_dataset.nunique() > 1:
        return mean, math.nan, 0
    per_seed = seeded.groupby("sample").cost.mean()
    return mean, per_seed.std(), len(per_seed)


def beyond_table(samples: pd.DataFrame) -> pd.DataFrame:
    """One record per ROW (and per charging setting's `all` row): the reference's cost, each policy's
    cost and its comparison with the reference (`analysis.stats.fields` columns `<policy> vs ref ...`)."""
    # The warehouse map's allocators have their own table (analysis.warehouse), PairNet's two kinds kept apart.
    units = samples[(samples.la == LA) & (samples.layout != WAREHOUSE_LAYOUT)]
    check_physical(units)
    records = []
    groups = [(key, rows) for key, rows in units.groupby(ROW)]
    groups += [((*key, ALL, ALL), rows) for key, rows in units.groupby(SETTING)]
    for key, here in groups:
        ref = here[here.policy == REFERENCE]
        if not len(ref):
            continue
        record = {**dict(zip(ROW, key)), "lists": len(ref.groupby(PHYSICAL)), REFERENCE: _cost(ref)[0]}
        columns = {column: here[(here.policy == policy) & (here.agent == agent)]
                   for column, (policy, agent) in POLICIES.items()}
        for column, mine in columns.items():
            mean, std, seeds = _cost(mine)
            c = comparison(paired_units(mine, ref, PHYSICAL))
            record.update({column: mean, f"{column} std": std, f"{column} seeds": seeds,
                           **fields(f"{column} vs ref", c)})
        c = comparison(paired_units(*(columns[column] for column in AGAINST_PLANNER), PHYSICAL))
        record.update(fields(" vs ".join(AGAINST_PLANNER), c))
        records.append(record)

    def order(r: dict) -> tuple:
        table1 = (r["fleet"], r["tasks"]) == (TABLE1.fleet, TABLE1.tasks)
        return (rank(r["layout"], ORDERS["layout"]), not table1, r["fleet"], r["tasks"], not r["charging"],
                r["train_dataset"] == ALL,
                rank(r["train_dataset"], ORDERS["train_dataset"]), rank(r["test_set"], ORDERS["test_set"]))

    columns = [*ROW, "lists", REFERENCE, *[c for p in POLICIES for c in
                                            (p, f"{p} std", f"{p} seeds", *fields(f"{p} vs ref", None))],
               *fields(" vs ".join(AGAINST_PLANNER), None)]
    return pd.DataFrame(sorted(records, key=order), columns=columns)


def beyond_text(table: pd.DataFrame) -> pd.DataFrame:
    """beyond.md's cells: the row, the reference's cost, then each policy's cost and comparison."""
    records = []
    for r in table.to_dict("records"):
        record = {"layout": r["layout"], "fleet": r["fleet"], "tasks": r["tasks"],
                  "charging": "on" if r["charging"] else "off",
                  "training": r["train_dataset"], "test set": r["test_set"], "lists": r["lists"],
                  REFERENCE: cost_text(r[REFERENCE])}
        for p in POLICIES:
            record[p] = cost_text(r[p], r[f"{p} std"], r[f"{p} seeds"])
            record[f"{p} vs {REFERENCE}"] = comparison_text(r, f"{p} vs ref")
        record[" vs ".join(AGAINST_PLANNER)] = comparison_text(r, " vs ".join(AGAINST_PLANNER))
        records.append(record)
    columns = ["layout", "fleet", "tasks", "charging", "training", "test set", "lists", REFERENCE,
               *[c for p in POLICIES for c in (p, f"{p} vs {REFERENCE}")], " vs ".join(AGAINST_PLANNER)]
    return pd.DataFrame(records, columns=columns)


BEYOND_NOTE = (f"Cost x 10^3, lower is better, LA 5; Table 1's setting (10 robots, 505 tasks) first, then any "
               "other fleet and task count evaluated (a learned agent there as trained, not retrained). "
               "ppo: the paper's agent; "
               "pairnet: PairNet trained by DAgger on the rollout (agent=pairnet); rollout_la_only: the rollout "
               "planner seeing what the agent sees (the buffer behind the LA redrawn); pairnet_tree: PairNet taught by "
               "the tree teacher (trainer.teacher_width=3); rollout: the planner "
               "seeing the arrived tasks; rollout_tree: the same, its 3 best slots searched one decision deeper; "
               "rollout_tree_full: every slot searched deeper with every task of the list known (the clairvoyant "
               "reference, not an online policy). "
               "A seeded cell: mean over the lists of the mean over seeds ± the std "
               "over seeds (none where the row mixes agents trained on gauss and on uniform). "
               f"<policy> vs {REFERENCE}: the improvement on {REFERENCE}, positive when the policy is cheaper,"
               " over the lists both have; pairnet vs rollout_la_only: the same, positive when pairnet is "
               "cheaper than the planner. `all`: every test set of that fleet, task count and charging setting, "
               "each physical list once (gauss/similar and uniform/different are the same gauss lists, "
               "gauss/totally_different and uniform/similar the same uniform lists), an agent's value on a list "
               "the mean over every agent evaluated on it.")
