"""Task-selection policies behind one interface (`Policy`), by the names the `policy` config group uses.

The registry maps a name to its factory, or, as Gymnasium's does, to a "module:attribute"
entry point that is imported on first use: the trained agent lives in `heural.agent`, which
builds on this package, so naming it here keeps the imports running one way. A factory
with a `setup` parameter is given the run's `heural.sim.setup.Setup`, one with a `dataset`
parameter the run's `dataset` config group (a plain dict: the rollout draws tasks from it).
"""

import importlib
import inspect
from collections.abc import Callable

from heural.errors import ConfigError
from heural.policies.base import Choice, Policy
from heural.policies.baselines import BASELINES
from heural.policies.rollout import Rollout

POLICIES: dict[str, Callable[..., Policy] | str] = {
    **BASELINES,
    "rollout": Rollout,
    "ppo": "heural.agent.learned:from_config",
    "pairnet": "heural.agent.learned:pairnet_from_config",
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


def make_policy(name: str, setup=None, dataset=None, **kwargs) -> Policy:
    """The policy registered as `name`, built with the `policy` config group's other keys (and the
    run's `setup` and `dataset` config, for a factory that takes them)."""
    factory = _factory(name)
    run_parts = {"setup": setup, "dataset": dataset}
    params = inspect.signature(factory).parameters
    takes_any = any(p.kind == p.VAR_KEYWORD for p in params.values())
    unknown = sorted(set(kwargs) - set(params)) if not takes_any else []
    if unknown:
        allowed = [p for p in params if p not in run_parts]
        raise ConfigError(f"policy {name}: unknown keys {unknown}; allowed {', '.join(allowed) or 'none'}")
    kwargs.update({key: value for key, value in run_parts.items() if key in params})
    return factory(**kwargs)


__all__ = ["POLICIES", "Choice", "Policy", "make_policy"]
