"""`rollout_tree`: the rollout planner searched one decision deeper, over the best few first slots.

The rollout (heural.policies.rollout) scores each LA slot by one fork in which the `base` rule
makes every later choice. The tree keeps those scores as the first level, and for the `width`
slots they rank best it also searches the next decision: in a fork that has taken the slot and
run to the next decision, every slot of that decision is scored by a rollout one decision
shorter (`horizon - 1`), and the first slot's score becomes its own step cost plus the cheapest
of those. Both levels thus look `horizon + 1` decisions ahead, and the base's own second choice
is among those tried, so a deepened score is never above the plain rollout's (forks are exact);
the slots not deepened keep the rollout's score. The cheapest slot is taken, ties to the lower.

A fork knows what `information` says (`arrived`: the tasks arrived by now; `full`: every task,
the clairvoyant reference). The second level forks the first level's fork, which holds only
what the first knew, so no deeper fork learns of a later arrival.
"""

import numpy as np

from heural.policies.base import Policy
from heural.policies.rollout import SlotPlanner, Rollout
from heural.policies.settings import Teacher, TreeConfig
from heural.sim.episode.view import DecisionView


class RolloutTree(SlotPlanner):
    """The rollout's scores, the best `width` slots deepened by a second-level search (module docstring)."""

    def __init__(self, options: TreeConfig, base: Policy | None = None):
        self.first = Rollout(options, base=base)
        second = Teacher(base=options.base, horizon=options.horizon - 1, information=options.information)
        # One base rule plays in both levels' forks.
        self.second = Rollout(second, base=self.first.base)
        self.width, self.information = options.width, options.information
        # Tables set the reference beside the online planner: `rollout_tree` (arrived), `rollout_tree_full`.
        self.name = "rollout_tree" if options.information == "arrived" else f"rollout_tree_{options.information}"

    def reset(self, seed: int | None) -> None:
        self.first.reset(seed)

    def scores(self, view: DecisionView) -> np.ndarray:
        """float64 [K]: the rollout's score of each slot, the `width` best replaced by their two-level score."""
        scores = self.first.scores(view)
        real = scores[:view.la_size]
        for slot in np.argsort(real, kind="stable")[:self.width]:
            real[slot] = self._deepen(view, int(slot))
        scores[view.la_size:] = real[0]
        return scores

    def _deepen(self, view: DecisionView, slot: int) -> float:
        """Equation 1's cost of taking `slot`, plus the cheapest second-level rollout score of the decision after."""
        fork = view.fork(self.information)
        before = fork.cost_so_far()
        fork.decide(slot, view)
        if fork.every_task_chosen() or not fork.next_decision():
            return fork.cost_so_far() - before + fork.la_charge()
        return fork.cost_so_far() - before + float(self.second.scores(fork.view()).min())
