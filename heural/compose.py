"""heural's configs through Hydra's public API: composing a run's config, listing and reading group options.

This module imports Hydra, OmegaConf and the schema only, not the simulator or the agent, so
that the command-line check (heural.cli) answers a bad input before they are imported. It uses
the compose API (`initialize_config_module`, `initialize_config_dir`, `compose`), the config
loader that API sets up (`GlobalHydra.instance().config_loader()`), and Hydra's config source
plugins (`file://`, `pkg://`, `structured://`) for the folders of a run's search path.
"""

import dataclasses
import os
import re
import types
import typing
from contextlib import contextmanager

from hydra import compose as hydra_compose
from hydra import initialize_config_dir, initialize_config_module
from hydra.core.config_loader import ConfigLoader
from hydra.core.global_hydra import GlobalHydra
from hydra.core.hydra_config import HydraConfig
from hydra.core.object_type import ObjectType
from hydra.core.override_parser.overrides_parser import OverridesParser
from hydra.core.plugins import Plugins
from hydra.plugins.config_source import ConfigSource
from omegaconf import DictConfig, OmegaConf
from omegaconf.errors import (ConfigAttributeError, ConfigKeyError, MissingMandatoryValue, OmegaConfBaseException,
                              ValidationError)

import heural.schema  # noqa: F401 - registers the run's schema and its dataclass options in Hydra's ConfigStore
from heural.checks import shown
from heural.errors import ConfigError

# The configs are the repository's top-level conf/, installed as the package heural.conf
# (pyproject.toml maps it), so that Hydra finds them by package from any folder, whether
# heural is installed from a wheel or editable.
CONF_PACKAGE = "heural.conf"
CONF_SEARCH_PATH = f"pkg://{CONF_PACKAGE}"
CONFIG_NAME = "config"
# What heural.run's @hydra.main declares; the compose API is set up the same way.
VERSION_BASE = "1.3"


@contextmanager
def hydra_on(config_path: str = CONF_SEARCH_PATH, job_name: str = "run"):
    """Hydra's compose API set up on the configs at `config_path` (`pkg://module` or an absolute folder);
    yields its config loader.

    A Hydra already set up (a user's own app, which may call heural) is set aside meanwhile and
    put back after, since the compose API refuses to start beside one.
    """
    running = GlobalHydra.instance().hydra
    GlobalHydra.instance().clear()
    try:
        if config_path.startswith("pkg://"):
            start = initialize_config_module(config_path.removeprefix("pkg://"), job_name, VERSION_BASE)
        else:
            start = initialize_config_dir(config_path, job_name, VERSION_BASE)
        with start:
            yield GlobalHydra.instance().config_loader()
    finally:
        if running is not None:
            GlobalHydra.instance().clear()
            GlobalHydra.instance().initialize(running)


def compose(overrides: list[str]) -> DictConfig:
    """The run config with `overrides` (Hydra's grammar), composed from the packaged configs as heural.run
    composes it, without its `hydra` node; it leaves a running Hydra (a user's own app) alone."""
    with hydra_on():
        try:
            return hydra_compose(CONFIG_NAME, overrides)
        except Exception as err:  # noqa: BLE001 - whatever composing the caller's overrides raises is their input's fault
            raise composition_error(err) from None


def compose_option(group: str, name: str) -> DictConfig:
    """Option `name` of a config group, composed as a run composes its own (its defaults list and schema
    applied), from the run's search path: within a job, the job's own config folders (--config-dir,
    hydra.searchpath) come in beside the packaged ones."""
    folders = [f"{s.scheme()}://{s.path}" for s in _sources()
               if s.scheme() in ("file", "pkg") and f"{s.scheme()}://{s.path}" not in (CONF_SEARCH_PATH, "pkg://hydra.conf")]
    overrides = [f"{group}={name}"]
    if folders:
        overrides.append(f"hydra.searchpath=[{','.join(_quoted(folder) for folder in folders)}]")
    with hydra_on():
        try:
            return hydra_compose(CONFIG_NAME, overrides)[group]
        except Exception as err:  # noqa: BLE001 - whatever composing the option raises is its file's fault
            raise composition_error(err) from None


def group_options(group: str) -> list[str]:
    """The options of a config group: conf/<group>/ and the schema's, and within a run those of its other
    config folders (--config-dir, hydra.searchpath)."""
    return sorted({name for source in _sources() if source.is_group(group)
                   for name in source.list(group, results_filter=ObjectType.CONFIG)})


def load_group(group: str, name: str) -> dict:
    """Option `name` of a config group as a plain dict (test sets name dataset configs this way, baselines
    policy configs): from the first folder of the run's search path that has it (outside a run, the packaged one)."""
    path = f"{group}/{name}"
    source = next((s for s in _sources() if s.is_config(path)), None)
    if source is None:
        raise ConfigError(f"{group}={name!r} is unknown; allowed {', '.join(group_options(group))}")
    try:
        return OmegaConf.to_container(source.load_config(path).config, resolve=True, throw_on_missing=True)
    except MissingMandatoryValue as err:
        raise ConfigError(f"{group}/{name}: {err.full_key} is required, and has no value there") from None
    except OmegaConfBaseException as err:
        raise ConfigError(f"{group}/{name}: {one_line(err)}") from None


def _sources() -> list[ConfigSource]:
    """The config sources, in search order, of the job Hydra is running or composing (its
    `hydra.runtime.config_sources`, which hold --config-dir and hydra.searchpath); outside a job,
    the packaged configs' and the schema's."""
    if GlobalHydra.instance().is_initialized() and HydraConfig.initialized():
        kinds = {kind.scheme(): kind for kind in Plugins.instance().discover(ConfigSource)}
        return [kinds[s.schema](provider=s.provider, path=f"{s.schema}://{s.path}")
                for s in HydraConfig.get().runtime.config_sources]
    with hydra_on() as loader:
        return loader.get_sources()


def search_path(loader: ConfigLoader, config_name: str, config_dir: str | None, overrides: list[str]) -> list[str]:
    """`overrides` with --config-dir (`config_dir`) added to the search path as Hydra's own command line adds it.

    The compose API has no --config-dir; Hydra puts it after the primary config folder and its
    plugins' folders, just before the schema, which is where `hydra.searchpath`'s folders go
    too: so the folder is the first of a `hydra.searchpath` override, before the folders the
    command line's own override, or else the primary config, lists.
    """
    if config_dir is None:
        return overrides
    folder = os.path.abspath(config_dir)
    if not os.path.isdir(folder):
        raise ConfigError(f"--config-dir {config_dir}: no such folder")
    given = [line for line in overrides if _is_search_path(line)]
    # Hydra reads the first such override.
    listed = (OverridesParser.create().parse_override(given[0]).value() if given
              else _primary_search_path(loader, config_name))
    entries = [f"file://{folder}", *(listed if isinstance(listed, list) else [])]
    quoted = ",".join(_quoted(str(entry)) for entry in entries)
    return [*(line for line in overrides if not _is_search_path(line)), f"hydra.searchpath=[{quoted}]"]


def _quoted(text: str) -> str:
    """`text` as a quoted value of Hydra's grammar: its quotes escaped, and the backslashes before a quote or the end."""
    return "'" + re.sub(r"(\\*)('|$)", lambda m: m[1] * 2 + ("\\'" if m[2] else ""), text) + "'"


def _is_search_path(line: str) -> bool:
    return line.split("=", 1)[0].lstrip("+") == "hydra.searchpath"


def _primary_search_path(loader: ConfigLoader, config_name: str) -> list:
    """The primary config's own `hydra.searchpath` (Hydra reads it from that file alone, before composing)."""
    source = next((s for s in loader.get_sources() if s.is_config(config_name)), None)
    found = OmegaConf.select(source.load_config(config_name).config, "hydra.searchpath") if source else None
    return list(found) if found is not None else []


def composition_error(err: Exception) -> ConfigError:
    """What composing a config raised, as one line: the schema's own (schema_error) if it refused a key or
    value, else Hydra's or OmegaConf's message."""
    # Hydra raises its own exception from OmegaConf's (or, for a config file, while handling it).
    cause = err if isinstance(err, OmegaConfBaseException) else err.__cause__ or err.__context__
    refused = schema_error(cause) if isinstance(cause, OmegaConfBaseException) else None
    return refused or ConfigError(one_line(err))


def schema_error(err: OmegaConfBaseException) -> ConfigError | None:
    """OmegaConf's refusal of a key or a value of a schema node as one line naming the key (None for other nodes).

    A value of the wrong type (`fleet=abc`) is reported by the check of its own dataclass,
    run on the value as given, so that it reads as a value out of range does; an unknown key
    lists the keys its node has; any other refusal names the key and the type it needs.
    """
    kind, key = err.object_type, err.key
    if dataclasses.is_dataclass(kind) and isinstance(key, str):
        if isinstance(err, ConfigAttributeError | ConfigKeyError) and key not in {f.name for f in dataclasses.fields(kind)}:
            return unknown_key(err.full_key, kind)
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


def unknown_key(full_key: str, kind) -> ConfigError:
    """A key the dataclass `kind` has no field for, in one line listing the fields it has."""
    where, _, key = full_key.rpartition(".")
    names = ", ".join(f.name for f in dataclasses.fields(kind))
    return ConfigError(f"{full_key}: {where or 'the run'} has no key {key!r}; it has {names}")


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
