"""`make results`: every run behind results/, one after another, each skipped once it has finished.

`python -m analysis.rebuild [--out DIR] [--only GLOB ...] [--list]` runs `python -m heural.run`
for each entry of RUNS into `DIR/<folder>` (default results/sealed/), on the run's default test
stream (the sealed one) and its default lists (25 per test set). The runs directly under
results/ are the same entries on the development set (stream 7357, 5 lists), made before the
sealed stream was drawn. Rebuilding results/ takes CPU-hours, so it is
made to be stopped and started again:

- a folder with its `eval.parquet` is done (a run writes it last, atomically) and skipped;
- a run stopped earlier continues (`resume=true`, heural.job): a training run from its
  checkpoints, and any run's evaluation from the rows of the episodes it finished
  (`eval.partial.jsonl`, heural.finished_episodes);
- an evaluation-only run stopped before its first episode's row has nothing to continue, so its
  folder is emptied and the run starts again.

The entries are in the order later ones need: PairNet's transfer runs (and the warehouse's PairNet
trained at 10 robots) load the checkpoints of the PairNet runs. `--only` keeps the folders
matching any of the globs (e.g. `'table1/*'`), so two processes can share the machine's cores
on disjoint parts. Each finished folder is printed
as `done <folder> <seconds> s`, for the caller to commit.
"""

import fnmatch
import shutil
import subprocess
import sys
import time
from pathlib import Path

from omegaconf import OmegaConf

from heural.errors import OneLineParser
from heural.finished_episodes import FILE as FINISHED

# Randomized policies are run over these seeds; the agents over their training seeds.
DRAW_SEEDS = (0, 1, 2)
RECORD_NONE = ("eval.record=0",)


def _table1() -> list[tuple[str, tuple[str, ...]]]:
    """The paper's agent, 300 episodes, beside the five baselines: seeds 0-3 on gauss, 0-1 on uniform."""
    runs = []
    for dataset, seeds in (("gauss", range(4)), ("uniform", range(2))):
        for charging in ("true", "false"):
            for seed in seeds:
                record = () if seed == 0 else RECORD_NONE
                runs.append((f"table1/{dataset}_charging-{charging}_seed-{seed}",
                             (f"dataset={dataset}", f"charging={charging}", f"seed={seed}", *record)))
    return runs


def _planners() -> list[tuple[str, tuple[str, ...]]]:
    """The planners (the rollout, its tree, the tree's clairvoyant reference) and the random rule, beside no
    baseline (Table 1's runs hold the rules)."""
    runs = []
    for dataset in ("gauss", "uniform"):
        for charging in ("true", "false"):
            setting = (f"dataset={dataset}", f"charging={charging}", "eval.baselines=[]", *RECORD_NONE)
            runs.append((f"rollout/{dataset}_charging-{charging}", ("policy=rollout", *setting)))
            if dataset == "gauss":
                runs.append((f"rollout_tree/{dataset}_charging-{charging}", ("policy=rollout_tree", *setting)))
                # The clairvoyant reference, at about a second a decision: the similar set only.
                runs.append((f"rollout_tree_full/{dataset}_charging-{charging}",
                             ("policy=rollout_tree_full", *setting, "eval.sets=[similar]")))
            for seed in DRAW_SEEDS:
                runs.append((f"rollout_la_only/{dataset}_charging-{charging}_seed-{seed}",
                             ("policy=rollout_la_only", f"seed={seed}", *setting)))
                runs.append((f"random/{dataset}_charging-{charging}_seed-{seed}",
                             ("policy=random", f"seed={seed}", *setting)))
    return runs


def _pairnet() -> list[tuple[str, tuple[str, ...]]]:
    """PairNet by DAgger on the rollout planner, seeds 0-3, then its charging agents moved, not retrained."""
    runs = []
    for charging in ("true", "false"):
        for seed in range(4):
            record = () if (charging, seed) == ("true", 0) else RECORD_NONE
            runs.append((f"pairnet/gauss_charging-{charging}_seed-{seed}",
                         ("experiment=table1_gauss", "agent=pairnet", f"charging={charging}", f"seed={seed}",
                          "trainer.workers=1", *record)))
    # The tree teacher's student (trainer.teacher_width=3), which did better on the validation lists (seed 0).
    for seed in range(4):
        runs.append((f"pairnet_tree/gauss_charging-true_seed-{seed}",
                     ("experiment=table1_gauss", "agent=pairnet", "charging=true", f"seed={seed}",
                      "trainer.teacher_width=3", "trainer.workers=1", *RECORD_NONE)))
    for seed in range(4):
        for name, change in (("fleet-15", "fleet=15"), ("tasks-255", "tasks=255"), ("tasks-1005", "tasks=1005")):
            runs.append((f"transfer/seed-{seed}_{name}",
                         ("experiment=table1_gauss", "agent=pairnet", "charging=true", change, "trainer.episodes=0",
                          f"policy.checkpoint={{out}}/pairnet/gauss_charging-true_seed-{seed}/checkpoints/best.pt",
                          "eval.baselines=[bruteforce_aging,fifo]", *RECORD_NONE)))
    return runs


# The PPO search's best trial (docs/search.md), chosen on the validation lists: its `overrides`.
SEARCH_BEST = Path(__file__).resolve().parents[1] / "results" / "search" / "ppo" / "best.yaml"


def _tuned() -> list[tuple[str, tuple[str, ...]]]:
    """The paper's agent with the PPO search's best hyperparameters, trained again over seeds 0-3 on the
    search's setting (gauss, charging) and evaluated beside lifo, fifo and bruteforce_aging."""
    best = OmegaConf.load(SEARCH_BEST).overrides.split()
    return [(f"ppo_tuned/gauss_charging-true_seed-{seed}",
             ("dataset=gauss", "charging=true", f"seed={seed}", *best, "eval.baselines=[lifo,fifo,bruteforce_aging]",
              *RECORD_NONE)) for seed in range(4)]


# PairNet's DAgger at warehouse scale, cut to about 30 minutes a seed on this kind of machine (README, "The
# allocator at warehouse scale"): fewer lists, fewer of the student's decisions labelled, and at 400 robots
# each task shown its 8 soonest robots, without which one fit over the teacher's labels took 26 CPU minutes;
# the teacher's horizon stays H 20 there (both chosen on validation, docs/choices.md).
WAREHOUSE_DAGGER = {
    100: ("trainer.episodes=24", "trainer.teacher_episodes=8", "trainer.episodes_per_iteration=4",
          "trainer.label_share=0.25", "trainer.validation_lists=3"),
    400: ("trainer.episodes=6", "trainer.teacher_episodes=2", "trainer.episodes_per_iteration=2",
          "trainer.label_share=0.1", "trainer.validation_lists=2", "policy.robots_per_task=8"),
}
# The rollout planner's test lists at warehouse scale: every list at 100 robots, 10 at 400, where a decision
# forks 400 robots 5 times over its horizon.
WAREHOUSE_ROLLOUT_LISTS = {100: 25, 400: 10}


def _warehouse() -> list[tuple[str, tuple[str, ...]]]:
    """The allocators on the Moving AI warehouse map (experiment=warehouse_100, warehouse_400), the similar lists:
    the rules, the rollout, PairNet trained at 10 robots run unchanged (the charging agents above), and PairNet
    trained there, 3 seeds each."""
    runs = []
    for fleet in (100, 400):
        setting = (f"experiment=warehouse_{fleet}", "eval.sets=[similar]")
        runs.append((f"warehouse/fleet-{fleet}_rules",
                     (*setting, "policy=fifo", "eval.baselines=[bruteforce_aging,bruteforce,greedy_cost,lifo]",
                      *RECORD_NONE)))
        runs.append((f"warehouse/fleet-{fleet}_rollout",
                     (*setting, "policy=rollout", "eval.baselines=[]", f"eval.lists={WAREHOUSE_ROLLOUT_LISTS[fleet]}",
                      *RECORD_NONE)))
        for seed in DRAW_SEEDS:
            runs.append((f"warehouse/fleet-{fleet}_pairnet-10_seed-{seed}",
                         (*setting, "agent=pairnet", "trainer.episodes=0", "eval.baselines=[]",
                          f"policy.checkpoint={{out}}/pairnet/gauss_charging-true_seed-{seed}/checkpoints/best.pt",
                          *RECORD_NONE)))
            record = () if seed == 0 else RECORD_NONE
            runs.append((f"warehouse/fleet-{fleet}_pairnet_seed-{seed}",
                         (*setting, "agent=pairnet", f"seed={seed}", "eval.baselines=[]", "trainer.workers=1",
                          *WAREHOUSE_DAGGER[fleet], *record)))
    return runs


RUNS = [*_table1(), *_planners(), *_pairnet(), *_tuned(), *_warehouse()]


def trains(overrides: tuple[str, ...]) -> bool:
    """Whether the run trains an agent (and so can continue from its checkpoints)."""
    agent = "agent=pairnet" in overrides or not any(o.startswith("policy=") for o in overrides)
    return agent and "trainer.episodes=0" not in overrides


def continues(run_dir: Path, overrides: tuple[str, ...]) -> bool:
    """Whether the entry's folder holds a stopped run to continue: a training run's, or an evaluation's rows."""
    stopped = run_dir.exists() and not (run_dir / "eval.parquet").is_file()
    return stopped and (trains(overrides) or (run_dir / FINISHED).is_file())


def command(out: Path, folder: str, overrides: tuple[str, ...]) -> list[str]:
    """The heural.run command of one entry, into out/folder, continuing it if it was stopped."""
    run_dir = out / folder
    resume = ("resume=true",) if continues(run_dir, overrides) else ()
    return [sys.executable, "-m", "heural.run", *(o.replace("{out}", str(out)) for o in overrides), *resume,
            f"hydra.run.dir={run_dir}"]


def main(argv: list[str] | None = None) -> int:
    parser = OneLineParser(prog="python -m analysis.rebuild", description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("results/sealed"),
                        help="where the run folders go (results/sealed/)")
    parser.add_argument("--only", nargs="+", metavar="GLOB", help="only the folders matching one of these")
    parser.add_argument("--list", action="store_true", help="print each entry's folder and command, run nothing")
    args = parser.parse_args(argv)
    chosen = [(f, o) for f, o in RUNS if not args.only or any(fnmatch.fnmatch(f, g) for g in args.only)]
    if not chosen:
        parser.error(f"--only {' '.join(args.only)}: matches no folder of --list")
    for folder, overrides in chosen:
        run_dir = args.out / folder
        if args.list:
            state = "done" if (run_dir / "eval.parquet").is_file() else "to run"
            print(f"{state:6s} {folder}: {' '.join(command(args.out, folder, overrides)[1:])}")
            continue
        if (run_dir / "eval.parquet").is_file():
            continue
        if run_dir.exists() and not continues(run_dir, overrides):
            print(f"restart {folder}: an evaluation stopped before its first row was kept", flush=True)
            shutil.rmtree(run_dir)
        started = time.perf_counter()
        code = subprocess.run(command(args.out, folder, overrides)).returncode
        if code:
            print(f"failed {folder}: heural.run exited {code}", file=sys.stderr)
            return code
        print(f"done {folder} {time.perf_counter() - started:.0f} s", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
