"""Training the HeuRAL-MATE agent: PPO on the warehouse env, with validation, checkpoints, train.csv.

Every training episode draws a fresh task list (the env's own seeded stream); a fixed set
of validation lists, from a seed stream that neither training nor the test sets use,
scores the greedy agent every `validate_every` episodes and picks the best checkpoint.

Resume is exact (heural.agent.training holds the checkpoints, train.csv and the same-run
check). `checkpoints/last.pt` is written after every update and holds, beside what every
learner keeps, PPO's own state: the optimizer, every random state, and the envs' episodes
under way (heural.rl.rollout.Running), so a run killed at any moment and resumed from it
goes on as if it had never stopped.

It knows nothing of Hydra: `heural.run` turns the composed config into a TrainingJob.
"""

import logging
import time
from pathlib import Path

from heural.agent.network import describe
from heural.agent.shaping import AccruedWaiting
from heural.agent.settings import AgentSpec, Trainer
from heural.agent.training import TrainingJob, TrainingRun
from heural.rl.ppo import PPOTrainer
from heural.rl.vector import DictVectorEnv
from heural.sim.world.settings import DatasetConfig
from heural.sim.setup import Setup

COLUMNS = ["episode", "update", "return", "cost", "trto", "ttgt", "penalty", "makespan", "policy_loss",
           "value_loss", "entropy", "approx_kl", "clipfrac", "explained_variance", "steps_per_s", "wall_s",
           "validation_cost"]
log = logging.getLogger(__name__)


def make_envs(setup: Setup, dataset_cfg: DatasetConfig, spec: AgentSpec, n: int, reward: str) -> DictVectorEnv:
    """`n` training envs side by side (gymnasium's SyncVectorEnv, stepped lean: heural.rl.vector), with the
    shaped reward if asked for."""

    def make():
        env = spec.env(setup, dataset_cfg)
        return AccruedWaiting(env) if reward == "accrued_waiting" else env

    return DictVectorEnv([make for _ in range(n)])


def train(job: TrainingJob, spec: AgentSpec, trainer_cfg: Trainer, tensorboard: Path | None = None) -> Path:
    """Train for `trainer_cfg.episodes` episodes of `job` (or resume); returns the best checkpoint's path.

    `tensorboard` is a folder for train.csv's rows as TensorBoard scalars, or None.
    """
    setup = job.setup
    run = TrainingRun(job, spec, trainer_cfg.seed, COLUMNS, tensorboard)
    net = spec.net(setup.params.charging)
    log.info(describe(net))
    envs = make_envs(setup, job.dataset, spec, trainer_cfg.num_envs, trainer_cfg.reward)
    trainer = PPOTrainer(net, envs, trainer_cfg)
    state = run.resume(net)
    episodes = 0
    if state is not None:
        trainer.load_state_dict(state["trainer"])
        episodes = int(state["episodes"])
    target = trainer_cfg.episodes
    started, steps0 = time.perf_counter(), trainer.global_step
    progress = run.progress(target, every=trainer_cfg.validate_every)

    def on_update(stats: dict) -> bool:
        nonlocal episodes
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
                row["validation_cost"] = run.validate(net, episodes)
            new.append(row)
            progress.advance(cost=f"{summary['cost']:.2f}", best_validation=f"{run.best:.2f}")
            if episodes >= target:
                break
        run.checkpoint(net, {"trainer": trainer.state_dict(), "episodes": episodes}, new)
        return episodes >= target

    if episodes < target:
        with progress:
            # The step budget only sizes lr annealing: training stops on the episode count.
            trainer.train(total_steps=(target + trainer_cfg.num_envs) * setup.n_tasks, on_update=on_update)
    return run.finish()
