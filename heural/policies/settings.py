"""The rule policies' options of the `policy` group, one dataclass per set of keys, each key's one default.

Hydra's ConfigStore holds them as the options `policy=fifo`, ..., `policy=rollout` (heural.schema),
and each policy takes its settings from its option as it is. A plain module: the config check
imports it before anything heavy is loaded.
"""

from dataclasses import dataclass

from heural.checks import integer, one_of
from heural.errors import ConfigError
from heural.sim.world.settings import INFORMATION

# The rules whose option is their name alone.
NAMED_RULES = ("fifo", "lifo", "bruteforce", "random", "greedy_cost")
# The rules a rollout may play in its forks: any rule but the rollout itself.
BASES = (*NAMED_RULES, "bruteforce_aging")
# What a rollout_tree's forks may know: the exact modes, whose second-level forks see what the first did.
TREE_INFORMATION = ("arrived", "full")


@dataclass
class Rule:
    """`policy=fifo | lifo | bruteforce | random | greedy_cost`: a rule with no settings (heural.policies.baselines)."""

    # Policy name, a key of heural.policies.POLICIES.
    name: str

    def __post_init__(self):
        one_of(self.name, "policy.name", NAMED_RULES)


@dataclass
class AgingRule:
    """`policy=bruteforce_aging`: bruteforce, but a task about to pass reward t_threshold in the LA is taken
    first (the oldest such)."""

    # Policy name, a key of heural.policies.POLICIES.
    name: str = "bruteforce_aging"
    # Steps before t_threshold from which an LA task counts as about to be penalised (integer >= 0).
    lead: int = 10

    def __post_init__(self):
        one_of(self.name, "policy.name", ("bruteforce_aging",))
        if isinstance(self.lead, bool) or not isinstance(self.lead, int) or self.lead < 0:
            raise ConfigError(f"policy bruteforce_aging: policy.lead={self.lead!r} is out of range; "
                              "allowed an integer >= 0")


@dataclass
class Teacher:
    """A look-ahead planner's settings: for each LA task, fork the episode, take it, play a rule on, and take
    the cheapest by equation 1 plus a terminal charge for the tasks left in the LA (heural/policies/rollout.py).
    `policy=rollout` is these and a name; DAgger's teacher (trainer.teacher) is these."""

    # The rule played in each fork after its first decision, with its own defaults: any policy but ppo and rollout.
    base: str = "bruteforce_aging"
    # Decisions the base plays after the tried task, fewer if the fork's tasks run out (integer >= 0).
    horizon: int = 20
    # What a fork knows of the tasks to come: full (all), arrived (those arrived), la_only (the LA's; the rest redrawn).
    information: str = "arrived"
    # Redrawn futures averaged per slot with information=la_only (integer >= 1); 1 for full and arrived, which are exact.
    samples: int = 1

    def __post_init__(self):
        if self.base not in BASES:
            raise ConfigError(f"policy rollout: policy.base={self.base!r} is not a rule; allowed {', '.join(BASES)}")
        if isinstance(self.horizon, bool) or not isinstance(self.horizon, int) or self.horizon < 0:
            raise ConfigError(f"policy rollout: policy.horizon={self.horizon!r} is out of range; allowed an integer >= 0")
        if self.information not in INFORMATION:
            raise ConfigError(f"policy rollout: policy.information={self.information!r} is unknown; "
                              f"allowed {', '.join(INFORMATION)}")
        if isinstance(self.samples, bool) or not isinstance(self.samples, int) or self.samples < 1:
            raise ConfigError(f"policy rollout: policy.samples={self.samples!r} is out of range; allowed an integer >= 1")
        if self.samples > 1 and self.information != "la_only":
            raise ConfigError(f"policy rollout: policy.samples={self.samples} averages redrawn futures, but "
                              f"information={self.information} forks are exact; allowed 1, or information=la_only")


@dataclass
class RolloutConfig(Teacher):
    """`policy=rollout`: the look-ahead planner (Teacher's settings) as a policy of its own."""

    # Policy name, a key of heural.policies.POLICIES.
    name: str = "rollout"

    def __post_init__(self):
        one_of(self.name, "policy.name", ("rollout",))
        super().__post_init__()


@dataclass
class TreeConfig(Teacher):
    """`policy=rollout_tree`: the rollout searched one decision deeper over its best `width` first slots
    (heural/policies/rollout_tree.py); information arrived is the online planner, full the clairvoyant reference."""

    # Policy name, a key of heural.policies.POLICIES.
    name: str = "rollout_tree"
    # First-level slots, best by the rollout's score, whose next decision is searched too (integer >= 1); 3 was
    # chosen over 2 and 5 on validation lists 0-2 (docs/choices.md, The tree teacher and the clairvoyant reference).
    width: int = 3

    def __post_init__(self):
        # The tree's own ranges first, so that its horizon and information are refused in its own words.
        one_of(self.name, "policy.name", ("rollout_tree",))
        if isinstance(self.width, bool) or not isinstance(self.width, int) or self.width < 1:
            raise ConfigError(f"policy rollout_tree: policy.width={self.width!r} is out of range; allowed an integer >= 1")
        if isinstance(self.horizon, bool) or not isinstance(self.horizon, int) or self.horizon < 1:
            raise ConfigError(f"policy rollout_tree: policy.horizon={self.horizon!r} is out of range (the second "
                              "level plays horizon - 1 decisions); allowed an integer >= 1")
        if self.information not in TREE_INFORMATION:
            raise ConfigError(f"policy rollout_tree: policy.information={self.information!r} is not searched "
                              f"exactly; allowed {', '.join(TREE_INFORMATION)}")
        super().__post_init__()


def rule_options(name: str, **keys) -> Rule | AgingRule | RolloutConfig | TreeConfig:
    """The option of rule `name` with `keys` set and its own defaults for the rest (what a rollout plays in
    its forks: a rule with its defaults)."""
    return RULES[name](name=name, **keys)


# The rules' options by name, for an option file of a user's own that names its rule without its schema.
RULES = {**{name: Rule for name in NAMED_RULES}, "bruteforce_aging": AgingRule, "rollout": RolloutConfig,
         "rollout_tree": TreeConfig}
