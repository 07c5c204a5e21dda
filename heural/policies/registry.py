"""The policies by the names the `policy` config group uses, and `make_policy`, which builds one from its option.

The registry maps a name to its factory, or, as Gymnasium's does, to a "module:attribute"
entry point that is imported on first use: the trained agent lives in `heural.agent`, which
builds on this package, so naming it here keeps the imports running one way. A factory
with an `options` parameter is given the policy's option (a dataclass: heural.policies.settings,
heural.agent.settings), one with a `setup` parameter the run's `heural.sim.setup.Setup`, one
with a `dataset` parameter the run's `dataset` option (the rollout draws tasks from it).
"""

import importlib
from collections.abc import Callable

from heural.errors import ConfigError
from heural.policies.base import Policy, build_policy
from heural.policies.baselines import BASELINES
from heural.policies.rollout import Rollout
from heural.policies.rollout_tree import RolloutTree

POLICIES: dict[str, Callable[..., Policy] | str] = {
    **BASELINES,
    "rollout": Rollout,
    "rollout_tree": RolloutTree,
    "ppo": "heural.agent.learned:from_config",
    "pairnet": "heural.agent.learned:from_config",
}
# The policies that need no checkpoint: all but the learned ones, which are entry points into heural.agent.
RULES = [name for name, entry in POLICIES.items() if not isinstance(entry, str)]


def _factory(name: str) -> Callable[..., Policy]:
    entry = POLICIES.get(name)
    if entry is None:
        raise ConfigError(f"policy={name!r} is unknown; allowed {', '.join(POLICIES)}")
    if isinstance(entry, str):
        module, attribute = entry.split(":")
        entry = getattr(importlib.import_module(module), attribute)
    return entry


def make_policy(options, setup=None, dataset=None) -> Policy:
    """The policy its option names (`options.name`), built from the option (and the run's `setup` and
    `dataset` option, for a factory that takes them)."""
    return build_policy(_factory(options.name), options, setup, dataset)
