"""Training the HeuRAL-MATE agent: PPO on the warehouse env, with validation, checkpoints, train.csv.

Every training episode draws a fresh task list (the env's own seeded stream); a fixed set
of validation lists, from a seed stream that neither training nor the test sets use,
scores the greedy agent every `validate_every` episodes and picks the best checkpoint.

Resume is exact. `checkpoints/last.pt` is written after every update and holds everything
the next update depends on: the network, the optimizer, every random state, and the envs'
episodes under way (heural.rl.rollout.Running), so a run killed at any moment and resumed
from it goes on as if it had never stopped. It also holds train.csv's rows and the run's
config: train.csv gets an update's rows only after the checkpoint that counts them, and a
resumed run rewrites it from the checkpoint's own rows; a resume whose config differs from
the checkpoint's (but for `RESUMABLE` keys) is refused.

It knows nothing of Hydra: `heural.run` turns the composed config into the arguments.
"""

import csv
import io
import logging
import math
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch

from heural.agent import checkpoint
from heural.agent.learned import Learned
from heural.agent.network import describe
from heural.agent.scalars import Scalars
from heural.agent.shaping import AccruedWaiting
from heural.agent.settings import AgentSpec, Trainer
from heural.errors import ConfigError
from heural.files import atomic_write_bytes
from heural.policies.episode import run_episode
from heural.progress import Progress
from heural.rl.ppo import PPOTrainer
from heural.sim.settings import DatasetConfig
from heural.sim.setup import Setup

# Keys a resumed run may change: how long it trains, and how it is evaluated afterwards.
RESUMABLE = ("resume", "trainer.episodes", "eval.")
COLUMNS = ["episode", "update", "return", "cost", "trto", "ttgt", "penalty", "makespan", "policy_loss",
           "value_loss", "entropy", "approx_kl", "clipfrac", "explained_variance", "steps_per_s", "wall_s",
           "validation_cost"]
log = logging.getLogger(__name__)


def validate(policy: Learned, setup: Setup, lists: list) -> float:
    """Mean episode cost (x 10^3) of the greedy agent on the validation lists."""
    return float(np.mean([run_episode(setup, policy, ds)["cost"] for ds in lists]))


def make_envs(setup: Setup, dataset_cfg: DatasetConfig, spec: AgentSpec, n: int, reward: str) -> gym.vector.SyncVectorEnv:
    """`n` training envs side by side, with the shaped reward if asked for."""

    def make():
        env = spec.env(setup, dataset_cfg)
        return AccruedWaiting(env) if reward == "accrued_waiting" else env

    return gym.vector.SyncVectorEnv([make for _ in range(n)])


class TrainLog:
    """train.csv: one row per finished episode, written (atomically, with the rows before) once a
    checkpoint counts them, so the file never holds an episode the last checkpoint lacks."""

    def __init__(self, path: Path, rows: list[dict], columns: list[str] = COLUMNS):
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


def check_same_run(saved: dict, current: dict, path: Path) -> None:
    """Refuse to resume `path` under a config that differs from the one it was trained with."""
    a, b = flat_keys(saved), flat_keys(current)
    differ = sorted(k for k in a.keys() | b.keys() if a.get(k) != b.get(k) and not k.startswith(RESUMABLE))
    if differ:
        shown = ", ".join(f"{k}: {a.get(k)!r} then, {b.get(k)!r} now" for k in differ[:4])
        raise ConfigError(f"resume=true: {path} was trained with another config ({shown}"
                          f"{', ...' if len(differ) > 4 else ''}); only {', '.join(RESUMABLE[1:])}* may change")


def flat_keys(cfg: dict, prefix: str = "") -> dict:
    """A config's values by their dotted keys (trainer.teacher.horizon)."""
    out = {}
    for key, value in cfg.items():
        if isinstance(value, dict):
            out.update(flat_keys(value, f"{prefix}{key}."))
        else:
            out[f"{prefix}{key}"] = value
    return out


def train(setup: Setup, dataset_cfg: DatasetConfig, spec: AgentSpec, trainer_cfg: Trainer, validation: list, out_dir: Path,
          trained_on: dict, config: dict, resume: bool = False, tensorboard: Path | None = None) -> Path:
    """Train for `trainer_cfg.episodes` episodes (or resume); returns the best checkpoint's path.

    `validation` holds the validation task lists; `trained_on` is what the checkpoints record
    of the run (fleet, tasks, dataset, charging, seed, variant), `config` the whole composed
    config, which a resume must match; `tensorboard` a folder for train.csv's rows as
    TensorBoard scalars, or None.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    # The network is tiny: more threads cost more than they give, and runs side by side
    # (a sweep on one machine) would fight over the cores.
    torch.set_num_threads(1)
    # Every global generator seeded, as CleanRL does: the checkpoint saves them (heural.rl.rng).
    torch.manual_seed(trainer_cfg.seed)
    np.random.seed(trainer_cfg.seed)
    net = spec.net(setup.params.charging)
    log.info(describe(net))
    envs = make_envs(setup, dataset_cfg, spec, trainer_cfg.num_envs, trainer_cfg.reward)
    trainer = PPOTrainer(net, envs, trainer_cfg)
    last, best_path = out_dir / "checkpoints" / "last.pt", out_dir / "checkpoints" / "best.pt"
    episodes, best, rows = 0, math.inf, []
    if resume:
        state = checkpoint.load(last, net)
        check_same_run(state["config"], config, last)
        trainer.load_state_dict(state["trainer"])
        episodes, best, rows = int(state["episodes"]), float(state["best"]), state["rows"]
        log.info(f"resumed from {last}: {episodes} episodes done")
    target = trainer_cfg.episodes
    train_csv = TrainLog(out_dir / "train.csv", rows)
    scalars = Scalars(tensorboard, rows) if tensorboard is not None else None
    started, steps0 = time.perf_counter(), trainer.global_step
    progress = Progress(log, "training", target, every=trainer_cfg.validate_every, start=episodes)

    def on_update(stats: dict) -> bool:
        nonlocal episodes, best
        wall = time.perf_counter() - started
        new = []
        for info in stats["episode_infos"]:
            episodes += 1
            summary = info["summary"]
            row = {"episode": episodes, "update": stats["update"], "return": -1e3 * summary["cost"],
                   **{k: summary[k] for k in ("cost", "trto", "ttgt", "penalty", "makespan")},
                   **{k: stats[k] for k in ("policy_loss", "value_loss", "entropy", "approx_kl", "clipfrac",
                                            "explained_variance")},
                   "steps_per_s": (trainer.global_step - steps0) / wall, "wall_s": wall, "validation_cost": ""}
            if episodes % trainer_cfg.validate_every == 0 or episodes >= target:
                row["validation_cost"] = cost = validate(Learned(net, spec, setup.fleet, greedy=True), setup, validation)
                if cost < best:
                    best = cost
                    checkpoint.save(best_path, {"policy": net.state_dict(), "episodes": episodes, "best": best,
                                                "trained_on": trained_on})
            new.append(row)
            progress.advance(cost=f"{summary['cost']:.2f}", best_validation=f"{best:.2f}")
            if episodes >= target:
                break
        checkpoint.save(last, {"policy": net.state_dict(), "trainer": trainer.state_dict(), "episodes": episodes,
                               "best": best, "trained_on": trained_on, "rows": train_csv.rows + new, "config": config})
        train_csv.flush(new)
        if scalars is not None:
            scalars.write(new)
        return episodes >= target

    if episodes < target:
        with progress:
            # The step budget only sizes lr annealing: training stops on the episode count.
            trainer.train(total_steps=(target + trainer_cfg.num_envs) * setup.n_tasks, on_update=on_update)
    if scalars is not None:
        scalars.close()
    log.info(f"trained {episodes} episodes; best validation cost {best:.2f} x 10^3: {best_path}")
    return best_path
