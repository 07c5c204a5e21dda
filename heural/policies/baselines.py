"""The rule-based allocators the agent is measured against (docs/model.md, The policies).

`fifo` and `bruteforce` are the paper's two baselines; `random` is the floor and `lifo` (the
newest task) fifo's mirror, so that an agent that learned a constant rule shows at once;
`greedy_cost` and `bruteforce_aging` are ours: the myopic optimum of equation 1, and
bruteforce plus the paper's own explanation of why its agent beats bruteforce (no task left
to pass the penalty threshold), written as a rule. All of them choose only the task; the robot is
`select_robot`'s, so for a slot i the pair is (i, argmin_j completion[i, j]).

Each deterministic rule is written once, compiled (heural.sim.rules.allocation: fifo's and lifo's are a
slot number); its `rule` names it, so that an episode or fork plays it in the compiled loop
(heural.sim.episode.warehouse.Warehouse.play).
"""

import numpy as np

from heural.policies.base import Choice, Policy
from heural.policies.settings import AgingRule
from heural.sim.rules import allocation
from heural.sim.rules.reward import as_array
from heural.sim.episode.view import DecisionView


class Fifo(Policy):
    """The task that entered the LA first: slot 0, since the LA keeps entry order."""

    name = "fifo"
    rule = (allocation.FIFO, 0)

    def choose(self, view: DecisionView) -> Choice:
        return Choice(0)


class Lifo(Policy):
    """The task that entered the LA last: the constant rule an agent must beat to have learned anything."""

    name = "lifo"
    rule = (allocation.LIFO, 0)

    def choose(self, view: DecisionView) -> Choice:
        return Choice(view.la_size - 1)


class Bruteforce(Policy):
    """The paper's "brute-force optimal": over every LA task x robot pair, the earliest completion by `d`."""

    name = "bruteforce"
    rule = (allocation.BRUTEFORCE, 0)

    def choose(self, view: DecisionView) -> Choice:
        return Choice(allocation.bruteforce(view.estimates.completion, len(view.slots)))


class Random(Policy):
    """A slot drawn uniformly from the K slots (copies included, as the action space is)."""

    name = "random"

    def __init__(self, seed: int | None = None):
        self.reset(seed)

    def reset(self, seed: int | None) -> None:
        self.rng = np.random.default_rng(seed)

    def choose(self, view: DecisionView) -> Choice:
        k = len(view.slots)
        return Choice(int(self.rng.integers(k)), np.full(k, 1.0 / k))


class GreedyCost(Policy):
    """The slot with the lowest step cost of equation 1, given the robot select_robot would pick.

    Equation 1 (heural.sim.rules.reward) for each slot; ties go to the lower slot.
    """

    name = "greedy_cost"
    rule = (allocation.GREEDY_COST, 0)

    def choose(self, view: DecisionView) -> Choice:
        est = view.estimates
        return Choice(allocation.greedy_cost(est.completion, est.trto, est.t_exec, view.t_stamp, len(view.slots),
                                             view.t, as_array(view.params.reward)))


class BruteforceAging(Policy):
    """Bruteforce, except that a task about to pass `t_threshold` in the LA is taken first.

    A task whose LA age `t - t_stamp` lies in `[t_threshold - lead, t_threshold]` would soon
    cost the penalty but does not yet; the oldest such task is taken (ties to the lower
    slot), else bruteforce's choice. This is a rule-based version of the
    paper's own explanation of why its agent beats bruteforce: it keeps tasks from
    staying in the LA past the threshold. Tasks already past it are left to bruteforce.
    """

    name = "bruteforce_aging"

    def __init__(self, options: AgingRule):
        self.lead = options.lead

    @property
    def rule(self) -> tuple[int, int]:
        return allocation.BRUTEFORCE_AGING, self.lead

    def choose(self, view: DecisionView) -> Choice:
        return Choice(allocation.bruteforce_aging(view.estimates.completion, view.t_stamp, len(view.slots), view.t,
                                                  view.params.reward.t_threshold, self.lead))


# The rules by their `policy` names, in the registry's order: heural.policies registers them, and the
# rollout plays any of them as its base (a module of their own, so that neither imports the other).
BASELINES = {policy.name: policy for policy in (Fifo, Lifo, Bruteforce, Random, GreedyCost, BruteforceAging)}
