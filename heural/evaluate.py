"""The evaluation protocol: every policy on the fixed test sets, into eval.parquet (docs/model.md, The evaluation protocol).

A test set is `eval.lists` task lists drawn from one dataset config with seeds that no
training or validation list uses, so every run, of any policy, sees the same lists. Each
(policy, test set, list) is one episode and one row of eval.parquet; the run's own policy
also records its first `eval.record` lists of each test set to MCAP, and the independent
validator checks each recording. Its progress is one log line per test list (heural.progress).
Each episode's row is kept as it ends, so a killed evaluation continues with resume=true where it
stopped (heural.finished_episodes).

Each row names its stream (`stream`: "sealed", "development" or eval.test_seed's number), so a
figure from the development set is never read as a test result. A session that makes choices
sets HEURAL_DEVELOPMENT_ONLY=1 (the test suite does, tests/conftest.py): any evaluation on the
sealed stream is then refused, so no choice can be measured on it by accident.
"""

import logging
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from heural.build import Run, list_seed
from heural.config import load_option
from heural.files import atomic_write
from heural.finished_episodes import FinishedEpisodes
from heural.errors import ConfigError
from heural.planning.validator import validate_episode
from heural.policies import Policy
from heural.policies.base import TrainedOn
from heural.policies.episode import run_episode
from heural.progress import Progress
from heural.record import EpisodeWriter, Recorder, load_episode
from heural.schema import SEALED_STREAM, evaluated_stream
from heural.sim.world.datasets import Dataset, generate
from heural.sim.setup import Setup

log = logging.getLogger(__name__)
# The environment variable that, set to 1, refuses the sealed stream (module docstring).
DEVELOPMENT_ONLY = "HEURAL_DEVELOPMENT_ONLY"


@dataclass(frozen=True, eq=False)
class EvalSet:
    """A named test set ("similar", ...) of task lists drawn from the dataset config `source`."""

    name: str
    source: str
    lists: list[Dataset]


def eval_sets(run: Run) -> list[EvalSet]:
    """The fixed test sets for the run's training distribution (eval.test_sets), only those eval.sets names if any.

    With `dataset.file` set, the run is evaluated on that task list alone (test set "file").
    """
    config, setup = run.config, run.setup
    trained_on = config.dataset
    if trained_on.file is not None:
        source = Path(trained_on.file).stem
        return [EvalSet("file", source, [generate(trained_on, setup.n_tasks, setup.layout, setup.fleet,
                                                  config.charging, 0)])]
    by_training = config.eval.test_sets
    if trained_on.name not in by_training:
        raise ConfigError(f"eval.test_sets has no entry for dataset {trained_on.name!r}; it has {', '.join(by_training)}")
    word, _ = evaluated_stream(config.eval)
    refuse_sealed(word)
    named = by_training[trained_on.name]
    unknown = [name for name in config.eval.sets if name not in named]
    if unknown:
        raise ConfigError(f"eval.sets: {', '.join(unknown)} is not a test set of dataset {trained_on.name!r}; "
                          f"it has {', '.join(named)}")
    sets = []
    for name, source in named.items():
        if config.eval.sets and name not in config.eval.sets:
            continue
        dataset = load_option("dataset", source)
        lists = [generate(dataset, setup.n_tasks, setup.layout, setup.fleet, config.charging,
                          list_seed(word, source, i)) for i in range(config.eval.lists)]
        sets.append(EvalSet(name, source, lists))
    return sets


def refuse_sealed(test_seed: int) -> None:
    """Refuse the sealed stream when HEURAL_DEVELOPMENT_ONLY=1 (module docstring); heural.job asks before
    training too, once the config's own checks have passed."""
    if test_seed == SEALED_STREAM and os.environ.get(DEVELOPMENT_ONLY) == "1":
        raise ConfigError(f"{DEVELOPMENT_ONLY}=1 refuses the sealed test stream (eval.test_seed={SEALED_STREAM}): "
                          "evaluate on the development set with eval=development")


def episode_header(run: Run, policy: str) -> dict:
    """The /episode message: the config and the floor, so a recording replays on its own."""
    grid, layout = run.setup.layout.grid, run.setup.layout
    ys, xs = np.nonzero(~grid.passable)
    xy = grid.xy
    stations = None
    if layout.has_stations:
        stations = {"origins": xy[layout.origins].tolist(), "destinations": xy[layout.destinations].tolist()}
    return dict(config=run.composed, seed=run.config.seed, policy=policy, layout=layout.name,
                width=grid.width, height=grid.height, obstacles=np.stack([xs, ys], 1).tolist(),
                docks=xy[layout.docks].tolist(), stations=stations)


def evaluate(run: Run, policies: dict[str, Policy], out_dir: Path, record_policy: str) -> pd.DataFrame:
    """Run every policy on every test list; record `record_policy`'s first lists; write eval.parquet.

    Each episode's row is kept as it ends (heural.finished_episodes); with resume=true, the episodes a
    stopped evaluation of the same config finished are taken from there instead of played again."""
    out_dir = Path(out_dir)
    tests = eval_sets(run)
    # Each episode with its key (heural.finished_episodes.key: policy, test set, list).
    plan = [((name, test.name, i), test, i, dataset, policy) for test in tests for i, dataset in enumerate(test.lists)
            for name, policy in policies.items()]
    with FinishedEpisodes(out_dir, run.composed, run.config.resume) as finished:
        kept = sum(key in finished.rows for key, *_ in plan)
        if kept:
            log.info(f"resume=true: {kept} of {len(plan)} episodes finished before, from {finished.path.name}")
        with Progress(log, "evaluation", len(plan), every=len(policies), start=kept) as progress:
            for key, test, i, dataset, policy in plan:
                if key not in finished.rows:
                    finished.add(_evaluate_one(run, policy, key[0], test, i, dataset, out_dir, record_policy))
                    progress.advance(test_set=f"{test.name} {i}", policy=key[0])
        frame = pd.DataFrame([finished.rows[key] for key, *_ in plan])
        write_parquet_atomically(frame, out_dir / "eval.parquet")
        finished.done()
    return frame


def _evaluate_one(run: Run, policy: Policy, name: str, test: EvalSet, i: int, dataset: Dataset,
                  out_dir: Path, record_policy: str) -> dict:
    """eval.parquet's row of one episode: `policy` on list i of `test`, recorded if it is the run's own."""
    config, setup = run.config, run.setup
    policy.reset(config.seed)
    path = None
    if name == record_policy and i < config.eval.record:
        path = episode_path(out_dir, name, test.source, i)
        with EpisodeWriter(path, max_bytes=config.eval.max_record_mb * 2**20) as rec:
            rec.episode(**episode_header(run, name))
            summary = run_episode(setup, policy, dataset, Recorder(rec))
        if config.eval.validate:
            check_recording(path, setup)
    else:
        summary = run_episode(setup, policy, dataset)
    # A loaded agent's rows name what it was trained on and how (`agent`: "paper" or its
    # ablation's settings); a rule's, the run itself, and `agent` is empty.
    trained_on = policy.trained_on or TrainedOn(setup.fleet, setup.n_tasks, config.dataset.name,
                                                setup.params.charging, config.seed, variant="")
    return {"policy": name, "train_dataset": trained_on.dataset, "test_set": test.name,
            "test_dataset": test.source, "list": i, "seed": trained_on.seed,
            "layout": setup.layout.name, "fleet": setup.fleet, "la": setup.params.la,
            "charging": setup.params.charging, "tasks": setup.n_tasks,
            "train_fleet": trained_on.fleet, "train_tasks": trained_on.tasks,
            "agent": trained_on.variant,
            # Which lists: the sealed test stream, the development set, another eval.test_seed, the validation
            # lists (eval.stream), or dataset.file.
            "stream": "file" if test.name == "file" else evaluated_stream(config.eval)[1],
            "recorded": path is not None, **summary}


def episode_path(out_dir: Path, policy: str, test_dataset: str, i: int) -> Path:
    """Where list i of a test set drawn from `test_dataset` is recorded for `policy`."""
    return Path(out_dir) / "episodes" / f"{policy}_{test_dataset}_{i}.mcap"


def check_recording(path: Path, setup: Setup) -> None:
    """Run the independent validator on a recorded episode; a violation is a simulator bug."""
    errors = validate_episode(load_episode(path), setup.layout.grid.passable, setup.n_tasks)
    if errors:
        raise AssertionError(f"{path}: the validator found {len(errors)} violations, first: {errors[0]}")


def write_parquet_atomically(frame: pd.DataFrame, path: Path) -> None:
    """Write atomically (heural.files): a killed run leaves no half file."""
    atomic_write(path, lambda tmp: frame.to_parquet(tmp, index=False))


def _timed(rows: pd.DataFrame) -> pd.DataFrame:
    unrecorded = rows[~rows["recorded"]]
    return unrecorded if len(unrecorded) else rows


def cost_table(frame: pd.DataFrame) -> str:
    """Mean episode cost (x 10^3) per policy and test set, and milliseconds per task, as text.

    The time per task is over the episodes that were not recorded: writing MCAP is not the
    policy's cost (when a policy has only recorded episodes, those are timed).
    """
    table = frame.pivot_table(index="policy", columns="test_set", values="cost", aggfunc="mean", sort=False)
    table["ms/task"] = [1e3 * _timed(frame[frame["policy"] == name])["s_per_task"].mean() for name in table.index]
    return table.to_string(float_format=lambda v: f"{v:.3f}" if v < 1 else f"{v:.2f}")
