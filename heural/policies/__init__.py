"""Task-selection policies behind one interface (`Policy`), by the names the `policy` config group uses."""

import inspect

from heural.errors import ConfigError
from heural.policies.base import Choice, Policy
from heural.policies.baselines import Bruteforce, BruteforceAging, Fifo, GreedyCost, Random

POLICIES: dict[str, type[Policy]] = {
    "fifo": Fifo,
    "bruteforce": Bruteforce,
    "random": Random,
    "greedy_cost": GreedyCost,
    "bruteforce_aging": BruteforceAging,
}


def make_policy(name: str, **kwargs) -> Policy:
    """The policy registered as `name`, built with the `policy` config group's other keys."""
    cls = POLICIES.get(name)
    if cls is None:
        raise ConfigError(f"policy={name!r} is unknown; allowed {', '.join(POLICIES)}")
    allowed = inspect.signature(cls).parameters
    unknown = sorted(set(kwargs) - set(allowed))
    if unknown:
        raise ConfigError(f"policy {name}: unknown keys {unknown}; allowed {', '.join(allowed) or 'none'}")
    return cls(**kwargs)


__all__ = ["POLICIES", "Choice", "Policy", "make_policy"]
