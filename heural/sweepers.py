"""What each Hydra sweeper makes of a sweep override, for the command-line check (heural.cli).

The check composes a job for the values each swept key can take, so it needs the configured
sweeper's reading of the override grammar: the basic sweeper lists every value of `a,b`,
`choice`, `range`, `glob`, `sort` and `shuffle` and launches every combination, and cannot
list `interval`; a sweeper that searches (Optuna's, with `interval(...)` and `tag(...)`)
reads more forms and launches as many trials as it is told (heural's own, `hydra/sweeper=optuna`:
its jobs are checked at each end of every interval and at every choice). The composed
`hydra.sweeper._target_` says which sweeper runs; RULES maps each `hydra/sweeper` option heural
knows to its rule, and is the one place where another sweeper's rule plugs in.
"""

import itertools
import math
from typing import Protocol

from hydra.core.config_store import ConfigStore
from hydra.core.override_parser.types import Glob, Override, RangeSweep
from hydra.errors import HydraException
from omegaconf import DictConfig

from heural.compose import one_line
from heural.errors import ConfigError
from hydra_plugins.heural_optuna._space import dimension
from hydra_plugins.heural_optuna.optuna_sweeper import check_settings

# More jobs than this is a slip (range(0, 10**6)), not an experiment: Hydra composes every
# job's config before it launches the first, about 0.1 s each here, and the paper's largest
# sweep has 8 jobs.
MAX_JOBS = 10_000


class SweepRule(Protocol):
    """A sweeper's reading of the sweep overrides."""

    def values(self, override: Override, options: list[str]) -> list[str]:
        """`key=value` for each value the sweeper may give the override's key (one for a plain override),
        refusing a form the sweeper cannot read; `options` are the group's options, for `glob`."""

    def jobs(self, sweeper: DictConfig, values: list[list[str]]) -> int:
        """How many jobs the sweep launches, given each swept key's values."""


def listed(override: Override, options: list[str]) -> list[str]:
    """The values of an enumerable override (a plain value, a list, `choice`, `range`, `glob` over `options`,
    `sort`, `shuffle`) as `key=value` lines, as Hydra's grammar lists them."""
    key = override.get_key_element()
    if not override.is_sweep_override():
        return [f"{key}={override.get_value_element_as_str()}"]
    sweep = override.value()
    if isinstance(sweep, Glob):
        return [f"{key}={name}" for name in sweep.filter(options)]
    try:
        # A range is counted before it is listed (a shuffle lists it whole), so that range(0, 10**12) is refused.
        count = sum(1 for _ in itertools.islice(sweep.range(), MAX_JOBS + 1)) if isinstance(sweep, RangeSweep) else 0
        values = list(override.sweep_string_iterator()) if count <= MAX_JOBS else []
    except (HydraException, ValueError) as err:
        raise ConfigError(f"{override.input_line}: {one_line(err)}") from None
    if count > MAX_JOBS or len(values) > MAX_JOBS:
        raise ConfigError(f"{override.input_line}: more than {MAX_JOBS} values; sweep fewer")
    return [f"{key}={value}" for value in values]


class BasicRule:
    """Hydra's basic sweeper: every combination of every listed value, one job each."""

    def values(self, override: Override, options: list[str]) -> list[str]:
        if override.is_sweep_override() and not override.is_discrete_sweep():
            raise ConfigError(f"{override.input_line}: the basic sweeper runs a list of jobs and cannot enumerate "
                              f"{override.value_type.name.split('_')[0].lower()}(...); give the values, "
                              f"or choice(...) or range(start, stop, step)")
        return listed(override, options)

    def jobs(self, sweeper: DictConfig, values: list[list[str]]) -> int:
        return math.prod(len(v) for v in values)


class SearchRule:
    """heural's Optuna sweeper: a searched key stands for its interval's two ends or its choices, a plain
    override for its value, and the search launches `n_trials` jobs."""

    def values(self, override: Override, options: list[str]) -> list[str]:
        searched = dimension(override)
        return searched.endpoints() if searched is not None else listed(override, options)

    def jobs(self, sweeper: DictConfig, values: list[list[str]]) -> int:
        check_settings(sweeper)
        return sweeper.n_trials


# By the hydra/sweeper option that configures the sweeper.
RULES: dict[str, SweepRule] = {"basic": BasicRule(), "optuna": SearchRule()}


def rule_of(sweeper: DictConfig) -> SweepRule:
    """The rule of the composed `hydra.sweeper`: that of the RULES option with its `_target_`.

    The target decides, not the option's name, so that a user's option extending one of these
    (its own batch size, say) reads the grammar as the sweeper it runs.
    """
    store = ConfigStore.instance()
    installed = {name.removesuffix(".yaml") for name in store.list("hydra/sweeper")}
    for option, rule in RULES.items():
        if option in installed and store.load(f"hydra/sweeper/{option}.yaml").node._target_ == sweeper._target_:
            return rule
    known = ", ".join(option for option in RULES if option in installed)
    raise ConfigError(f"hydra.sweeper._target_={sweeper._target_}: heural's check reads the sweeps of the "
                      f"hydra/sweeper options {known} only (heural/sweepers.py RULES)")
