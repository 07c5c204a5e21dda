"""`python -m heural.agreement CHECKPOINT [override ...]`: which rule a trained agent has learned.

At every decision of the greedy agent on the first test set's lists, each rule is asked what
it would take in the same state; the share of decisions where it names the agent's task
(not slot: padded slots repeat a task) says which rule the agent acts like, and the mean
entropy of its action distribution how sure it is. The overrides are those of the run that
trained the checkpoint (`charging=false`, `policy.task_features=heuristic`, ...).

It reads the development set's first 5 lists unless an override says otherwise (DEFAULTS): it
is a diagnostic, looked at while deciding what to build next, so it leaves the sealed test
stream alone.
"""

import sys

import numpy as np

from heural.agent.learned import load_agent
from heural.cli import compose_run
from heural.build import build
from heural.config import load_option
from heural.errors import exit_code
from heural.evaluate import eval_sets
from heural.policies import Policy, make_policy
from heural.sim.setup import Setup
from heural.sim.episode.warehouse import Warehouse

COMPARED = ("fifo", "lifo", "bruteforce", "greedy_cost", "bruteforce_aging")
# Before the user's overrides, which win: the paper's agent, on the development set's first 5 lists.
DEFAULTS = ("policy=ppo", "eval=development", "eval.lists=5")


def agreement(setup: Setup, agent: Policy, rules: dict[str, Policy], lists: list) -> tuple[dict[str, float], float]:
    """(share of the agent's decisions each rule would have taken too, mean entropy of its choices)."""
    same = {name: 0 for name in rules}
    decisions, entropy = 0, 0.0
    for dataset in lists:
        wh = Warehouse(setup)
        wh.reset(dataset)
        while wh.next_decision():
            view = wh.view()
            choice = agent.choose(view)
            task = view.slots[choice.slot]
            for name, rule in rules.items():
                same[name] += view.slots[rule.choose(view).slot] == task
            if choice.probs is not None:
                p = choice.probs[choice.probs > 0]
                entropy += float(-(p * np.log(p)).sum())
            decisions += 1
            wh.decide(choice.slot, view)
    return {name: n / decisions for name, n in same.items()}, entropy / decisions


def main(argv: list[str]) -> int:
    if not argv or argv[0].startswith("-"):
        print("error: usage: python -m heural.agreement CHECKPOINT [override ...]", file=sys.stderr)
        return 2
    path, overrides = argv[0], [*DEFAULTS, *argv[1:]]

    def report():
        cfg = compose_run(overrides)
        run = build(cfg)
        setup = run.setup
        agent = load_agent(setup, run.config.policy, path)
        rules = {name: make_policy(load_option("policy", name), setup) for name in COMPARED}
        test = eval_sets(run)[0]
        shares, entropy = agreement(setup, agent, rules, test.lists)
        print(f"{path}, test set {test.name} ({len(test.lists)} lists): the agent's task is the one of")
        for name, share in shares.items():
            print(f"  {name:<18} {100 * share:5.1f} % of its decisions")
        print(f"  mean entropy of its choices: {entropy:.3f} (uniform over {setup.params.la} slots: "
              f"{np.log(setup.params.la):.3f})")

    return exit_code(report)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
