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
from pathlib import Path

import numpy as np
import torch

from heural.agent import checkpoint
from heural.agent.imitation import KEYS, Labels, imitation_loss, label_episode, soft_targets
from heural.agent.learned import Learned
from heural.agent.settings import DaggerConfig, PairSpec
from heural.agent.training import TrainingJob, TrainingRun
from heural.policies import Policy
from heural.policies.rollout import Rollout
from heural.policies.rollout_tree import RolloutTree
from heural.policies.settings import Teacher, TreeConfig
from heural.sim.world.datasets import generate
from heural.sim.world.settings import DatasetConfig
from heural.sim.setup import Setup
from heural.sim.episode.warehouse import Warehouse

# First entropy word of the training lists' seeds: validation lists use 2, test lists eval.test_seed, which
# may not be 1 (heural.schema.TRAINING_STREAM, the same word for the config check that this layer may not import).
TRAIN_STREAM = 1
# What train.csv keeps of each labelled episode's summary.
SUMMARY = ("cost", "trto", "ttgt", "penalty", "makespan")
COLUMNS = ["episode", "iteration", "player", "cost", "trto", "ttgt", "penalty", "makespan", "labels",
           "label_cpu_s", "loss", "agreement", "validation_cost", "wall_s", "cpu_s"]
log = logging.getLogger(__name__)


def episode_seed(seed: int, episode: int) -> tuple[int, int, int]:
    """The seed of training list `episode`, also the seed of its teacher and label draws."""
    return (TRAIN_STREAM, seed, episode)


class Labeller:
    """Plays and labels training list `episode` for a job (episode, student weights, label share). What it
    holds (the setup, the dataset keys, the spec, the config) is the same for every episode of the run,
    so a labelling process is handed it once."""

    def __init__(self, setup: Setup, dataset_cfg: DatasetConfig, spec: PairSpec, cfg: DaggerConfig):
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
        teacher = make_teacher(setup, dataset_cfg, cfg.teacher, teacher_base, cfg.teacher_width)
        entropy = episode_seed(cfg.seed, episode)
        dataset = generate(dataset_cfg, setup.n_tasks, setup.layout, setup.fleet, setup.params.charging, entropy)
        started = time.process_time()
        wh = Warehouse(setup)
        wh.reset(dataset)
        labels, summary = label_episode(wh, teacher, student, spec, share,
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


def make_teacher(setup: Setup, dataset_cfg: DatasetConfig, keys: Teacher, base: Policy | None = None,
                 width: int = 0) -> Rollout | RolloutTree:
    """The rollout of trainer.teacher's keys, or with `width` its tree over that many best slots
    (heural.policies.rollout_tree); with `base`, its forks play that policy instead of teacher.base."""
    if width:
        tree = TreeConfig(base=keys.base, horizon=keys.horizon, information=keys.information, samples=keys.samples,
                          width=width)
        return RolloutTree(tree, base)
    return Rollout(keys, setup, dataset_cfg, base)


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
