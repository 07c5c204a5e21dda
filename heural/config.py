"""The one place a run's config is checked: the composed config as its schema's objects.

Every value a user can set is checked here or below it: its key and type by the schema
(heural.schema) as the config is composed, its range by the schema's dataclasses (`checked`),
and what depends on the floor (the fleet, the battery's reach, the cells of docks and
stations) by heural.build, as it loads the layout. A bad value stops the run with one line
naming the key and the allowed range before anything is computed. This module imports no
torch, numba, pandas or simulator, so the command line is checked (heural.cli) before any
of them is loaded.
"""

import dataclasses
import typing
from importlib import resources
from pathlib import Path

from omegaconf import DictConfig, OmegaConf, open_dict
from omegaconf.errors import MissingMandatoryValue, OmegaConfBaseException

from heural.agent.settings import AgentSpec, PairSpec
from heural.compose import CONF_PACKAGE, compose_option, composition_error, group_options, load_group, unknown_key
from heural.errors import ConfigError
from heural.planning.settings import PLANNERS
from heural.policies.settings import RULES
from heural.schema import RUN_SCHEMA, RunConfig
from heural.sim.world.settings import dataset_from, from_mapping

# The packaged configs' folder on disk, for Hydra's compose API (initialize_config_dir) in the tests and the bench.
CONF_DIR = Path(str(resources.files(CONF_PACKAGE)))
# The policies' options by name, for an option file of a user's own that names no schema.
POLICY_OPTIONS = {**RULES, "ppo": AgentSpec, "pairnet": PairSpec}


def plain(cfg) -> dict:
    """A config node as plain Python containers (a missing mandatory value is a ConfigError)."""
    if isinstance(cfg, DictConfig):
        try:
            return OmegaConf.to_container(cfg, resolve=True, throw_on_missing=True)
        except MissingMandatoryValue as err:
            raise ConfigError(f"{err.full_key} is required: set {err.full_key}=VALUE on the command line") from None
        except OmegaConfBaseException as err:
            raise ConfigError(f"config: {str(err).splitlines()[0]}") from None
    return dict(cfg)


def checked(cfg: DictConfig) -> RunConfig:
    """The composed config as its schema's objects (heural.schema), every range and cross-field check run.

    OmegaConf checked the keys and types while the config was composed; building the
    dataclasses runs their `__post_init__` checks. An option that extends no schema (a user's
    own file) gets its dataclass here (`typed`).
    """
    node = cfg.copy()
    if "hydra" in node:
        with open_dict(node):
            del node["hydra"]
    _check_keys(node)
    try:
        run = OmegaConf.to_object(node)
    except MissingMandatoryValue as err:
        raise ConfigError(f"{err.full_key} is required: set {err.full_key}=VALUE on the command line") from None
    except OmegaConfBaseException as err:
        raise composition_error(err) from None
    if not isinstance(run, RunConfig):
        raise ConfigError(f"the config does not extend heural's schema: its defaults list must start with {RUN_SCHEMA}")
    run.dataset, run.planner, run.policy = (typed(group, getattr(run, group)) for group in ("dataset", "planner", "policy"))
    for name in run.eval.baselines:
        load_group("policy", name)
    return run


def typed(group: str, option):
    """A `dataset`, `planner` or `policy` option as its dataclass: one composed against its schema is one
    already; one given as a plain mapping (a file of a user's own that extends no schema) gets the
    dataclass its `kind` (dataset) or `name` names, every key checked."""
    if not isinstance(option, dict):
        return option
    if group == "dataset":
        return dataset_from(option)
    name = option.get("name")
    kinds = PLANNERS if group == "planner" else POLICY_OPTIONS
    if name not in kinds:
        raise ConfigError(f"{group}.name={name!r}: allowed {', '.join(kinds)}")
    return from_mapping(kinds[name], option, f"{group} {name}", "allowed keys")


def load_option(group: str, name: str):
    """Option `name` of a config group as its dataclass, composed as a run composes its own (test sets name
    dataset options this way, baselines policy options), from the run's search path (--config-dir too)."""
    options = group_options(group)
    if name not in options:
        raise ConfigError(f"{group}={name!r} is unknown; allowed {', '.join(options)}")
    try:
        option = OmegaConf.to_object(compose_option(group, name))
    except MissingMandatoryValue as err:
        raise ConfigError(f"{err.full_key} is required: set {err.full_key}=VALUE on the command line") from None
    except OmegaConfBaseException as err:
        raise composition_error(err) from None
    return typed(group, option)


def _check_keys(node: DictConfig, prefix: str = "") -> None:
    """Every node of a dataclass has exactly its fields: `+key=...` may not add one, nor `~key` take one away."""
    kind = OmegaConf.get_type(node)
    if dataclasses.is_dataclass(kind):
        names = [f.name for f in dataclasses.fields(kind)]
        extra = next((key for key in node if key not in names), None)
        if extra is not None:
            raise unknown_key(f"{prefix}{extra}", kind)
        # A value still ??? (layout.map, to be given) is there and reported as required; a group or node
        # left ??? was taken away (~policy).
        hints = typing.get_type_hints(kind)
        gone = next((name for name in names if name not in node and not (name in node.keys() and _leaf(hints[name]))),
                    None)
        if gone is not None:
            raise ConfigError(f"{prefix}{gone} was deleted; the run needs every key of its schema: set "
                              f"{prefix}{gone}=VALUE instead")
    for key in node:
        if not OmegaConf.is_missing(node, key) and isinstance(node[key], DictConfig):
            _check_keys(node[key], f"{prefix}{key}.")


def _leaf(kind) -> bool:
    """Whether a field of this type holds a value (a string, a number, ...), not a config node or group."""
    return kind is not typing.Any and not dataclasses.is_dataclass(kind)
