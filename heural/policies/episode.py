"""One episode of a policy: the loop every caller shares (evaluation, validation, benchmarks)."""

import time

from heural.policies.base import Policy
from heural.sim.episode.observer import Observer
from heural.sim.setup import Setup
from heural.sim.episode.warehouse import Warehouse


def run_episode(setup: Setup, policy: Policy, dataset, observer: Observer | None = None) -> dict:
    """One episode of `policy` on `dataset`: its summary, plus wall time per task and per decision."""
    wh = Warehouse(setup)
    started = time.perf_counter()
    wh.reset(dataset, observer)
    # Every decision, each by `policy.choose` in Python, or by a rule's compiled twin in the compiled loop
    # (the same episode and record either way: Warehouse.play).
    wh.play(policy)
    seconds = time.perf_counter() - started
    summary = wh.summary()
    summary["seconds"] = seconds
    summary["s_per_task"] = seconds / len(dataset.tasks)
    summary["decisions_per_s"] = summary["decisions"] / seconds if seconds > 0 else float("inf")
    return summary
