"""What every learner's run shares, PPO (heural.agent.train) and DAgger (heural.agent.dagger) alike.

A `TrainingJob` says what to train for (the setup, the dataset keys, the validation lists,
the run folder, what the checkpoints record, the config a resume must match); a
`TrainingRun` is the skeleton the learner's own loop runs inside:

- **Seeding:** every global generator from the learner's seed before it builds its network.
- **Exact resume:** `checkpoints/last.pt` is written (atomically) after each step of the
  learner's loop with everything the next step depends on: the network, the learner's own
  state (optimizer, random states, episodes under way), the best validation cost and
  train.csv's rows. A resume whose config differs from the checkpoint's (but for `RESUMABLE`
  keys) is refused with one line.
- **train.csv:** a step's rows are written only after the checkpoint that counts them, and
  a resumed run rewrites the file from the checkpoint's own rows, so the file never holds an
  episode the last checkpoint lacks (nor, with `logger=tensorboard`, do the event files, nor, with
  `logger=mlflow`, the MLflow run's curves: heural.agent.tracking).
- **Validation and the best:** the greedy agent is scored on the validation lists; each new
  best is `checkpoints/best.pt`, the one a run evaluates.
- **Progress:** one episode at a time, with an ETA (heural.progress).

When to validate and what a step is are the learner's: PPO validates every `validate_every`
episodes and checkpoints after every update, DAgger validates and checkpoints after each
round's fit.
"""

import csv
import dataclasses
import io
import logging
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from heural.agent import checkpoint
from heural.agent.learned import Learned
from heural.agent.scalars import Scalars
from heural.agent.settings import AgentSpec, PairSpec
from heural.agent.tracking import Tracked
from heural.checks import same_config
from heural.files import atomic_write_bytes
from heural.policies.base import TrainedOn
from heural.policies.episode import run_episode
from heural.progress import Progress
from heural.sim.world.settings import DatasetConfig
from heural.sim.setup import Setup

# Keys a resumed run may change (besides resume): how long it trains, and how it is evaluated afterwards.
RESUMABLE = ("trainer.episodes", "eval.")
log = logging.getLogger(__name__)


@dataclass(frozen=True)
class TrainingJob:
    """What a learner trains for, whichever it is: heural.run fills it from the composed config."""

    setup: Setup
    # The dataset option: how the training lists are drawn.
    dataset: DatasetConfig
    # The validation task lists, from a seed stream that neither training nor the test sets use.
    validation: list
    # The run folder: train.csv and checkpoints/ go there.
    out_dir: Path
    # What the checkpoints record of the run, for the evaluation rows of the agent they hold.
    trained_on: TrainedOn
    # The whole composed config, stored in last.pt: a resume must match it.
    config: dict
    # Continue from checkpoints/last.pt instead of starting afresh.
    resume: bool = False
    # The MLflow run that gets train.csv's rows as they are written (logger=mlflow), or None.
    tracking: Tracked | None = None


def validate(policy: Learned, setup: Setup, lists: list) -> float:
    """Mean episode cost (x 10^3) of the greedy agent on the validation lists."""
    return float(np.mean([run_episode(setup, policy, ds)["cost"] for ds in lists]))


class TrainLog:
    """train.csv: one row per finished episode, written (atomically, with the rows before) once a
    checkpoint counts them, so the file never holds an episode the last checkpoint lacks."""

    def __init__(self, path: Path, rows: list[dict], columns: list[str]):
        self.path = path
        self.rows = list(rows)
        self.columns = columns
        if self.rows:
            self.flush([])

    def flush(self, new: list[dict]) -> None:
        self.rows += new
        buffer = io.StringIO()
        writer = csv.DictWriter(buffer, fieldnames=self.columns, lineterminator="\n")
        writer.writeheader()
        writer.writerows(self.rows)
        # Not fsynced: the checkpoint written just before is, and a resume rebuilds this file from it.
        atomic_write_bytes(self.path, buffer.getvalue(), durable=False)


class TrainingRun:
    """One learner's run in `job.out_dir` (module docstring). Made before the learner draws its network
    (it seeds); then the learner calls `resume(net)` once its network and own state are built,
    `progress(...)` for its meter, per step `validate` when due and `checkpoint` with the step's
    rows, and `finish` at the end."""

    def __init__(self, job: TrainingJob, spec: AgentSpec | PairSpec, seed: int, columns: list[str],
                 tensorboard: Path | None = None):
        self.job, self.spec, self.columns, self.tensorboard = job, spec, columns, tensorboard
        self.out_dir = Path(job.out_dir)
        self.out_dir.mkdir(parents=True, exist_ok=True)
        folder = self.out_dir / "checkpoints"
        self.last, self.best_path = folder / "last.pt", folder / "best.pt"
        self.best = math.inf
        # The networks are tiny: more threads cost more than they give, and runs side by side
        # (a sweep on one machine) would fight over the cores.
        torch.set_num_threads(1)
        # Every global generator seeded, as CleanRL does, before the learner draws its initial weights
        # (PPO's last.pt saves them, heural.rl.rng).
        torch.manual_seed(seed)
        np.random.seed(seed)

    def resume(self, net: torch.nn.Module) -> dict | None:
        """On resume, load last.pt's weights into `net` and return its state, whose own parts the learner
        restores; else None. Either way train.csv starts from the checkpoint's rows (none afresh)."""
        state, rows = None, []
        if self.job.resume:
            state = checkpoint.load(self.last, net)
            same_config(state["config"], self.job.config, RESUMABLE, f"resume=true: {self.last} was trained with")
            self.best, rows = float(state["best"]), state["rows"]
            log.info(f"resumed from {self.last}: {len(rows)} episodes done")
        self.train_csv = TrainLog(self.out_dir / "train.csv", rows, self.columns)
        self.scalars = Scalars(self.tensorboard, rows) if self.tensorboard is not None else None
        if self.job.tracking is not None:
            # A resumed run's rows that its MLflow history lacks (a kill between the checkpoint and the log).
            self.job.tracking.write(rows)
        return state

    def progress(self, total: int, every: int) -> Progress:
        """The episode meter, from the episodes train.csv already holds."""
        return Progress(log, "training", total, every=every, start=len(self.train_csv.rows))

    def validate(self, net: torch.nn.Module, episodes: int) -> float:
        """The greedy agent's validation cost; a new best is saved as best.pt, `episodes` in."""
        cost = validate(Learned(net, self.spec, self.job.setup.fleet, greedy=True), self.job.setup,
                        self.job.validation)
        if cost < self.best:
            self.best = cost
            checkpoint.save(self.best_path, {"policy": net.state_dict(), "episodes": episodes, "best": self.best,
                                             "trained_on": dataclasses.asdict(self.job.trained_on)})
        return cost

    def checkpoint(self, net: torch.nn.Module, own: dict, new: list[dict]) -> None:
        """Save last.pt (the learner's `own` state beside the weights, the best and the rows), then
        hand the step's `new` rows to train.csv (and TensorBoard, and MLflow)."""
        checkpoint.save(self.last, {"policy": net.state_dict(), **own, "best": self.best,
                                    "trained_on": dataclasses.asdict(self.job.trained_on),
                                    "rows": self.train_csv.rows + new, "config": self.job.config})
        self.train_csv.flush(new)
        if self.scalars is not None:
            self.scalars.write(new)
        if self.job.tracking is not None:
            self.job.tracking.write(new)

    def finish(self) -> Path:
        """Close the event files and say where the best agent is; returns best.pt's path."""
        if self.scalars is not None:
            self.scalars.close()
        log.info(f"trained {len(self.train_csv.rows)} episodes; best validation cost {self.best:.2f} x 10^3: "
                 f"{self.best_path}")
        return self.best_path
