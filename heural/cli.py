"""The command line of `python -m heural.run`, checked before Hydra runs it (docs/model.md, Bad input and reproducibility).

Hydra reports a bad command line in several lines with exit code 1, and an output folder it
cannot write with a traceback; bad input must be one line and exit code 2. So
`check_command_line` reads the command line with Hydra's own pieces, as `@hydra.main` in
heural/run.py will: its argument parser, its config search path (the packaged configs,
`--config-dir`, `--config-path`, `--config-name`), its override parser, and the basic
sweeper's expansion of each override (`a,b`, `choice`, `range` over ints or floats, `glob`
over a group's options, `sort`, `shuffle`, quoted values, `~group`, `+key`, `++key`, and the
sweeper's own `hydra.sweeper.params`). It then refuses, each with one line:

- a deletion of a key (`~fleet`): the run's schema needs every key (a group may be deleted,
  `~experiment`; a group the run needs is then missing, which the schema reports);
- a value of a group override that is not one of the group's options (`dataset=...`,
  `hydra/launcher=...`), every value of a sweep included;
- a sweep without `-m`, a sweep over Hydra's own settings, a sweep the basic sweeper cannot
  enumerate (`interval`), one that expands to no value, and one of more than MAX_JOBS jobs;
- a config that does not compose: the sweep's master config, then one job for every value
  of every swept key (the others at their first value; of a range, its first and last),
  which catches misspelt keys, bad types and missing options, and each of those jobs'
  values as the schema's dataclasses check them (heural.config.checked: ranges, unknown
  and added keys). Jobs that differ from the first in two swept keys at once are composed
  and checked by Hydra and the job only;
- a run's or sweep's folder (`hydra.run.dir`, `hydra.sweep.dir` with the longest job
  folder name in it) that cannot be made or written, before Hydra opens its log there.
"""

import argparse
import itertools
import math
import os
import tempfile
from pathlib import Path

from hydra._internal.core_plugins.basic_sweeper import BasicSweeper
from hydra._internal.hydra import Hydra
from hydra._internal.utils import create_automatic_config_search_path, get_args_parser
from hydra.core.config_loader import ConfigLoader
from hydra.core.config_search_path import SearchPathQuery
from hydra.core.global_hydra import GlobalHydra
from hydra.core.hydra_config import HydraConfig
from hydra.core.override_parser.overrides_parser import OverridesParser
from hydra.core.override_parser.types import Override, RangeSweep
from hydra.errors import HydraException
from hydra.types import RunMode
from omegaconf import DictConfig, OmegaConf
from omegaconf.errors import OmegaConfBaseException

from heural.config import CONF_SEARCH_PATH, CONFIG_NAME, checked, composition_error, one_line
from heural.errors import ConfigError

# More jobs than this is a slip (range(0, 10**6)), not an experiment: Hydra composes every
# job's config before it launches the first, about 0.1 s each here, and the paper's largest
# sweep has 8 jobs.
MAX_JOBS = 10_000


def check_command_line(argv: list[str]) -> None:
    """Refuse a bad `python -m heural.run` command line with a one-line ConfigError (see the module docstring)."""
    args = _arguments(argv)
    if args.shell_completion:
        return
    if args.experimental_rerun is not None:
        if not Path(args.experimental_rerun).is_file():
            raise ConfigError(f"--experimental-rerun {args.experimental_rerun}: file not found")
        return
    hydra = _hydra(args.config_path, args.config_dir)
    try:
        _check(hydra, args)
    finally:
        _release()


def compose_run(overrides: list[str]) -> DictConfig:
    """The config of one run with `overrides` (its `hydra` node included), checked as the command line is.

    For the tools that take a run's overrides after their own arguments (heural.agreement).
    """
    hydra = _hydra(None, None)
    try:
        _no_sweep(_overrides(hydra, overrides))
        return _compose(hydra, CONFIG_NAME, overrides, RunMode.RUN)
    finally:
        _release()


def _arguments(argv: list[str]) -> argparse.Namespace:
    """The command line read by Hydra's own argument parser; its usage errors are ConfigErrors."""
    parser = get_args_parser()

    def error(message: str):
        if message.startswith("unrecognized arguments"):
            # Hydra's parser takes the overrides in one run: options such as -m go before or after all of them.
            message += "; put Hydra's options (-m, --cfg, ...) before the overrides"
        raise ConfigError(f"{message} (see --help)")

    parser.error = error
    args = parser.parse_args(argv)
    commands = args.run + args.multirun + (args.cfg is not None) + (args.info is not None) + args.shell_completion
    if commands > 1:
        raise ConfigError("only one of --run, --multirun, --cfg, --info and --shell-completion can be given")
    if args.resolve and args.cfg is None and not args.help:
        raise ConfigError("--resolve goes with --cfg or --help")
    return args


def _hydra(config_path: str | None, config_dir: str | None) -> Hydra:
    """Hydra with the search path `@hydra.main` builds: the packaged configs, or --config-path, and --config-dir.

    A relative --config-path is relative to the folder of heural/run.py, which is this file's.
    """
    search_path = create_automatic_config_search_path(__file__, None, config_path or CONF_SEARCH_PATH)
    if config_dir is not None:
        absolute = os.path.abspath(config_dir)
        if not os.path.isdir(absolute):
            raise ConfigError(f"--config-dir {config_dir}: no such folder")
        search_path.prepend(provider="command-line", path=f"file://{absolute}", anchor=SearchPathQuery(provider="schema"))
    return Hydra.create_main_hydra2(task_name="run", config_search_path=search_path)


def _release() -> None:
    """Leave Hydra as it was before the check, for `@hydra.main` to set up again."""
    HydraConfig.instance().cfg = None
    GlobalHydra.instance().clear()


def _overrides(hydra: Hydra, lines: list[str]) -> list[Override]:
    """The parsed overrides, every value of every group override (sweeps included) one of the group's options."""
    parser = OverridesParser.create(config_loader=hydra.config_loader)
    overrides = [_parse(parser, line) for line in lines]
    for override in overrides:
        if override.is_delete() and not hydra.config_loader.get_group_options(override.key_or_group):
            raise ConfigError(f"{override.input_line}: a key cannot be deleted, the run needs each of its keys; "
                              f"set {override.key_or_group}=VALUE instead")
        if not override.is_sweep_override() or override.is_discrete_sweep():
            _check_group(parser, hydra.config_loader, override)
    return overrides


def _no_sweep(overrides: list[Override]) -> None:
    """Refuse a sweep in a single run in one line (Hydra's own message takes five)."""
    sweep = next((o for o in overrides if o.is_sweep_override()), None)
    if sweep is not None:
        raise ConfigError(f"{sweep.input_line}: a sweep needs -m (--multirun); a list is written key=[a,b], "
                          f"and a string with a comma is quoted, key='a,b'")


def _check(hydra: Hydra, args: argparse.Namespace) -> None:
    config_name = args.config_name or CONFIG_NAME
    overrides = _overrides(hydra, args.overrides)
    shows = args.cfg is not None or args.info is not None or args.help or args.hydra_help
    if not args.multirun and not any(o.is_sweep_override() for o in overrides):
        # A single run, unless its config asks for a sweep (hydra.mode: MULTIRUN).
        job = _compose(hydra, config_name, args.overrides, RunMode.RUN)
        if shows or job.hydra.mode != RunMode.MULTIRUN:
            if not shows:
                checked(job)
                _check_output_folder(job, "hydra.run.dir")
            return
    master = _compose(hydra, config_name, args.overrides, RunMode.MULTIRUN)
    if shows or not (args.multirun or master.hydra.mode == RunMode.MULTIRUN):
        _no_sweep(overrides)
    for override in overrides:
        if override.is_hydra_override() and override.is_sweep_override():
            raise ConfigError(f"{override.input_line}: Hydra's own settings cannot be swept; sweep heural's keys and groups")
    params = _overrides(hydra, [f"{key}={value}" for key, value in (master.hydra.sweeper.params or {}).items()])
    task = [o for o in overrides if not o.is_hydra_override()]
    # Key by key, as BasicSweeper.split_arguments: the sweeper's params first, a later override of a key wins.
    swept = {o.get_key_element(): (o, _expand(o)) for o in [*params, *task]}
    for override, values in swept.values():
        if not values:
            raise ConfigError(f"{override.input_line}: expands to no value, so the sweep would run no job")
    jobs = math.prod(len(values) for _, values in swept.values())
    if jobs > MAX_JOBS:
        raise ConfigError(f"the sweep has {jobs} jobs, more than {MAX_JOBS}; sweep fewer values")
    # Each job is composed with Hydra's overrides first, as Hydra's load_sweep_config does.
    hydra_lines = [o.input_line for o in overrides if o.is_hydra_override()]
    first = [values[0] for _, values in swept.values()]
    # A range's values are all numbers of one type: its last stands for the others.
    others = [values[-1:] if isinstance(o.value(), RangeSweep) else values[1:] for o, values in swept.values()]
    variants = [first, *([*first[:k], value, *first[k + 1:]] for k, values in enumerate(others) for value in values)]
    # The job with the longest folder name (they are named by their overrides) is checked as the last one.
    longest = [max(values, key=len) for _, values in swept.values()]
    variants += [] if longest in variants else [longest]
    configs = [_compose(hydra, config_name, [*hydra_lines, *job], RunMode.RUN) for job in variants]
    for job in configs:
        checked(job)
    last = configs[variants.index(longest)]
    last.hydra.job.num = jobs - 1
    _check_output_folder(master, "hydra.sweep.dir")
    _check_output_folder(last, "hydra.sweep.dir", "hydra.sweep.subdir")


def _parse(parser: OverridesParser, line: str) -> Override:
    try:
        (override,) = parser.parse_overrides([line])
    except HydraException as err:
        raise ConfigError(f"override {line!r}: {one_line(err)}") from None
    return override


def _expand(override: Override) -> list[str]:
    """The override's values as the basic sweeper launches them, one `key=value` each (a plain override has one)."""
    if override.is_sweep_override() and not override.is_discrete_sweep():
        raise ConfigError(f"{override.input_line}: the basic sweeper runs a list of jobs and cannot enumerate "
                          f"{override.value_type.name.split('_')[0].lower()}(...); give the values, "
                          f"or choice(...) or range(start, stop, step)")
    try:
        sweep = override.value()
        # A range is counted before it is listed, so that range(0, 10**12) is refused, not listed.
        count = sum(1 for _ in itertools.islice(sweep.range(), MAX_JOBS + 1)) if isinstance(sweep, RangeSweep) else 0
        jobs = BasicSweeper.split_arguments([override], None)[0] if count <= MAX_JOBS else None
    except (HydraException, ValueError) as err:
        raise ConfigError(f"{override.input_line}: {one_line(err)}") from None
    if jobs is None:
        raise ConfigError(f"{override.input_line}: more than {MAX_JOBS} values; sweep fewer")
    return [line for (line,) in jobs]


def _check_group(parser: OverridesParser, loader: ConfigLoader, override: Override) -> None:
    """Refuse a value of a group override, every value of a sweep, that is not one of the group's options."""
    options = loader.get_group_options(override.key_or_group)
    if override.is_delete() or not options:
        return
    for line in _expand(override):
        value = _parse(parser, line).value()
        for option in value if isinstance(value, list) else [value]:
            if option is not None and option not in options:
                raise ConfigError(f"{override.key_or_group}={option!r} is unknown; allowed {', '.join(options)}")


def _compose(hydra: Hydra, config_name: str, overrides: list[str], mode: RunMode) -> DictConfig:
    """The config Hydra composes (a sweep's master config unchecked for sweeps, as Hydra's own get_mode does);
    a key or value the schema refuses is one line naming it (heural.config.schema_error)."""
    try:
        return hydra.compose_config(config_name, overrides, run_mode=mode,
                                    validate_sweep_overrides=mode == RunMode.RUN)
    except Exception as err:  # noqa: BLE001 - whatever composing the user's overrides raises is their input's fault
        raise composition_error(err) from None


def _check_output_folder(cfg: DictConfig, *keys: str) -> None:
    """Refuse a run's folder or a sweep job's (`keys` of the composed config, joined) that cannot be made or written.

    Hydra makes the folder with its parents, so its nearest existing ancestor (the folder
    itself when it exists) must be a folder in which this process can make a folder: that is
    tried, and undone, since only trying tells a read-only mount or a pseudo-filesystem
    from a writable folder when running as root. No new folder's name may be longer than the
    file system allows (a sweep's job folder is named by the job's overrides). Relative
    folders are relative to the working directory, as Hydra's (hydra.job.chdir is false).
    """
    key = "/".join(keys)
    HydraConfig.instance().set_config(cfg)
    try:
        folder = Path(*(str(OmegaConf.select(cfg, k, throw_on_missing=True)) for k in keys)).absolute()
    except OmegaConfBaseException as err:
        raise ConfigError(f"{key}: {one_line(err)}") from None
    try:
        existing = next(p for p in (folder, *folder.parents) if p.exists())
    except OSError as err:
        raise ConfigError(f"{key}={folder}: {err.strerror}") from None
    if not existing.is_dir():
        where = "is a file, not a folder" if existing == folder else f"{existing} is a file, so no folder can be made in it"
        raise ConfigError(f"{key}={folder}: {where}")
    longest = max(folder.relative_to(existing).parts, key=lambda name: len(os.fsencode(name)), default="")
    if len(os.fsencode(longest)) > os.pathconf(existing, "PC_NAME_MAX"):
        hint = ("; a job's folder is named by its overrides, and hydra.job.config.override_dirname.exclude_keys="
                "[...] leaves keys out" if len(keys) > 1 else "")
        raise ConfigError(f"{key}={folder}: the name {longest[:30]}... is longer than the file system allows "
                          f"({os.pathconf(existing, 'PC_NAME_MAX')} bytes){hint}")
    try:
        os.rmdir(tempfile.mkdtemp(prefix=".heural-", dir=existing))
    except OSError as err:
        raise ConfigError(f"{key}={folder}: cannot make a folder in {existing}: {err.strerror}") from None
