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
import types
import typing
from importlib import resources
from pathlib import Path

from hydra._internal.config_loader_impl import ConfigLoaderImpl
from hydra._internal.utils import create_config_search_path
from hydra.core.global_hydra import GlobalHydra
from hydra.core.object_type import ObjectType
from hydra.types import RunMode
from omegaconf import DictConfig, OmegaConf, open_dict
from omegaconf.errors import (ConfigAttributeError, ConfigKeyError, MissingMandatoryValue, OmegaConfBaseException,
                              ValidationError)

from heural.agent.settings import AgentSpec, PairSpec
from heural.checks import shown
from heural.errors import ConfigError
from heural.planning.settings import PLANNERS
from heural.policies.settings import RULES
from heural.schema import RUN_SCHEMA, RunConfig
from heural.sim.settings import dataset_from, from_mapping

# The configs are the repository's top-level conf/, installed as the package heural.conf
# (pyproject.toml maps it), so that Hydra finds them by package from any folder, whether
# heural is installed from a wheel or editable.
CONF_PACKAGE = "heural.conf"
CONF_SEARCH_PATH = f"pkg://{CONF_PACKAGE}"
CONFIG_NAME = "config"
# The same folder on disk, for Hydra's compose API (initialize_config_dir) in the tests and the bench.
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
        cfg = _loader().load_configuration(CONFIG_NAME, [f"{group}={name}"], run_mode=RunMode.RUN)
        option = OmegaConf.to_object(cfg[group])
    except MissingMandatoryValue as err:
        raise ConfigError(f"{err.full_key} is required: set {err.full_key}=VALUE on the command line") from None
    except Exception as err:  # noqa: BLE001 - whatever composing the option raises is its file's fault
        if isinstance(err, ConfigError):
            raise
        raise composition_error(err) from None
    return typed(group, option)


def _check_keys(node: DictConfig, prefix: str = "") -> None:
    """Every node of a dataclass has exactly its fields: `+key=...` may not add one, nor `~key` take one away."""
    kind = OmegaConf.get_type(node)
    if dataclasses.is_dataclass(kind):
        names = [f.name for f in dataclasses.fields(kind)]
        extra = next((key for key in node if key not in names), None)
        if extra is not None:
            raise _unknown_key(f"{prefix}{extra}", kind)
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


def _unknown_key(full_key: str, kind) -> ConfigError:
    where, _, key = full_key.rpartition(".")
    names = ", ".join(f.name for f in dataclasses.fields(kind))
    return ConfigError(f"{full_key}: {where or 'the run'} has no key {key!r}; it has {names}")


def schema_error(err: OmegaConfBaseException) -> ConfigError | None:
    """OmegaConf's refusal of a key or a value of a schema node as one line naming the key (None for other nodes).

    A value of the wrong type (`fleet=abc`) is reported by the check of its own dataclass,
    run on the value as given, so that it reads as a value out of range does; an unknown key
    lists the keys its node has; any other refusal names the key and the type it needs.
    """
    kind, key = err.object_type, err.key
    if dataclasses.is_dataclass(kind) and isinstance(key, str):
        if isinstance(err, ConfigAttributeError | ConfigKeyError) and key not in {f.name for f in dataclasses.fields(kind)}:
            return _unknown_key(err.full_key, kind)
        if isinstance(err, ValidationError):
            try:
                kind(**{key: err.value})
            except ConfigError as refused:
                return refused
            except Exception:  # noqa: BLE001 - the dataclass takes no such value at all: name the type below
                pass
            kind = next(f.type for f in dataclasses.fields(kind) if f.name == key)
            return ConfigError(f"{err.full_key}={shown(err.value)}: allowed {_allowed(kind)}")
    return None


def _allowed(kind) -> str:
    """A field's type in words, for a value OmegaConf refused."""
    args = typing.get_args(kind)
    if type(None) in args:
        return " or ".join(["null", *(_allowed(arg) for arg in args if arg is not type(None))])
    if args and typing.get_origin(kind) in (typing.Union, types.UnionType):
        return " or ".join(_allowed(arg) for arg in args)
    origin = typing.get_origin(kind) or kind
    if dataclasses.is_dataclass(origin):
        return f"a mapping of {', '.join(f.name for f in dataclasses.fields(origin))}"
    words = {int: "an integer", float: "a number", bool: "true or false", str: "a string", list: "a list",
             dict: "a mapping"}
    return words.get(origin, str(kind))


def one_line(err: Exception) -> str:
    """Hydra's or OmegaConf's message in one line: its first paragraph, without caret lines and links."""
    lines = str(err).split("\n\n")[0].splitlines()
    return " ".join(" ".join(line.split()) for line in lines
                    if line.strip() not in ("", "^") and not line.startswith(("See https://", "Error parsing override")))


def group_options(group: str) -> list[str]:
    """The options of a config group: conf/<group>/ and the schema's, and within a Hydra run those of its
    other config folders (--config-dir)."""
    return _loader().get_group_options(group, results_filter=ObjectType.CONFIG)


def load_group(group: str, name: str) -> dict:
    """Option `name` of a config group as a plain dict (test sets name dataset configs this way, baselines
    policy configs): from the first folder of the run's search path that has it (outside a run, the packaged one)."""
    options = group_options(group)
    if name not in options:
        raise ConfigError(f"{group}={name!r} is unknown; allowed {', '.join(options)}")
    loader = _loader()
    source = next(s for s in loader.get_sources() if s.is_config(f"{group}/{name}"))
    return plain(source.load_config(f"{group}/{name}").config)


def _loader():
    """The running Hydra's config loader, whose search path holds --config-dir too; outside Hydra, one of the
    packaged configs and the schema."""
    hydra = GlobalHydra.instance()
    return hydra.config_loader() if hydra.is_initialized() else _packaged_loader()


def _packaged_loader() -> ConfigLoaderImpl:
    return ConfigLoaderImpl(config_search_path=create_config_search_path(CONF_SEARCH_PATH))


def compose(overrides: list[str]) -> DictConfig:
    """The run config with `overrides` (Hydra's grammar), composed from the packaged configs as heural.run
    composes it, without its `hydra` node; it leaves a running Hydra (a user's own app) alone."""
    try:
        cfg = _packaged_loader().load_configuration(CONFIG_NAME, overrides, run_mode=RunMode.RUN)
    except Exception as err:  # noqa: BLE001 - whatever composing the caller's overrides raises is their input's fault
        raise composition_error(err) from None
    with open_dict(cfg):
        del cfg["hydra"]
    return cfg


def composition_error(err: Exception) -> ConfigError:
    """What composing a config raised, as one line: the schema's own (schema_error) if it refused a key or
    value, else Hydra's or OmegaConf's message."""
    # Hydra raises its own exception from OmegaConf's (or, for a config file, while handling it).
    cause = err if isinstance(err, OmegaConfBaseException) else err.__cause__ or err.__context__
    refused = schema_error(cause) if isinstance(cause, OmegaConfBaseException) else None
    return refused or ConfigError(one_line(err))
