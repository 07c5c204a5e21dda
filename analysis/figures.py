"""Figure 3 (the paper's agent's training curves) and its ablations counterpart, as PNG bytes, and their summary.

It reads the training curves that `analysis.cells.load_training` labels; tables.py writes the
PNGs, report.py the summary.
"""

import io
import math

import pandas as pd
from matplotlib.figure import Figure

from analysis.cells import ORDERS, PANEL, PAPER, rank

# Figure 3's summary in REPORT.md compares the first and last this many training episodes.
EDGE_EPISODES = 30
# figure3_ablations.png smooths each variant's mean training cost over this many episodes.
SMOOTH = 10


def _panel_order(key: tuple) -> tuple:
    """Panels in Table 1's order: layout, training dataset, charging on before off."""
    layout, dataset, charging, fleet, tasks = key
    return rank(layout, ORDERS["layout"]), rank(dataset, ORDERS["train_dataset"]), not charging, fleet, tasks


def _grid(n: int, panel_height: float) -> tuple[Figure, list]:
    """A figure of n panels, two a row; the axes of the panels, the unused ones hidden."""
    ncols = min(2, n)
    nrows = math.ceil(n / ncols)
    fig = Figure(figsize=(6.5 * ncols, panel_height * nrows), layout="constrained")
    axes = list(fig.subplots(nrows, ncols, squeeze=False).flat)
    for ax in axes[n:]:
        ax.set_visible(False)
    return fig, axes[:n]


def _png(fig: Figure) -> bytes:
    """The figure as PNG bytes, for the atomic write in tables.build."""
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=120)
    return buffer.getvalue()


def figure3(train: pd.DataFrame) -> bytes:
    """Training cost per episode, mean ± std over seeds, and validation cost, one panel per PANEL."""
    panels = sorted(train.groupby(PANEL), key=lambda panel: _panel_order(panel[0]))
    fig, axes = _grid(len(panels), panel_height=4)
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
    return _png(fig)


def figure3_ablations(train: pd.DataFrame) -> bytes:
    """Training cost per episode with charging, one line per agent variant (mean over seeds, a SMOOTH-episode
    rolling mean), one panel per trained setting that has an ablation."""
    key = ["layout", "train_dataset", "train_fleet", "train_tasks"]
    on = train[train.charging.astype(bool)]
    panels = sorted(((k, rows) for k, rows in on.groupby(key) if (rows.agent != PAPER).any()),
                    key=lambda panel: _panel_order((panel[0][0], panel[0][1], True, *panel[0][2:])))
    fig, axes = _grid(len(panels), panel_height=4.5)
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
    return _png(fig)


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


