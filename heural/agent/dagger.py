"""Training PairNet by DAgger, with the rollout planner as the teacher.

- **Iteration 0:** the teacher plays `teacher_episodes` fresh training lists and labels every
  decision with its scores (heural.agent.imitation.label_episode).
- **Every later iteration:** the student, greedy, plays `episodes_per_iteration` fresh lists,
  and the teacher labels each of its decisions with probability `label_share`, until
  `episodes` lists in all have been labelled.
- **After each iteration:** the network is trained `epochs` passes over every label so far
  (DAgger's aggregate), from where it stood, by cross-entropy against the soft targets of
  `temperature`; then the greedy student is scored on the validation lists, and the best one
  is `checkpoints/best.pt`.

Labelling is almost all of the cost (the teacher forks the episode for every LA task), so
episodes are labelled by `workers` processes, each handed the run's `Labeller` once, by its
pool's initializer. An episode is a function of its list, its seed and the student's weights
alone, so the result does not depend on the number of workers. The run's log counts the
lists labelled, with an ETA (heural.progress), and sums up each round as it ends.

Resume is exact (heural.agent.training holds the checkpoints, train.csv and the same-run
check): each labelled episode is saved as it comes in (`checkpoints/labels/`), and
`checkpoints/last.pt`, written after every iteration, holds beside the network and the rows
DAgger's own state: the optimizer and the minibatch generator. A resumed run reloads the
labels, relabels only the episodes that were not saved, and trains on as if it had never
stopped.
"""

import logging
import multiprocessing
import os
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch

from heural.agent import checkpoint
from heural.agent.imitation import KEYS, Labels, imitation_loss, label_episode, soft_targets
from heural.agent.learned import Learned
from heural.agent.spec import PairSpec
from heural.agent.training import TrainingJob, TrainingRun
from heural.checks import boolean, integer, number
from heural.errors import ConfigError
from heural.policies import Policy, make_policy
from heural.policies.rollout import Rollout
from heural.sim.datasets import generate
from heural.sim.setup import Setup
from heural.sim.warehouse import Warehouse

# First entropy word of the training lists' seeds: validation lists use 2, test lists eval.test_seed.
TRAIN_STREAM = 1
# What train.csv keeps of each labelled episode's summary.
SUMMARY = ("cost", "trto", "ttgt", "penalty", "makespan")
COLUMNS = ["episode", "iteration", "player", "cost", "trto", "ttgt", "penalty", "makespan", "labels",
           "label_cpu_s", "loss", "agreement", "validation_cost", "wall_s", "cpu_s"]
log = logging.getLogger(__name__)


@dataclass
class DaggerConfig:
    """The `trainer` config group's option `dagger`, for policy=pairnet: the teacher plays first and
    labels every decision; then the student plays and the teacher labels what it visits; after
    each round the network is trained on every label so far. Every value is checked here."""

    # Task lists labelled in all, a fresh training list each (0: evaluate policy.checkpoint).
    episodes: int = 56
    # Lists the teacher plays in the first round.
    teacher_episodes: int = 8
    # Lists the student plays in each later round.
    episodes_per_iteration: int = 12
    # Share of the student's decisions the teacher labels, in (0, 1].
    label_share: float = 0.5
    # Temperature of the soft targets softmax(-(score - min) / temperature), in equation 1's cost
    # units (0: the teacher's argmin as a one-hot target).
    temperature: float = 0.0
    # Passes over all labels after each round.
    epochs: int = 30
    # Adam's learning rate.
    lr: float = 3e-3
    # Labelled decisions per minibatch.
    minibatch_size: int = 256
    # Processes labelling episodes side by side; the result does not depend on it.
    workers: int = 2
    # Validation-stream task lists the student is scored on after each round.
    validation_lists: int = 5
    # The teacher: policy=rollout's keys (conf/policy/rollout.yaml) beside its name.
    teacher: dict = field(default_factory=lambda: {"base": "bruteforce_aging", "horizon": 20,
                                                   "information": "arrived", "samples": 1})
    # From the second round on, the teacher's forks play the current student instead of teacher.base
    # (expert iteration: each round's teacher is the rollout of the last round's student).
    expert_iteration: bool = True
    # Seed of the training lists, the teacher's draws and the minibatch order: the run's seed.
    seed: int = 0

    def __post_init__(self):
        integer(self.episodes, "trainer.episodes", 0)
        integer(self.teacher_episodes, "trainer.teacher_episodes", 1)
        integer(self.episodes_per_iteration, "trainer.episodes_per_iteration", 1)
        number(self.label_share, "trainer.label_share", lambda v: 0 < v <= 1, "in (0, 1]")
        number(self.temperature, "trainer.temperature", lambda v: v >= 0, ">= 0")
        integer(self.epochs, "trainer.epochs", 1)
        number(self.lr, "trainer.lr", lambda v: v > 0, "> 0")
        integer(self.minibatch_size, "trainer.minibatch_size", 1)
        integer(self.workers, "trainer.workers", 1)
        integer(self.validation_lists, "trainer.validation_lists", 1)
        integer(self.seed, "trainer.seed", 0)
        boolean(self.expert_iteration, "trainer.expert_iteration")
        if self.episodes and self.episodes < self.teacher_episodes:
            raise ConfigError(f"trainer.episodes={self.episodes}: allowed 0, or at least "
                              f"trainer.teacher_episodes={self.teacher_episodes}")

    def iterations(self) -> list[range]:
        """The episode numbers of each iteration: the teacher's first, then the student's."""
        bounds = [0, self.teacher_episodes]
        while bounds[-1] < self.episodes:
            bounds.append(min(bounds[-1] + self.episodes_per_iteration, self.episodes))
        return [range(a, b) for a, b in zip(bounds, bounds[1:])]


def episode_seed(seed: int, episode: int) -> tuple[int, int, int]:
    """The seed of training list `episode`, also the seed of its teacher and label draws."""
    return (TRAIN_STREAM, seed, episode)


class Labeller:
    """Plays and labels training list `episode` for a job (episode, student weights, label share). What it
    holds (the setup, the dataset keys, the spec, the config) is the same for every episode of the run,
    so a labelling process is handed it once."""

    def __init__(self, setup: Setup, dataset_cfg: dict, spec: PairSpec, cfg: DaggerConfig):
        self.setup, self.dataset_cfg, self.spec, self.cfg = setup, dataset_cfg, spec, cfg

    def __call__(self, job: tuple) -> tuple[int, Labels, dict, float]:
        """job = (episode, the student's weights or None for the teacher's round, label share)."""
        episode, weights, share = job
        setup, dataset_cfg, spec, cfg = self.setup, self.dataset_cfg, self.spec, self.cfg
        student = teacher_base = None
        if weights is not None:
            net = spec.net(setup.params.charging)
            net.load_state_dict(weights)
            student = Learned(net, spec, setup.fleet, greedy=True)
            teacher_base = student if cfg.expert_iteration else None
        teacher = make_teacher(setup, dataset_cfg, cfg.teacher, teacher_base)
        entropy = episode_seed(cfg.seed, episode)
        dataset = generate(dataset_cfg, setup.n_tasks, setup.layout, setup.fleet, setup.params.charging, entropy)
        started = time.process_time()
        wh = Warehouse(setup)
        wh.reset(dataset)
        labels, summary = label_episode(wh, teacher, student, spec.time_scale, share,
                                        int(np.random.SeedSequence(entropy).generate_state(1)[0]))
        return episode, labels, {k: float(summary[k]) for k in SUMMARY}, time.process_time() - started


# A labelling process's Labeller, which its pool's initializer hands it; unset in the main process.
_worker: Labeller | None = None


def _start_worker(labeller: Labeller) -> None:
    global _worker
    _worker = labeller


def _label_in_worker(job: tuple) -> tuple[int, Labels, dict, float]:
    return _worker(job)


def _cpu() -> float:
    """CPU seconds of this process and of its finished children (the labelling processes)."""
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


def make_teacher(setup: Setup, dataset_cfg: dict, keys: dict, base: Policy | None = None) -> Rollout:
    """The rollout of trainer.teacher's keys; with `base`, its forks play that policy instead of teacher.base."""
    if base is None:
        return make_policy("rollout", setup=setup, dataset=dataset_cfg, **keys)
    return make_policy("rollout", setup=setup, dataset=dataset_cfg, **{**keys, "base": base})


def _label_all(labeller: Labeller, jobs: list[tuple], workers: int, done):
    """Label `jobs` in order, `workers` at a time, calling `done(result)` as each comes in."""
    if workers == 1 or len(jobs) <= 1:
        for job in jobs:
            done(labeller(job))
        return
    # Forked, so the processes share the setup's tables instead of pickling them (a forked pool's
    # initargs are inherited, not sent).
    with multiprocessing.get_context("fork").Pool(min(workers, len(jobs)), initializer=_start_worker,
                                                  initargs=(labeller,)) as pool:
        for result in pool.imap(_label_in_worker, jobs):
            done(result)


def _save_labels(path: Path, labels: Labels, summary: dict, seconds: float) -> None:
    checkpoint.save(path, {**{key: torch.from_numpy(getattr(labels, key)) for key in KEYS},
                           "summary": summary,
                           "seconds": seconds})


def _load_labels(path: Path) -> tuple[Labels, dict, float]:
    state = torch.load(path, weights_only=True)
    return Labels(*(state[key].numpy() for key in KEYS)), state["summary"], state["seconds"]


def fit(net, optimizer, labels: Labels, cfg: DaggerConfig, generator: torch.Generator) -> tuple[float, float]:
    """`cfg.epochs` passes of minibatch Adam over `labels`; (mean loss of the last pass, argmax agreement with the teacher)."""
    inputs = {key: torch.from_numpy(getattr(labels, key)) for key in ("pairs", "slots", "real")}
    scores = torch.from_numpy(labels.scores)
    targets = soft_targets(scores, cfg.temperature)
    n = len(labels)
    net.train()
    for _ in range(cfg.epochs):
        total = 0.0
        for batch in torch.randperm(n, generator=generator).split(cfg.minibatch_size):
            logits, _ = net({key: value[batch] for key, value in inputs.items()})
            loss = imitation_loss(logits, targets[batch])
            optimizer.zero_grad()
            loss.backward()
            optimizer.step()
            total += float(loss.detach()) * len(batch)
    net.eval()
    with torch.no_grad():
        logits, _ = net(inputs)
    agreement = float((logits.argmax(dim=-1) == scores.argmin(dim=-1)).float().mean())
    return total / n, agreement


def train(job: TrainingJob, spec: PairSpec, cfg: DaggerConfig) -> Path:
    """Train PairNet by DAgger (module docstring) for `cfg.episodes` labelled lists of `job`, or resume;
    returns best.pt's path."""
    setup = job.setup
    run = TrainingRun(job, spec, cfg.seed, COLUMNS)
    make_teacher(setup, job.dataset, cfg.teacher)  # a bad teacher key stops the run before any work
    net = spec.net(setup.params.charging)
    log.info(net.describe())
    optimizer = torch.optim.Adam(net.parameters(), lr=cfg.lr)
    generator = torch.Generator().manual_seed(cfg.seed)
    label_dir = run.out_dir / "checkpoints" / "labels"
    state = run.resume(net)
    iteration = 0
    if state is not None:
        optimizer.load_state_dict(state["optimizer"])
        generator.set_state(state["generator"])
        iteration = int(state["iteration"])
    iterations = cfg.iterations()
    parts = [_load_labels(label_dir / f"episode_{e:05d}.pt")[0] for it in iterations[:iteration] for e in it]
    labeller = Labeller(setup, job.dataset, spec, cfg)
    progress = run.progress(cfg.episodes, every=1)
    started, cpu0 = time.perf_counter(), _cpu()
    with progress:
        for iteration in range(iteration, len(iterations)):
            episodes = iterations[iteration]
            student = None if iteration == 0 else {k: v.clone() for k, v in net.state_dict().items()}
            share = 1.0 if iteration == 0 else cfg.label_share
            player = "teacher" if iteration == 0 else "student"
            new = {}

            def done(result, new=new, player=player, round_=iteration):
                episode, labels, summary, seconds = result
                path = label_dir / f"episode_{episode:05d}.pt"
                if not path.is_file():
                    _save_labels(path, labels, summary, seconds)
                new[episode] = (labels, summary, seconds)
                progress.advance(round=f"{round_ + 1}/{len(iterations)} ({player})", labels=str(len(labels)),
                                 cost=f"{summary['cost']:.2f}")

            saved = [e for e in episodes if (label_dir / f"episode_{e:05d}.pt").is_file()]
            for e in saved:
                done((e, *_load_labels(label_dir / f"episode_{e:05d}.pt")))
            _label_all(labeller, [(e, student, share) for e in episodes if e not in new], cfg.workers, done)
            parts += [new[e][0] for e in episodes]
            loss, agreement = fit(net, optimizer, Labels.join(parts), cfg, generator)
            cost = run.validate(net, episodes.stop)
            wall = time.perf_counter() - started
            added = [{"episode": e + 1, "iteration": iteration, "player": player, **new[e][1],
                      "labels": len(new[e][0]), "label_cpu_s": new[e][2], "loss": "", "agreement": "",
                      "validation_cost": "", "wall_s": wall, "cpu_s": _cpu() - cpu0}
                     for e in episodes]
            added[-1].update(loss=loss, agreement=agreement, validation_cost=cost)
            run.checkpoint(net, {"optimizer": optimizer.state_dict(), "generator": generator.get_state(),
                                 "iteration": iteration + 1}, added)
            lists = f"{episodes.start + 1}-{episodes.stop}" if len(episodes) > 1 else str(episodes.stop)
            log.info(f"round {iteration + 1}/{len(iterations)} ({player}, lists {lists}): "
                     f"{sum(len(new[e][0]) for e in episodes)} labels, {sum(len(p) for p in parts)} in all, "
                     f"{player} cost {np.mean([new[e][1]['cost'] for e in episodes]):.2f}, loss {loss:.4f}, "
                     f"agreement {agreement:.3f}, validation {cost:.2f} (best {run.best:.2f})")
    return run.finish()
