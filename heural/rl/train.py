"""Training the HeuRAL-MATE agent: PPO on the warehouse env, with validation, checkpoints, train.csv.

Every training episode draws a fresh task list (the env's own seeded stream); a fixed set
of validation lists, from a seed stream that neither training nor the test sets use,
scores the greedy agent every `trainer.validate_every` episodes and picks the best
checkpoint. `checkpoints/last.pt` is rewritten after every update, so `resume=true`
continues a killed run from there, and `train.csv` (one row per finished episode, flushed
as it is written) is cut back to the episodes that checkpoint had seen.
"""

import csv
import dataclasses
import math
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch
from omegaconf import OmegaConf

from heural.config import CONF_DIR, VALIDATION_STREAM, Setup, list_seed, plain
from heural.errors import ConfigError
from heural.evaluate import run_episode
from heural.policies.learned import Learned
from heural.rl import checkpoint
from heural.rl.network import HeuralNet, describe
from heural.rl.ppo import PPOConfig, PPOTrainer
from heural.rl.shaping import AccruedWaiting
from heural.sim.datasets import generate
from heural.sim.env import WarehouseEnv

# The reward the agent learns from: equation 1 as the paper has it, or shaped (heural.rl.shaping).
REWARDS = ("paper", "accrued_waiting")
# The task rows of the observation: the paper's 6 features, or those and select_robot's estimates.
TASK_FEATURE_SETS = ("paper", "heuristic")
COLUMNS = ["episode", "update", "return", "cost", "trto", "ttgt", "penalty", "makespan", "policy_loss",
           "value_loss", "entropy", "approx_kl", "clipfrac", "explained_variance", "steps_per_s", "wall_s",
           "validation_cost"]


def make_net(cfg) -> HeuralNet:
    """The network the config asks for: 4 robot features with charging, 3 without."""
    p = plain(cfg.policy)
    return HeuralNet(4 if cfg.charging else 3, hidden=p["hidden"], head=p["head"], heuristic=_heuristic(p))


def _heuristic(policy: dict) -> bool:
    """Whether the task rows carry select_robot's estimates (policy.task_features)."""
    if policy["task_features"] not in TASK_FEATURE_SETS:
        raise ConfigError(f"policy.task_features={policy['task_features']!r} is unknown; "
                          f"allowed {', '.join(TASK_FEATURE_SETS)}")
    return policy["task_features"] == "heuristic"


def learned(net, cfg, setup: Setup, greedy: bool) -> Learned:
    p = plain(cfg.policy)
    max_robots = p["max_robots"] or setup.fleet
    return Learned(net, "ppo" if greedy else "ppo_sampled", greedy=greedy, max_robots=max_robots,
                   time_scale=p["time_scale"], absent=p["absent"], heuristic=_heuristic(p))


# Settings that say how an agent is run, not how it was trained; left out of its variant.
RUN_SETTINGS = {"name", "checkpoint", "max_robots", "absent", "seed"}


def variant(cfg) -> str:
    """"paper" for the paper's agent, else its training settings that differ from conf's defaults.

    The tables keep the paper's agent apart from ablations (a wider net, a shaped reward, a
    shorter budget): eval.parquet's `agent` column is this label.
    """
    changed = []
    for group, option in (("policy", "ppo"), ("trainer", "ppo")):
        # Unresolved: the defaults' own ${seed} has no run to resolve against, and is left out.
        defaults = OmegaConf.to_container(OmegaConf.load(CONF_DIR / group / f"{option}.yaml"))
        actual = plain(cfg[group])
        changed += [f"{group}.{k}={actual[k]}" for k in sorted(actual)
                    if k not in RUN_SETTINGS and actual[k] != defaults.get(k)]
    return ",".join(changed) or "paper"


def validation_lists(cfg, setup: Setup) -> list:
    """The fixed validation task lists, drawn from the training distribution."""
    dataset = plain(cfg.dataset)
    return [generate(dataset, setup.n_tasks, setup.layout, setup.fleet, bool(cfg.charging),
                     list_seed(VALIDATION_STREAM, dataset["name"], i))
            for i in range(cfg.trainer.validation_lists)]


def validate(policy: Learned, setup: Setup, lists: list) -> float:
    """Mean episode cost (x 10^3) of the greedy agent on the validation lists."""
    return float(np.mean([run_episode(setup, policy, ds)["cost"] for ds in lists]))


def _envs(cfg, setup: Setup, n: int) -> gym.vector.SyncVectorEnv:
    p = plain(cfg.policy)
    dataset = plain(cfg.dataset)

    shaped = cfg.trainer.reward == "accrued_waiting"

    def make():
        env = WarehouseEnv(setup.layout, setup.distances, setup.params, setup.fleet, dataset, setup.n_tasks,
                           max_robots=p["max_robots"] or setup.fleet, time_scale=p["time_scale"],
                           absent=p["absent"], heuristic=_heuristic(p))
        return AccruedWaiting(env) if shaped else env

    return gym.vector.SyncVectorEnv([make for _ in range(n)])


class TrainLog:
    """train.csv: one row per finished episode, flushed at once, so a killed run keeps them."""

    def __init__(self, path: Path, keep: int):
        self.path = path
        rows = []
        if keep and path.is_file():
            with path.open(newline="") as f:
                rows = list(csv.DictReader(f))[:keep]
        self.file = path.open("w", newline="")
        self.writer = csv.DictWriter(self.file, fieldnames=COLUMNS)
        self.writer.writeheader()
        self.writer.writerows(rows)
        self.file.flush()

    def write(self, row: dict) -> None:
        self.writer.writerow(row)
        self.file.flush()

    def close(self) -> None:
        self.file.close()


def train(cfg, setup: Setup, out_dir: Path) -> Path:
    """Train for `trainer.episodes` episodes (or resume); returns the best checkpoint's path."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    tc = plain(cfg.trainer)
    if tc["reward"] not in REWARDS:
        raise ConfigError(f"trainer.reward={tc['reward']!r} is unknown; allowed {', '.join(REWARDS)}")
    ppo_cfg = PPOConfig(**{f.name: tc[f.name] for f in dataclasses.fields(PPOConfig)})
    # The network is tiny: more threads cost more than they give, and runs side by side
    # (a sweep on one machine) would fight over the cores.
    torch.set_num_threads(1)
    torch.manual_seed(ppo_cfg.seed)
    net = make_net(cfg)
    print(describe(net))
    trainer = PPOTrainer(net, _envs(cfg, setup, ppo_cfg.num_envs), ppo_cfg)
    last, best_path = out_dir / "checkpoints" / "last.pt", out_dir / "checkpoints" / "best.pt"
    trained_on = {"fleet": setup.fleet, "tasks": setup.n_tasks, "dataset": cfg.dataset.name,
                  "charging": bool(cfg.charging), "seed": int(cfg.seed), "variant": variant(cfg)}
    episodes, best = 0, math.inf
    if cfg.resume and last.is_file():
        state = checkpoint.load(last, net)
        trainer.load_state_dict(state["trainer"])
        episodes, best = int(state["episodes"]), float(state["best"])
        print(f"resumed from {last}: {episodes} episodes done")
    target = int(tc["episodes"])
    lists = validation_lists(cfg, setup)
    greedy = learned(net, cfg, setup, greedy=True)
    log = TrainLog(out_dir / "train.csv", keep=episodes)
    started, steps0 = time.perf_counter(), trainer.global_step

    def save_state():
        checkpoint.save(last, {"policy": net.state_dict(), "trainer": trainer.state_dict(),
                               "episodes": episodes, "best": best, "trained_on": trained_on})

    def on_update(stats: dict) -> bool:
        nonlocal episodes, best
        wall = time.perf_counter() - started
        for info in stats["episode_infos"]:
            episodes += 1
            summary = info["episode"]
            row = {"episode": episodes, "update": stats["update"], "return": -1e3 * summary["cost"],
                   **{k: summary[k] for k in ("cost", "trto", "ttgt", "penalty", "makespan")},
                   **{k: stats[k] for k in ("policy_loss", "value_loss", "entropy", "approx_kl", "clipfrac",
                                            "explained_variance")},
                   "steps_per_s": (trainer.global_step - steps0) / wall, "wall_s": wall, "validation_cost": ""}
            if episodes % tc["validate_every"] == 0 or episodes >= target:
                row["validation_cost"] = cost = validate(greedy, setup, lists)
                if cost < best:
                    best = cost
                    checkpoint.save(best_path, {"policy": net.state_dict(), "episodes": episodes, "best": best,
                                                "trained_on": trained_on})
            log.write(row)
            print(f"\repisode {episodes}/{target}  cost {summary['cost']:.2f}  best validation {best:.2f}",
                  end="", flush=True)
            if episodes >= target:
                break
        save_state()
        return episodes >= target

    if episodes < target:
        # The step budget only sizes lr annealing: training stops on the episode count.
        trainer.train(total_steps=(target + ppo_cfg.num_envs) * setup.n_tasks, on_update=on_update)
    print()
    log.close()
    return best_path
