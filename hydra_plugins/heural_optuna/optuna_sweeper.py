"""`hydra/sweeper=optuna`: its config, in Hydra's ConfigStore, and the Sweeper Hydra instantiates from it.

The search itself (the study, the trials, the tables) is `_search.Search`, imported when the
sweeper is set up, so that Hydra's start, which imports this module for every run, imports
no Optuna.
"""

from dataclasses import dataclass, field
from typing import Any

from hydra.core.config_store import ConfigStore
from hydra.plugins.sweeper import Sweeper
from hydra.types import HydraContext, TaskFunction
from omegaconf import DictConfig

from heural.checks import integer, one_of

# What the task function returns for each trial (heural.sweep.search_trial).
OBJECTIVES = ("best_validation_cost",)


@dataclass
class OptunaSweeperConf:
    """The sweeper's keys (`hydra.sweeper.*`); conf/hparams_search/ sets them for each learner."""

    _target_: str = "hydra_plugins.heural_optuna.optuna_sweeper.OptunaSweeper"
    # The sampler's config reaches the search as it is, to be instantiated there with the seed of the study's
    # draw (heural_optuna._search.sampler_for), not as Hydra instantiates it.
    _recursive_: bool = False
    # What a trial returns and the study optimises: the learner's best validation cost (x 10^3).
    objective: str = "best_validation_cost"
    # minimize or maximize.
    direction: str = "minimize"
    # Trials the study ends with: a rerun in the same hydra.sweep.dir runs only those still to go.
    n_trials: int = 20
    # Trials asked at once and launched as one batch (side by side on hydra/launcher=joblib).
    n_jobs: int = 1
    # Optuna's sampler (any class of optuna.samplers, with its arguments); a resumed study's seed is offset.
    sampler: Any = field(default_factory=lambda: {"_target_": "optuna.samplers.TPESampler", "seed": None})
    # The study's name within its storage.
    study_name: str = "search"
    # An Optuna storage URL; null: the SQLite file study.db in hydra.sweep.dir.
    storage: str | None = None
    # The search space, key -> grammar (interval, tag(log, ...), int(interval), choice, range, or a fixed value).
    params: dict[str, str] | None = None


ConfigStore.instance().store(group="hydra/sweeper", name="optuna", node=OptunaSweeperConf, provider="heural")


class OptunaSweeper(Sweeper):
    """Hydra's side of the search: keeps the config until Hydra sets the sweeper up, then hands it to Search."""

    def __init__(self, **conf: Any) -> None:
        self.conf = conf
        self.search = None

    def setup(self, *, hydra_context: HydraContext, task_function: TaskFunction, config: DictConfig) -> None:
        from hydra_plugins.heural_optuna._search import Search

        self.search = Search(self.conf, hydra_context, task_function, config)

    def sweep(self, arguments: list[str]) -> None:
        self.search.run(arguments)


def check_settings(conf) -> None:
    """The sweeper's own keys in range, each refusal one line naming its `hydra.sweeper` key."""
    one_of(conf["objective"], "hydra.sweeper.objective", OBJECTIVES)
    one_of(conf["direction"], "hydra.sweeper.direction", ("minimize", "maximize"))
    integer(conf["n_trials"], "hydra.sweeper.n_trials", 1)
    integer(conf["n_jobs"], "hydra.sweeper.n_jobs", 1)
