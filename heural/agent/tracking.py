"""A run in an MLflow store (`logger=mlflow`): what MLflow users expect to find of a training run.

- **Params:** the composed config, by its dotted keys (trainer.lr), when the run opens.
- **Metrics:** every train.csv column of numbers (PPO's all but the episode; DAgger's all but the
  episode and the player), with the episode as the step (the x axis of train.csv and of
  TensorBoard's curves), written when train.csv gets the rows; then,
  once the run is evaluated, the mean cost (x 10^3) per test set and policy under the test
  stream's name (`development/cost.similar.ppo`, one section of MLflow's charts), so that a
  development figure is never read as a sealed-test one, at the step of the last trained episode.
- **Artifacts:** eval.parquet, checkpoints/best.pt and episode.rrd, as the run folder has them.

The store is a local one by default (SQLite under runs/mlruns, artifacts beside it), so no
server runs. The run's id is kept in the run folder's RUN_FILE: a resumed run (resume=true)
continues that MLflow run. Its curves then go on from the episode its history ends at: train.csv's
rows are written only after the checkpoint that counts them (heural.agent.training), and MLflow's
after train.csv, so the history never holds an episode the checkpoint lacks and the resumed run
logs each episode once. MLflow keeps a param's first value: a resume that changes one (only
resume, trainer.episodes and eval.* may change) records its new value as a tag of the same key.

MLflow is imported only here, and only when a run opens: a run without logger=mlflow never loads it.
"""

import atexit
import fcntl
import json
import logging
import time
from contextlib import contextmanager
from pathlib import Path

import pandas as pd

from heural.agent.settings import MLflow
from heural.errors import ConfigError
from heural.files import atomic_write_bytes

# The run folder's record of its MLflow run, which a resume continues.
RUN_FILE = "mlflow.json"
# The experiment of a single run given no logger.experiment (a sweep's is named after its folder).
DEFAULT_EXPERIMENT = "heural"
# The artifacts recorded, by their path in the run folder.
ARTIFACTS = ("eval.parquet", "checkpoints/best.pt", "episode.rrd")
# At most this many metrics and params go in one request (MLflow's log_batch limits: 1000 and 100).
BATCH_METRICS, BATCH_PARAMS = 1000, 100
log = logging.getLogger(__name__)


class Tracked:
    """One heural run as an MLflow run: opened (or continued) by `open_run`, fed train.csv's rows by
    `write`, closed by `finish` with the evaluation."""

    def __init__(self, client, uri: str, run_id: str, logged: int):
        self.client, self.uri, self.run_id = client, uri, run_id
        # The last episode in the run's metric history.
        self.logged = logged
        self.finished = False
        # A run that stops on an error is marked failed when the process ends (a killed one stays running).
        atexit.register(self._fail_unfinished)

    def write(self, rows: list[dict]) -> None:
        """Each row's numbers at its episode, unless that episode is logged: an empty validation cost and a
        text column (DAgger's player) are no metric."""
        from mlflow.entities import Metric

        stamp = int(time.time() * 1000)
        metrics = [Metric(column, float(value), stamp, int(row["episode"]))
                   for row in rows if int(row["episode"]) > self.logged
                   for column, value in row.items() if column != "episode" and not isinstance(value, str)]
        self.log_batches(metrics=metrics)
        self.logged = max([self.logged, *(int(row["episode"]) for row in rows)])

    def finish(self, frame: pd.DataFrame, out_dir: Path) -> None:
        """The mean cost per policy and test set of eval.parquet's rows `frame`, the artifacts, and the run finished."""
        from mlflow.entities import Metric

        stamp, stream = int(time.time() * 1000), frame["stream"].iloc[0]
        means = frame.groupby(["test_set", "policy"], sort=False)["cost"].mean()
        self.log_batches(metrics=[Metric(f"{stream}/cost.{test_set}.{policy}", float(cost), stamp, self.logged)
                               for (test_set, policy), cost in means.items()])
        for name in ARTIFACTS:
            path = Path(out_dir) / name
            if path.is_file():
                parent = str(Path(name).parent)
                self.client.log_artifact(self.run_id, str(path), artifact_path=None if parent == "." else parent)
        self.client.set_terminated(self.run_id, "FINISHED")
        self.finished = True
        log.info(f"mlflow: run {self.run_id} in {self.uri}; to browse: mlflow ui --backend-store-uri {self.uri}")

    def _fail_unfinished(self) -> None:
        if not self.finished:
            self.client.set_terminated(self.run_id, "FAILED")

    def log_batches(self, metrics=(), params=()) -> None:
        """`metrics` and `params` (MLflow's entities) in as few requests as MLflow's limits allow."""
        for i in range(0, len(metrics), BATCH_METRICS):
            self.client.log_batch(self.run_id, metrics=metrics[i:i + BATCH_METRICS])
        for i in range(0, len(params), BATCH_PARAMS):
            self.client.log_batch(self.run_id, params=params[i:i + BATCH_PARAMS])


def open_run(settings: MLflow, params: dict[str, object], out_dir: Path, resume: bool, sweep: str | None) -> Tracked:
    """The run of `out_dir` in the store of `settings`: continued from RUN_FILE on resume, else a new run
    of the experiment (logger.experiment; else the sweep's folder `sweep`, or DEFAULT_EXPERIMENT) named
    after the run folder, with `params` (the composed config's dotted keys) as its params."""
    from mlflow.entities import Param
    from mlflow.exceptions import MlflowException
    from mlflow.tracking import MlflowClient

    out_dir = Path(out_dir)
    uri = absolute(settings.tracking_uri)
    record = out_dir / RUN_FILE
    with store_lock(uri):
        try:
            # MLflow creates the database's tables on first use: one job at a time (a sweep's runs side by side).
            client = MlflowClient(tracking_uri=uri)
            if resume and record.is_file():
                run_id = json.loads(record.read_text())["run_id"]
                run = continued(client, run_id, uri, record)
                experiment = client.get_experiment(run.info.experiment_id).name
            else:
                experiment = settings.experiment or sweep or DEFAULT_EXPERIMENT
                run = client.create_run(experiment_id(client, experiment, uri), run_name=out_dir.name,
                                        tags={"heural.run_dir": str(out_dir.resolve())})
                run_id = run.info.run_id
        except MlflowException as err:
            # A store MLflow will not open (its file store, unless asked for), in one line.
            raise ConfigError(f"logger.tracking_uri={uri}: {str(err).splitlines()[0]}") from None
    atomic_write_bytes(record, json.dumps({"tracking_uri": uri, "experiment": experiment, "run_id": run_id},
                                          indent=2) + "\n")
    shown = {key: str(value) for key, value in params.items()}
    had = run.data.params
    tracked = Tracked(client, uri, run_id, logged=last_step(client, run_id))
    tracked.log_batches(params=[Param(key, value) for key, value in shown.items() if key not in had])
    for key in sorted(key for key in shown if key in had and had[key] != shown[key]):
        client.set_tag(run_id, key, shown[key])
    return tracked


def continued(client, run_id: str, uri: str, record: Path):
    """The MLflow run `run_id` of a resumed run, running again; one line if the store does not hold it."""
    from mlflow.exceptions import MlflowException

    try:
        run = client.get_run(run_id)
    except MlflowException:
        raise ConfigError(f"resume=true: {record} names MLflow run {run_id}, which {uri} does not hold: "
                          "give the store it was logged to as logger.tracking_uri") from None
    client.update_run(run_id, status="RUNNING")
    return run


def experiment_id(client, name: str, uri: str) -> str:
    """The experiment `name`, created with its artifacts beside a local SQLite store (the server's default otherwise)."""
    found = client.get_experiment_by_name(name)
    if found is not None:
        return found.experiment_id
    database = sqlite_path(uri)
    location = (database.parent / "artifacts").as_uri() if database is not None else None
    return client.create_experiment(name, artifact_location=location)


def last_step(client, run_id: str) -> int:
    """The last episode of the run's curves (0 before any): the episode's cost is in every train.csv row,
    PPO's and DAgger's."""
    history = client.get_metric_history(run_id, "cost")
    return max((metric.step for metric in history), default=0)


def sqlite_path(uri: str) -> Path | None:
    """The database file of a `sqlite:///PATH` URI, else None."""
    return Path(uri[len("sqlite:///"):]) if uri.startswith("sqlite:///") else None


def absolute(uri: str) -> str:
    """A SQLite store's URI with its path made absolute (from the directory the run is started in), so that
    RUN_FILE and the run's last line name the store wherever they are read; another URI as it is."""
    database = sqlite_path(uri)
    return f"sqlite:///{database.resolve()}" if database is not None else uri


@contextmanager
def store_lock(uri: str):
    """An exclusive lock beside a local SQLite store (its folder made first), for what must not run twice at once."""
    database = sqlite_path(uri)
    if database is None:
        yield
        return
    database.parent.mkdir(parents=True, exist_ok=True)
    with open(database.with_name(database.name + ".lock"), "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(lock, fcntl.LOCK_UN)
