"""The command line of `python -m heural.run`, checked before Hydra runs it.

Hydra reports a bad command line in several lines with exit code 1, and an output folder it
cannot write with a traceback; bad input must be one line and exit code 2. So
`check_command_line` reads the command line as `@hydra.main` in heural/run.py will, through
Hydra's public API: Hydra's options (read by a parser of the same options, `Options`), the
compose API on the same configs (the packaged ones, or --config-path, with --config-dir and
--config-name), Hydra's override parser, and the configured sweeper's reading of each override
(heural.sweepers: for the basic sweeper `a,b`, `choice`, `range` over ints or floats, `glob`
over a group's options, `sort`, `shuffle`, quoted values, `~group`, `+key`, `++key`, and the
sweeper's own `hydra.sweeper.params`; for hydra/sweeper=optuna, a search, also `interval`,
`tag(log, ...)` and `int(interval(...))`, whose jobs are checked at both ends). It then refuses,
each with one line:

- a deletion of a key (`~fleet`): the run's schema needs every key (a group may be deleted,
  `~experiment`; a group the run needs is then missing, which the schema reports);
- a value of a group override that is not one of the group's options (`dataset=...`,
  `hydra/launcher=...`), every value of a sweep included;
- a sweep without `-m`, a sweep over Hydra's own settings, a sweep the configured sweeper
  cannot read (the basic sweeper cannot enumerate `interval`), a sweeper heural has no rule
  for, a sweep that expands to no value, and one of more than MAX_JOBS jobs;
- a config that does not compose: the sweep's master config, then one job for every value
  of every swept key (the others at their first value; of a range, its first and last),
  which catches misspelt keys, bad types and missing options, and each of those jobs'
  values as the schema's dataclasses check them (heural.config.checked: ranges, unknown
  and added keys). Jobs that differ from the first in two swept keys at once are composed
  and checked by Hydra and the job only;
- a run's or sweep's folder (`hydra.run.dir`, `hydra.sweep.dir` with the longest job
  folder name in it) that cannot be made or written, before Hydra opens its log there.

Hydra's own --help, --hydra-help, --cfg, --info, --version and --shell-completion are left to
`@hydra.main`; the check only refuses their bad overrides first.
"""

import argparse
import os
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

from hydra.core.config_loader import ConfigLoader
from hydra.core.hydra_config import HydraConfig
from hydra.core.object_type import ObjectType
from hydra.core.override_parser.overrides_parser import OverridesParser
from hydra.core.override_parser.types import Glob, Override, RangeSweep
from hydra.errors import HydraException
from hydra.types import RunMode
from omegaconf import DictConfig

from heural.compose import CONF_SEARCH_PATH, CONFIG_NAME, composition_error, hydra_on, one_line, search_path
from heural.config import checked
from heural.errors import ConfigError
from heural.output_folder import check_output_folder
from heural.sweepers import MAX_JOBS, SweepRule, listed, rule_of


class Options(argparse.ArgumentParser):
    """The options `@hydra.main` takes (Hydra 1.3's), with the same names, choices and arity, so that a command
    line Hydra accepts passes; a usage error is a one-line ConfigError instead of argparse's exit."""

    def __init__(self):
        super().__init__(add_help=False, prog="python -m heural.run")
        for names in (("--help", "-h"), ("--hydra-help",), ("--version",), ("--resolve",), ("--run", "-r"),
                      ("--multirun", "-m"), ("--shell-completion", "-sc")):
            self.add_argument(*names, action="store_true")
        self.add_argument("overrides", nargs="*")
        self.add_argument("--cfg", "-c", choices=["job", "hydra", "all"])
        self.add_argument("--package", "-p")
        for names in (("--config-path", "-cp"), ("--config-name", "-cn"), ("--config-dir", "-cd"),
                      ("--experimental-rerun",)):
            self.add_argument(*names)
        self.add_argument("--info", "-i", nargs="?", const="all",
                          choices=["all", "config", "defaults", "defaults-tree", "plugins", "searchpath"])

    def error(self, message: str):
        if message.startswith("unrecognized arguments"):
            # Hydra's parser takes the overrides in one run: options such as -m go before or after all of them.
            message += "; put Hydra's options (-m, --cfg, ...) before the overrides"
        raise ConfigError(f"{message} (see --help)")


def check_command_line(argv: list[str]) -> None:
    """Refuse a bad `python -m heural.run` command line with a one-line ConfigError (see the module docstring)."""
    args = _arguments(argv)
    if args.version or args.shell_completion:
        return
    if args.experimental_rerun is not None:
        if not Path(args.experimental_rerun).is_file():
            raise ConfigError(f"--experimental-rerun {args.experimental_rerun}: file not found")
        return
    with _session(args.config_path, args.config_dir, args.config_name or CONFIG_NAME, args.overrides) as session:
        _check(session, args)


def compose_run(overrides: list[str]) -> DictConfig:
    """The config of one run with `overrides` (its `hydra` node included), checked as the command line is.

    For the tools that take a run's overrides after their own arguments (heural.agreement).
    """
    with _session(None, None, CONFIG_NAME, overrides) as session:
        _no_sweep(session.parsed(overrides))
        return session.compose(overrides, RunMode.RUN)


def _arguments(argv: list[str]) -> argparse.Namespace:
    args = Options().parse_args(argv)
    commands = args.run + args.multirun + (args.cfg is not None) + (args.info is not None) + args.shell_completion
    if commands > 1:
        raise ConfigError("only one of --run, --multirun, --cfg, --info and --shell-completion can be given")
    if args.resolve and args.cfg is None and not args.help:
        raise ConfigError("--resolve goes with --cfg or --help")
    return args


@dataclass
class _Session:
    """The check's Hydra: its config loader, the primary config, and the command line's overrides (for the
    search path they and --config-dir make)."""

    loader: ConfigLoader
    config_name: str
    config_dir: str | None
    overrides: list[str]
    # The options of each group asked for so far: listing them composes the search path anew.
    known: dict[str, list[str]] = field(default_factory=dict)

    def lines(self, overrides: list[str]) -> list[str]:
        """`overrides` as Hydra composes them: with --config-dir in the search path."""
        return search_path(self.loader, self.config_name, self.config_dir, overrides)

    def options(self, group: str) -> list[str]:
        """The options of a config group on the command line's search path (none if it is not a group)."""
        if group not in self.known:
            self.known[group] = self.loader.get_group_options(group, ObjectType.CONFIG, self.config_name,
                                                              self.lines(self.overrides))
        return self.known[group]

    def parsed(self, lines: list[str]) -> list[Override]:
        """The parsed overrides, every value of every group override (sweeps included) one of the group's options."""
        parser = OverridesParser.create()
        overrides = [_parse(parser, line) for line in lines]
        for override in overrides:
            options = self.options(override.key_or_group)
            if override.is_delete() and not options:
                raise ConfigError(f"{override.input_line}: a key cannot be deleted, the run needs each of its keys; "
                                  f"set {override.key_or_group}=VALUE instead")
            if options and not override.is_delete() and (not override.is_sweep_override() or override.is_discrete_sweep()):
                _check_group(parser, override, options)
        return overrides

    def compose(self, overrides: list[str], mode: RunMode) -> DictConfig:
        """The config Hydra composes (a sweep's master config unchecked for sweeps, as Hydra's own get_mode does);
        a key or value the schema refuses is one line naming it (heural.compose.schema_error)."""
        try:
            return self.loader.load_configuration(self.config_name, self.lines(overrides), run_mode=mode,
                                                  validate_sweep_overrides=mode == RunMode.RUN)
        except Exception as err:  # noqa: BLE001 - whatever composing the user's overrides raises is their input's fault
            raise composition_error(err) from None

    def checked(self, job: DictConfig) -> None:
        """The job's values as its schema checks them, the baselines read from the job's own search path."""
        HydraConfig.instance().set_config(job)
        checked(job)

    def values(self, rule: SweepRule, override: Override) -> list[str]:
        """The values the configured sweeper's `rule` gives the override's key."""
        glob = isinstance(override.value(), Glob)
        return rule.values(override, self.options(override.key_or_group) if glob else [])


@contextmanager
def _session(config_path: str | None, config_dir: str | None, config_name: str, overrides: list[str]):
    """The check's Hydra, on the configs `@hydra.main` reads: the packaged ones, or --config-path (a relative
    one is relative to the folder of heural/run.py, which is this file's); Hydra's state is left as it was."""
    path = config_path or CONF_SEARCH_PATH
    if not (os.path.isabs(path) or path.startswith("pkg://")):
        path = os.path.normpath(os.path.join(os.path.dirname(os.path.realpath(__file__)), path))
    running = HydraConfig.instance().cfg
    try:
        with hydra_on(path) as loader:
            yield _Session(loader, config_name, config_dir, overrides)
    finally:
        HydraConfig.instance().cfg = running


def _no_sweep(overrides: list[Override]) -> None:
    """Refuse a sweep in a single run in one line (Hydra's own message takes five)."""
    sweep = next((o for o in overrides if o.is_sweep_override()), None)
    if sweep is not None:
        raise ConfigError(f"{sweep.input_line}: a sweep needs -m (--multirun); a list is written key=[a,b], "
                          f"and a string with a comma is quoted, key='a,b'")


def _check(session: _Session, args: argparse.Namespace) -> None:
    overrides = session.parsed(args.overrides)
    shows = args.cfg is not None or args.info is not None or args.help or args.hydra_help
    if not args.multirun and not any(o.is_sweep_override() for o in overrides):
        # A single run, unless its config asks for a sweep (hydra.mode: MULTIRUN).
        job = session.compose(args.overrides, RunMode.RUN)
        if shows or job.hydra.mode != RunMode.MULTIRUN:
            if not shows:
                session.checked(job)
                check_output_folder(job, "hydra.run.dir")
            return
    master = session.compose(args.overrides, RunMode.MULTIRUN)
    if shows or not (args.multirun or master.hydra.mode == RunMode.MULTIRUN):
        _no_sweep(overrides)
    for override in overrides:
        if override.is_hydra_override() and override.is_sweep_override():
            raise ConfigError(f"{override.input_line}: Hydra's own settings cannot be swept; sweep heural's keys and groups")
    rule = rule_of(master.hydra.sweeper)
    params = session.parsed([f"{key}={value}" for key, value in (master.hydra.sweeper.params or {}).items()])
    task = [o for o in overrides if not o.is_hydra_override()]
    # Key by key, as Hydra's sweepers read them: the sweeper's params first, a later override of a key wins.
    swept = {o.get_key_element(): (o, session.values(rule, o)) for o in [*params, *task]}
    for override, values in swept.values():
        if not values:
            raise ConfigError(f"{override.input_line}: expands to no value, so the sweep would run no job")
    jobs = rule.jobs(master.hydra.sweeper, [values for _, values in swept.values()])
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
    configs = [session.compose([*hydra_lines, *job], RunMode.RUN) for job in variants]
    last = configs[variants.index(longest)]
    # Before the checks: HydraConfig makes the hydra node it is given read-only.
    last.hydra.job.num = jobs - 1
    for job in configs:
        session.checked(job)
    check_output_folder(master, "hydra.sweep.dir")
    check_output_folder(last, "hydra.sweep.dir", "hydra.sweep.subdir")


def _parse(parser: OverridesParser, line: str) -> Override:
    try:
        (override,) = parser.parse_overrides([line])
    except HydraException as err:
        raise ConfigError(f"override {line!r}: {one_line(err)}") from None
    return override


def _check_group(parser: OverridesParser, override: Override, options: list[str]) -> None:
    """Refuse a value of a group override, every value of a sweep, that is not one of the group's `options`."""
    for line in listed(override, options):
        value = _parse(parser, line).value()
        for option in value if isinstance(value, list) else [value]:
            if option is not None and option not in options:
                raise ConfigError(f"{override.key_or_group}={option!r} is unknown; allowed {', '.join(options)}")
