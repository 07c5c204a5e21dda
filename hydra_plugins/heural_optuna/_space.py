"""The search space: Hydra's sweep grammar, read as Hydra's Optuna sweeper reads it, as Optuna distributions.

| override | dimension |
|---|---|
| `key=interval(a,b)` | a float uniform in [a, b] |
| `key=tag(log, interval(a,b))` | a float log-uniform in [a, b] (a > 0) |
| `key=int(interval(a,b))` | an integer uniform in [a, b]; with `tag(log, ...)`, log-uniform |
| `key=choice(x,y,...)`, `key=x,y`, `key=range(a,b[,step])` | categorical over its values, in the order given |
| `key=value` | fixed: every trial gets it |

Each dimension is checked here, so that the command-line check (heural.sweepers) and the
sweeper refuse the same values with the same line; a categorical value is kept as the string
Hydra's grammar writes it, so that a trial's override reads back as the value it was drawn as.
This module imports no Optuna (the command-line check reads it before anything heavy loads);
`Dimension.distribution` does, when a study is made.
"""

from dataclasses import dataclass

from hydra.core.override_parser.types import Glob, IntervalSweep, Override
from hydra.errors import HydraException

from heural.errors import ConfigError

# The one tag the grammar's intervals may carry.
LOG = "log"


@dataclass(frozen=True)
class Dimension:
    """One searched key: `kind` float, int or categorical; an interval's `low`, `high` and `log`, or the `choices`."""

    key: str
    kind: str
    low: float | int | None = None
    high: float | int | None = None
    log: bool = False
    choices: tuple[str, ...] = ()

    def describe(self) -> str:
        """The dimension in the grammar's own words, as the study stores it and a refusal names it."""
        if self.kind == "categorical":
            return f"choice({','.join(self.choices)})"
        interval = f"interval({self.low},{self.high})"
        interval = f"int({interval})" if self.kind == "int" else interval
        return f"tag(log,{interval})" if self.log else interval

    def endpoints(self) -> list[str]:
        """`key=value` lines that stand for the dimension's values when a job's config is checked: an
        interval's two ends, every choice."""
        values = self.choices if self.kind == "categorical" else (self.low, self.high)
        return [f"{self.key}={value}" for value in values]

    def distribution(self):
        """The Optuna distribution trials are drawn from."""
        from optuna.distributions import CategoricalDistribution, FloatDistribution, IntDistribution

        if self.kind == "categorical":
            return CategoricalDistribution(self.choices)
        kind = IntDistribution if self.kind == "int" else FloatDistribution
        return kind(self.low, self.high, log=self.log)


def dimension(override: Override) -> Dimension | None:
    """The dimension a sweep override searches (None for a plain value), refusing a form or value the
    search cannot draw from with a one-line ConfigError."""
    if not override.is_sweep_override():
        return None
    key, sweep, line = override.get_key_element(), override.value(), override.input_line
    if isinstance(sweep, Glob):
        raise ConfigError(f"{line}: a search draws from choice(...), range(...) or interval(...), not glob(...)")
    tags = set(getattr(sweep, "tags", ()) or ())
    if tags - {LOG} or (tags and not isinstance(sweep, IntervalSweep)):
        raise ConfigError(f"{line}: the one tag a search reads is tag(log, interval(a,b)); "
                          f"got tag({','.join(sorted(tags))}) on {override.value_type.name.split('_')[0].lower()}(...)")
    if not isinstance(sweep, IntervalSweep):
        try:
            choices = tuple(override.sweep_string_iterator())
        except (HydraException, ValueError) as err:
            raise ConfigError(f"{line}: {err}") from None
        if not choices:
            raise ConfigError(f"{line}: expands to no value, so the search has nothing to draw")
        if len(set(choices)) < len(choices):
            raise ConfigError(f"{line}: a value is given twice; give each choice once")
        return Dimension(key, "categorical", choices=choices)
    low, high, log = sweep.start, sweep.end, LOG in tags
    kind = "int" if isinstance(low, int) and isinstance(high, int) else "float"
    if not low < high:
        raise ConfigError(f"{line}: the interval's start must be below its end, got {low} and {high}")
    if log and low <= 0:
        raise ConfigError(f"{line}: a log interval needs a start > 0, got {low}")
    return Dimension(key, kind, low, high, log)


def space_of(overrides: list[Override]) -> tuple[dict[str, Dimension], list[str]]:
    """The searched dimensions by key, and the fixed overrides' lines, key by key: a later override of a key
    wins (in the first one's place), as the sweeper reads `hydra.sweeper.params` and then the command line."""
    by_key: dict[str, Override] = {}
    for override in overrides:
        by_key[override.get_key_element()] = override
    space, fixed = {}, []
    for key, override in by_key.items():
        found = dimension(override)
        if found is None:
            fixed.append(override.input_line)
        else:
            space[key] = found
    return space, fixed
