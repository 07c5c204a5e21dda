"""The search: an Optuna study in the sweep's folder, asked for `n_jobs` trials at a time, told what each returned.

- **The study** is the SQLite file study.db in `hydra.sweep.dir` (or `hydra.sweeper.storage`).
  Its user attrs hold what it searches (the objective, the direction, the space, the fixed
  overrides); a rerun with the same command and folder resumes it, and one that searches
  anything else is refused in one line, since its values would not be comparable.
- **A resume** ends with exactly `n_trials` finished trials. A trial still running in the
  study when it is opened was stopped with its search: if its job had ended (its job.json
  says so, with the value), the study is told what it said; if not, the trial is marked
  failed, listed as interrupted (in the study's user attrs and in its job.json) and not
  counted, and a new trial takes its place. A trial whose job failed is counted: its parameters are an
  answer too, and counting it keeps a search that cannot succeed from running for ever.
- **A batch** is `n_jobs` trials asked at once and launched together, on whatever launcher
  is configured (basic: one after another; joblib: side by side); each job's number is its
  trial's number, so a job folder and a trial are named alike.
- **The tables**, trials.csv (number, state, value, duration, parameters, error) and
  best.yaml (the best trial, its value, its parameters and the overrides that rerun it), are
  written after every batch, so a kill loses no finished trial's row.
"""

import csv
import io
import logging
import math
import sys
from pathlib import Path

import numpy as np
import optuna
import yaml
from hydra.core.override_parser.overrides_parser import OverridesParser
from hydra.core.plugins import Plugins
from hydra.errors import HydraException
from hydra.utils import instantiate
from omegaconf import OmegaConf
from optuna.trial import TrialState

from heural.compose import one_line
from heural.errors import ConfigError
from heural.files import atomic_write_bytes
from heural.sweep import read_job, write_status
from hydra_plugins.heural_optuna._space import space_of
from hydra_plugins.heural_optuna.optuna_sweeper import check_settings

STUDY_FILE, TRIALS_FILE, BEST_FILE = "study.db", "trials.csv", "best.yaml"
# The study's user attrs: what it searches, and the numbers of the trials a kill interrupted.
SEARCH, INTERRUPTED = "search", "interrupted"
# A failed trial's user attr: why its job failed, when its job.json does not say.
ERROR = "error"
log = logging.getLogger(__name__)


class Search:
    """One `-m` run of the sweeper: its settings, Hydra's launcher, and the sweep's folder."""

    def __init__(self, conf: dict, hydra_context, task_function, config) -> None:
        self.conf, self.config = conf, config
        self.launcher = Plugins.instance().instantiate_launcher(hydra_context=hydra_context,
                                                                task_function=task_function, config=config)
        self.sweep_dir = Path(config.hydra.sweep.dir)

    def run(self, arguments: list[str]) -> None:
        """The search, a bad setting, space or study file refused in one line with exit code 2."""
        try:
            self._run(arguments)
        except ConfigError as err:
            print(f"error: {err}", file=sys.stderr)
            raise SystemExit(2) from None

    def _run(self, arguments: list[str]) -> None:
        check_settings(self.conf)
        params = [f"{key}={value}" for key, value in (self.conf["params"] or {}).items()]
        try:
            overrides = OverridesParser.create().parse_overrides([*params, *arguments])
        except HydraException as err:
            raise ConfigError(one_line(err)) from None
        space, fixed = space_of(overrides)
        if not space:
            raise ConfigError("the search searches no key: every trial would be the same run; give a key of "
                              "hydra.sweeper.params or of the command line an interval(...) or a choice(...)")
        self.sweep_dir.mkdir(parents=True, exist_ok=True)
        OmegaConf.save(self.config, self.sweep_dir / "multirun.yaml")
        study = self._study({"objective": self.conf["objective"], "direction": self.conf["direction"],
                             "space": {key: d.describe() for key, d in space.items()}, "fixed": sorted(fixed)})
        self._settle_stale(study)
        distributions = {key: d.distribution() for key, d in space.items()}
        n_trials, n_jobs = self.conf["n_trials"], self.conf["n_jobs"]
        while (to_go := n_trials - len(counted(study))) > 0:
            trials = [study.ask(distributions) for _ in range(min(n_jobs, to_go))]
            batch = [[*fixed, *(f"{key}={shown(value)}" for key, value in trial.params.items())] for trial in trials]
            returns = self.launcher.launch(batch, initial_job_idx=trials[0].number)
            for trial, ret in zip(trials, returns):
                value, error = outcome(ret, read_job(Path(ret.hydra_cfg.hydra.runtime.output_dir)))
                if value is None:
                    trial.set_user_attr(ERROR, error)
                    study.tell(trial, state=TrialState.FAIL)
                    log.warning(f"trial {trial.number} failed: {error}")
                else:
                    study.tell(trial, value)
            write_tables(study, list(space), n_trials, self.sweep_dir)
        write_tables(study, list(space), n_trials, self.sweep_dir)
        log.info(summary_line(study, n_trials))

    def _study(self, searches: dict) -> optuna.Study:
        """The sweep folder's study, made if new; one that searches anything other than `searches` is refused."""
        path = self.sweep_dir / STUDY_FILE
        storage = self.conf["storage"] or f"sqlite:///{path}"
        name = self.conf["study_name"]
        try:
            if name in optuna.get_all_study_names(storage):
                study = optuna.load_study(study_name=name, storage=storage)
                refuse_other(study, searches, self.conf["storage"] or str(path))
                study.sampler = sampler_for(self.conf["sampler"], len(study.trials))
                log.info(f"study {name} ({self.conf['storage'] or path}): resumed, "
                         f"{len(counted(study))} of {self.conf['n_trials']} trials done")
                return study
            study = optuna.create_study(study_name=name, storage=storage, sampler=sampler_for(self.conf["sampler"], 0),
                                        direction=self.conf["direction"])
        except ConfigError:
            raise
        except Exception as err:  # noqa: BLE001 - whatever a storage that is not a study raises is the file's fault
            raise ConfigError(f"{self.conf['storage'] or path}: not an Optuna study ({one_line(err)}); "
                              "give a new hydra.sweep.dir") from None
        study.set_user_attr(SEARCH, searches)
        study.set_user_attr(INTERRUPTED, [])
        log.info(f"study {name} ({self.conf['storage'] or path}): new, {self.conf['n_trials']} trials")
        return study

    def _settle_stale(self, study: optuna.Study) -> None:
        """Tell the study how the trials a kill left running ended: as their job.json says, or interrupted."""
        stale = [t.number for t in study.get_trials(deepcopy=False, states=(TrialState.RUNNING, TrialState.WAITING))]
        folders = job_folders(self.sweep_dir)
        interrupted = []
        for number in stale:
            job = read_job(folders[number]) if number in folders else None
            if job is not None and job["status"] == "ok" and job["value"] is not None:
                study.tell(number, job["value"])
                continue
            study.tell(number, state=TrialState.FAIL)
            if job is None:
                interrupted.append(number)
                if number in folders:
                    write_status(folders[number], "interrupted", 0.0, "killed while running; a later trial replaces it")
        if interrupted:
            study.set_user_attr(INTERRUPTED, [*study.user_attrs.get(INTERRUPTED, []), *interrupted])
        if stale:
            log.info(f"trials {', '.join(map(str, stale))} were running when the search stopped: "
                     f"{len(stale) - len(interrupted)} had ended, told as their job.json says; "
                     f"{len(interrupted)} interrupted, run again as new trials")


def refuse_other(study: optuna.Study, searches: dict, where: str) -> None:
    """Refuse a study whose stored search differs from `searches`, in one line naming the first difference."""
    saved = study.user_attrs.get(SEARCH)
    if saved == searches:
        return
    if saved is None:
        raise ConfigError(f"{where}: holds a study heural did not make; give a new hydra.sweep.dir")
    for part in ("objective", "direction"):
        if saved[part] != searches[part]:
            differs = f"{part} {saved[part]} there, {searches[part]} here"
            break
    else:
        keys = sorted(saved["space"].keys() | searches["space"].keys())
        spaces = [f"{k}: {saved['space'].get(k, 'not searched')} there, {searches['space'].get(k, 'not searched')} here"
                  for k in keys if saved["space"].get(k) != searches["space"].get(k)]
        fixed = [f"{line} there only" for line in saved["fixed"] if line not in searches["fixed"]] + \
                [f"{line} here only" for line in searches["fixed"] if line not in saved["fixed"]]
        differs = "; ".join([*spaces, *fixed][:3])
    raise ConfigError(f"{where}: holds a study of another search ({differs}); rerun the search's own command "
                      "to resume it, or give a new hydra.sweep.dir")


def sampler_for(conf, held: int):
    """The sampler of a study that holds `held` trials, its seed (if it has one) drawn from (seed, held).

    A sampler's draws follow its seed alone: resumed with the seed it started with, a search's
    random startup trials would be its first trials again (TPE's first `n_startup_trials` are
    random). Seeded by (seed, held), a resumed search draws new points, and the same command still
    gives the same trials. A new study (held 0) keeps the seed as given.
    """
    params = OmegaConf.to_container(conf, resolve=True) if OmegaConf.is_config(conf) else dict(conf)
    if held and params.get("seed") is not None:
        params["seed"] = int(np.random.SeedSequence((params["seed"], held)).generate_state(1)[0])
    return instantiate(params)


def counted(study: optuna.Study) -> list:
    """The finished trials that count towards n_trials: all but the interrupted ones."""
    interrupted = set(study.user_attrs.get(INTERRUPTED, []))
    return [t for t in study.get_trials(deepcopy=False) if t.state.is_finished() and t.number not in interrupted]


def outcome(ret, job: dict | None) -> tuple[float | None, str | None]:
    """(the trial's value, None), or (None, why its job failed): its own error (its `job` status), or what it
    returned."""
    try:
        value = ret.return_value
    except Exception as err:  # noqa: BLE001 - a job that raised is a failed trial, whatever it raised
        return None, f"{type(err).__name__}: {one_line(err)}"
    if isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value):
        return float(value), None
    return None, job["error"] if job and job["error"] else f"the job returned {value!r}, not a finite number"


def shown(value) -> str:
    """A drawn value as an override's value: a float in full (repr), anything else as it is."""
    return repr(value) if isinstance(value, float) else str(value)


def job_folders(sweep_dir: Path) -> dict[int, Path]:
    """The sweep's job folders by job number, as Hydra wrote it in each job's .hydra/hydra.yaml at its start."""
    found = {}
    for path in sweep_dir.glob("*/.hydra/hydra.yaml"):
        number = OmegaConf.select(OmegaConf.load(path), "hydra.job.num")
        if isinstance(number, int):
            found[number] = path.parent.parent
    return found


def write_tables(study: optuna.Study, keys: list[str], n_trials: int, sweep_dir: Path) -> None:
    """trials.csv, one row per trial, and best.yaml, once a trial is complete (module docstring)."""
    interrupted = set(study.user_attrs.get(INTERRUPTED, []))
    jobs = {number: read_job(folder) or {} for number, folder in job_folders(sweep_dir).items()}
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(["number", "state", "value", "seconds", *keys, "error"])
    for t in study.get_trials(deepcopy=False):
        job = jobs.get(t.number, {})
        # The job's own time (job.json): a batch's trials are asked together, so the time from ask to tell
        # is the batch's.
        error = "interrupted: killed while running" if t.number in interrupted else \
            t.user_attrs.get(ERROR) or job.get("error") or ""
        writer.writerow([t.number, t.state.name, "" if t.value is None else t.value, job.get("seconds", ""),
                         *(t.params.get(key, "") for key in keys), error])
    atomic_write_bytes(sweep_dir / TRIALS_FILE, buffer.getvalue())
    complete = study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))
    if not complete:
        return
    best = study.best_trial
    summary = {"objective": study.user_attrs[SEARCH]["objective"], "direction": study.direction.name.lower(),
               "best_trial": best.number, "best_value": best.value,
               "best_params": {key: typed(value) for key, value in best.params.items()},
               "overrides": " ".join(f"{key}={shown(value)}" for key, value in best.params.items()),
               "complete": len(complete), "counted": len(counted(study)), "n_trials": n_trials}
    atomic_write_bytes(sweep_dir / BEST_FILE, yaml.safe_dump(summary, sort_keys=False, width=10**6))


def summary_line(study: optuna.Study, n_trials: int) -> str:
    """How far the search is, and its best trial."""
    done = f"search: {len(counted(study))} of {n_trials} trials done"
    if not study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,)):
        return f"{done}, none complete"
    best = study.best_trial
    return f"{done}; best: trial {best.number}, {best.value:.4f}, " + \
        " ".join(f"{key}={shown(value)}" for key, value in best.params.items())


def typed(value):
    """A categorical value (kept as the grammar's string) as YAML reads it, so best.yaml shows 128, not '128'."""
    return yaml.safe_load(value) if isinstance(value, str) else value
