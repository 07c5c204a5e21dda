"""The evaluations under runs/ as cells: loading eval.parquet and train.csv, and averaging their rows.

Every output (tables.py, figures.py, report.py) reads the cells this module makes, so the names
they share live here too: which policies are the agent, which settings the paper's tables
evaluate, and the order of their rows.

Which agent: eval.parquet's `agent` column is "paper" for the paper's agent and, for an ablation,
the training settings it changes ("trainer.reward_scale=0.01,..."); files without the column
hold the paper's agent. Tables 1-6, the headline and Figure 3 show the paper's agent only; the
ablations table sets every variant beside it.

How cells are aggregated: a cell is one (layout, LA, fleet, tasks, trained fleet and tasks,
charging, training dataset, test set and its source dataset, list, policy, agent). Most baselines are
deterministic on the fixed test lists, so each run repeats them: the rows of a baseline cell are averaged
into one value (they are equal; a warning counts the cells where runs disagree, e.g. runs of different
code). The agents (`ppo`, `ppo_sampled`, and the LEARNED ones) differ by training seed, the RANDOMIZED
rules by their seed: the rows of one seed are averaged the same way, then the cell is the mean over
seeds +- their sample standard deviation (ddof 1), the mean alone for a single seed. Summary rows
(run time per task, Table 2's means) are plain means of the cells above them. The ablations table
takes, per seed, the mean over the lists first, then the mean +- std over seeds.

How two policies are compared: the unit is the task list. `paired_units` gives each side's
mean over its seeds (or over its rows, for a rule) on every list both have, and `comparison`
hands the pairs to `analysis.stats.compare`, whose docstring gives the interval, the test and the
verdict. A list is physical: `test_dataset` (the dataset config it is drawn from) and its number
fix its seed (`heural.build.list_seed`, with the one test stream of a run), so two test sets
drawn from one dataset (gauss's totally_different and uniform's similar are both uniform lists)
hold the same lists. PHYSICAL names a list so; a row pooling test sets pairs on it, and
`check_physical` refuses a rule whose copies of one list differ.
"""

import math
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from analysis.stats import Comparison, compare

AGENTS = ("ppo", "ppo_sampled")
# Learned agents beyond the paper's (PairNet, `agent=pairnet`): seeded like the paper's agent, but
# never in Tables 1-6 or among the baselines; beyond.md compares them.
LEARNED = ("pairnet", "pairnet_sampled")
# Rules that draw at random: like an agent, each seed is a draw, averaged with the others on a list.
RANDOMIZED = ("random", "rollout_la_only")
SEEDED = AGENTS + LEARNED
# The `agent` of the paper's agent; any other is an ablation.
PAPER = "paper"
# The columns every table has, with a result or empty: the paper's agent and two baselines, then our two.
COLUMNS = ("ppo", "bruteforce", "fifo", "greedy_cost", "bruteforce_aging")
# The order of policies in the tables: COLUMNS with lifo beside fifo and rollout (a look-ahead
# planner) last; any other policy after them by name.
POLICY_ORDER = ("ppo", "bruteforce", "fifo", "lifo", "greedy_cost", "bruteforce_aging", "rollout")
# The strongest rule: baselines.md compares every other baseline with it.
REFERENCE = "bruteforce_aging"
LA = 5
DEFAULT_LAYOUT = "open64"
# Table 1's rows in the paper's order: training dataset -> its test sets, lists 0-4.
TEST_SETS = {
    "gauss": ("similar", "moderately_different", "totally_different"),
    "uniform": ("similar", "different"),
}
TEST_SET_ORDER = ("similar", "moderately_different", "totally_different", "different")
# The order of rows: the paper's first, then the others by name; lists by number.
ORDERS = {"layout": (DEFAULT_LAYOUT,), "train_dataset": tuple(TEST_SETS), "test_set": TEST_SET_ORDER}

CELL = ["layout", "la", "fleet", "tasks", "train_fleet", "train_tasks", "charging",
        "train_dataset", "test_set", "test_dataset", "list", "policy", "agent"]
# A physical task list within one layout, fleet, task count and charging setting.
PHYSICAL = ["test_dataset", "list"]
VALUES = ["cost", "trto", "ttgt", "penalty", "s_per_task"]
REQUIRED = (set(CELL) - {"train_fleet", "train_tasks", "agent"}) | {"seed"} | set(VALUES)
# Figure 3 draws one panel per trained agent setting.
PANEL = ["layout", "train_dataset", "charging", "train_fleet", "train_tasks"]
# The ablations table: one row per agent variant x SETTING x test set; its % columns compare the
# greedy agent with these baselines.
SETTING = ["layout", "charging", "fleet", "tasks", "train_fleet", "train_tasks", "train_dataset"]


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


# The stream of an eval.parquet written before rows named theirs: every such run drew its test
# lists from stream 7357, the development set since the sealed stream was drawn.
EARLIER_STREAM = "development"


def load_evals(runs: Path, stream: str | None = None) -> pd.DataFrame:
    """Every eval.parquet under `runs` of one test stream, one frame with a `run` column (the run's folder).

    Tables never pool streams: a figure of the development set, on which choices were made, must
    not be read as a test result. `stream` names the one kept ("sealed", "development", ...); None
    keeps the sealed stream when any run has it, else the one stream there is, and refuses a mix
    of others.
    """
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
        infinite = [v for v in VALUES if pd.api.types.is_numeric_dtype(d[v]) and d[v].abs().eq(math.inf).any()]
        if infinite:
            raise BadInput(f"{path} has infinite values in {', '.join(infinite)}")
        # Files written before train_fleet / train_tasks existed were trained as evaluated.
        for trained, evaluated in (("train_fleet", "fleet"), ("train_tasks", "tasks")):
            if trained not in d.columns:
                d[trained] = d[evaluated]
        if "agent" not in d.columns:
            d["agent"] = d.policy.isin(AGENTS).map({True: PAPER, False: ""})
        if "stream" not in d.columns:
            d["stream"] = EARLIER_STREAM
        frames.append(d[CELL + ["seed", "stream"] + VALUES].assign(run=str(path.parent)))
    evals = pd.concat(frames, ignore_index=True)
    found = sorted(set(evals.stream))
    if stream is None:
        if "sealed" not in found and len(found) > 1:
            raise BadInput(f"runs under {runs} are of the streams {', '.join(found)}: choose one with --stream")
        stream = "sealed" if "sealed" in found else found[0]
    if stream not in found:
        raise BadInput(f"no run under {runs} is of the stream {stream!r}; there are {', '.join(found)}")
    return evals[evals.stream == stream].reset_index(drop=True)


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
    """Per cell and `sample` (the training seed of an agent, the seed of a RANDOMIZED rule, -1 for a deterministic
    rule): its rows' mean and cost spread."""
    sample = evals.seed.where(evals.policy.isin(SEEDED + RANDOMIZED), -1)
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


def table_policies(frame: pd.DataFrame) -> list[str]:
    """COLUMNS and every other policy in `frame` but the sampled agent and the LEARNED ones, in POLICY_ORDER."""
    present = set(frame.policy) - set(AGENTS[1:]) - set(LEARNED)
    return sorted(set(COLUMNS) | present, key=lambda policy: rank(policy, POLICY_ORDER))


def baselines(frame: pd.DataFrame) -> list[str]:
    """The baselines of `table_policies`, in its order."""
    return [p for p in table_policies(frame) if p not in AGENTS]


# Comparisons


def paired_units(a: pd.DataFrame, b: pd.DataFrame, on: list[str], by: tuple[str, ...] = (),
                 value: str = "cost") -> pd.DataFrame:
    """Policy a's and b's `value` per list, from `seed_samples` rows: columns `by`, `on`, `a`, `b`, one row a list.

    `on` names the list. Each side is averaged over its rows on the list: an agent's or a
    RANDOMIZED rule's over its seeds (and, in a row pooling test sets, over every copy of the
    list), a deterministic rule's over its copies, which are equal. `by` are more columns of a
    kept apart (e.g. the agent variant); b is matched on `on` alone.
    """
    side_a = a.groupby([*by, *on], dropna=False)[value].mean().rename("a").reset_index()
    side_b = b.groupby(on, dropna=False)[value].mean().rename("b").reset_index()
    units = side_a.merge(side_b, on=on).dropna(subset=["a", "b"])
    return units[[*by, *on, "a", "b"]]


def comparison(units: pd.DataFrame) -> Comparison | None:
    """`analysis.stats.compare` on `paired_units`, one list a row; None when there is no list."""
    if not len(units):
        return None
    return compare(units.a, units.b)


def check_physical(rows: pd.DataFrame) -> None:
    """Raise BadInput if a deterministic rule's copies of one physical list (PHYSICAL, in one layout, LA, fleet,
    task count and charging setting) cost differently: the same list and rule must give the same episode."""
    rules = rows[rows["sample"] < 0]
    key = ["layout", "la", "fleet", "tasks", "charging", *PHYSICAL, "policy", "agent"]
    spread = rules.groupby(key, dropna=False).cost.agg(lambda c: c.max() - c.min())
    bad = spread[spread > 1e-9]
    if len(bad):
        where = dict(zip(key, bad.index[0]))
        raise BadInput(f"{where['policy']} costs {bad.iloc[0]:.3f} apart on one {where['test_dataset']} list "
                       f"({where['list']}, charging {where['charging']}, fleet {where['fleet']}) in two test sets; "
                       "a rule plays one list one way: point --runs at one experiment")


def rank(value, order: tuple) -> tuple:
    """A sort key: `value`'s place in `order`, or after all of `order` by name."""
    return (order.index(value), "") if value in order else (len(order), str(value))

