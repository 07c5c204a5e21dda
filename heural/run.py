"""The Hydra entry point: `python -m heural.run [group=option ...] [key=value ...]`.

`run(cfg, out_dir)` is the plain function that does the work (tests call it through
Hydra's compose API); `main` is the thin command-line wrapper (SPEC section 8). Its exit codes:

- 0: done;
- 1: a sweep with a failed job (`heural.sweep.SweepReport` lists them), or a bug (a traceback);
- 2: bad input, in one line on stderr: the command line (`heural.cli`), a config value, a
  map, a dataset file, an output folder that cannot be written;
- 3: a robot stuck past `planner.stuck_bound` (`heural.sim.traffic.Stuck`), in one line
  naming the step, the robot and its cells: the layout lets robots block each other for good.

In a sweep (`-m`) a job that fails records why in its job.json (`bad input: ...`,
`stuck: ...`) and the others go on.

What a run says goes through Python's logging, which Hydra's job logging sends to the
terminal and to run.log in the run directory (conf/config.yaml, `hydra.job_logging`); the
one-line errors go to stderr, the exit codes' contract. Training and evaluation show their
progress (heural.progress): a bar on a terminal for a single run, log lines otherwise.
"""

import dataclasses
import logging
import sys
import time
import traceback
from pathlib import Path

import hydra
import pandas as pd
from hydra.core.hydra_config import HydraConfig
from hydra.types import RunMode
from omegaconf import DictConfig

from heural.agent import dagger, scalars
from heural.agent.learned import load_agent
from heural.agent.settings import AgentSpec, DaggerConfig, PairSpec, Trainer
from heural.agent.train import flat_keys, train
from heural.build import Run, build, validation_lists
from heural.cli import check_command_line
from heural.config import CONF_SEARCH_PATH, CONFIG_NAME, load_option
from heural.errors import ConfigError
from heural.evaluate import cost_table, episode_path, evaluate
from heural.policies import make_policy
from heural.progress import show_bars
from heural.replay import replay
from heural.schema import RunConfig
from heural.sim.traffic import Stuck
from heural.sweep import write_status

EXIT_BAD_INPUT, EXIT_STUCK = 2, 3
# By name: run as `python -m heural.run`, this module's __name__ is __main__.
log = logging.getLogger("heural.run")


def run(cfg: DictConfig, out_dir: Path) -> pd.DataFrame:
    """Train the policy if it learns, then evaluate it and the baselines on the fixed test sets;
    returns eval.parquet's rows."""
    out_dir = Path(out_dir)
    built = build(cfg)
    config, setup = built.config, built.setup
    learns = isinstance(config.policy, AgentSpec | PairSpec)
    check_run_folder(out_dir, config.resume, trains=learns and not config.policy.checkpoint)
    if learns:
        policies = trained_agent(built, out_dir)
    else:
        policy = make_policy(config.policy, setup, config.dataset)
        policies = {policy.name: policy}
    record = next(iter(policies))
    for name in config.eval.baselines:
        if name not in policies:
            policies[name] = make_policy(load_option("policy", name), setup, config.dataset)
    frame = evaluate(built, policies, out_dir, record_policy=record)
    recorded = [episode_path(out_dir, r.policy, r.test_dataset, r.list) for r in frame[frame["recorded"]].itertuples()]
    charging = "on" if setup.params.charging else "off"
    log.info(f"cost x 10^3, mean over {config.eval.lists} lists: {setup.layout.name}, {setup.fleet} robots, "
             f"LA {setup.params.la}, {setup.n_tasks} tasks, charging {charging}, trained on {config.dataset.name}\n"
             f"{cost_table(frame)}")
    if (out_dir / "train.csv").is_file():
        log.info(f"training: {out_dir / 'train.csv'}, checkpoints in {out_dir / 'checkpoints'}")
    log.info(f"results: {out_dir / 'eval.parquet'}")
    if recorded:
        log.info(f"episodes: {out_dir / 'episodes'}")
        if config.eval.rrd:
            # The first recorded episode (the first test set's first list), ready for `rerun FILE`.
            replay(recorded[0], out_dir / "episode.rrd")
            log.info(f"replay: rerun {out_dir / 'episode.rrd'}  (episode {recorded[0].name})")
    return frame


def trained_agent(built: Run, out_dir: Path) -> dict:
    """The agent (ppo or pairnet), greedy and sampled: trained here, or loaded from policy.checkpoint."""
    config, setup = built.config, built.setup
    spec, trainer = config.policy, config.trainer
    wanted = DaggerConfig if isinstance(spec, PairSpec) else Trainer
    if not isinstance(trainer, wanted):
        option = "dagger" if wanted is DaggerConfig else "ppo"
        raise ConfigError(f"policy={spec.name} trains with trainer={option}: add trainer={option}, "
                          f"or agent={spec.name} for both")
    if trainer.episodes == 0 and not spec.checkpoint:
        raise ConfigError("trainer.episodes=0 evaluates a trained agent: set policy.checkpoint=PATH")
    path = spec.checkpoint
    if not path:
        trained_on = {"fleet": setup.fleet, "tasks": setup.n_tasks, "dataset": config.dataset.name,
                      "charging": config.charging, "seed": config.seed, "variant": variant(config)}
        args = (setup, config.dataset, spec, trainer, validation_lists(built), out_dir, trained_on, built.composed)
        if isinstance(spec, PairSpec):
            path = dagger.train(*args, resume=config.resume)
        else:
            tensorboard = out_dir / scalars.FOLDER if config.logger is not None else None
            path = train(*args, resume=config.resume, tensorboard=tensorboard)
    return {spec.name: load_agent(setup, spec, path, greedy=True),
            f"{spec.name}_sampled": load_agent(setup, spec, path, greedy=False)}


# What a run writes into its folder (Hydra's own .hydra/ and run.log aside).
RESULTS = ("checkpoints", "train.csv", "eval.parquet", "episodes", "episode.rrd", scalars.FOLDER)


def check_run_folder(out_dir: Path, resume: bool, trains: bool) -> None:
    """A folder holding an earlier run's results is never written into silently: only resume=true
    continues it, and resume=true needs a checkpoint to continue from."""
    found = [name for name in RESULTS if (out_dir / name).exists()]
    if not resume:
        if found:
            raise ConfigError(f"{out_dir} holds an earlier run ({', '.join(found)}): continue it with resume=true, "
                              "or write to a fresh folder (leave hydra.run.dir to its default, or give a new one)")
        return
    if not trains:
        raise ConfigError("resume=true continues a training run: it needs a learned policy (ppo, pairnet) "
                          "and no policy.checkpoint")
    if not (out_dir / "checkpoints" / "last.pt").is_file():
        raise ConfigError(f"resume=true: {out_dir} holds no checkpoints/last.pt to continue from; "
                          "run without resume=true to start a new one")


# Settings that say how an agent is run, not how it was trained; left out of its variant.
RUN_SETTINGS = {"name", "checkpoint", "max_robots", "absent", "seed", "workers"}


def variant(config: RunConfig) -> str:
    """"paper" for the paper's agent ("default" for pairnet's shipped settings), else its training
    settings that differ from the schema's defaults.

    The tables keep the paper's agent apart from ablations (a wider net, a shaped reward, a
    shorter budget): eval.parquet's `agent` column is this label.
    """
    changed = []
    for group in ("policy", "trainer"):
        option = getattr(config, group)
        defaults = flat_keys(dataclasses.asdict(type(option)()))
        actual = flat_keys(dataclasses.asdict(option))
        changed += [f"{group}.{k}={actual[k]}" for k in sorted(actual)
                    if k.rpartition(".")[2] not in RUN_SETTINGS and actual[k] != defaults.get(k)]
    return ",".join(changed) or ("default" if isinstance(config.policy, PairSpec) else "paper")


@hydra.main(version_base="1.3", config_path=CONF_SEARCH_PATH, config_name=CONFIG_NAME)
def _hydra_main(cfg: DictConfig) -> None:
    hydra_cfg = HydraConfig.get()
    out_dir = Path(hydra_cfg.runtime.output_dir)
    # A bar for someone watching a single run; a sweep's jobs, side by side, log lines only.
    show_bars(hydra_cfg.mode != RunMode.MULTIRUN and sys.stderr.isatty())
    if hydra_cfg.mode != RunMode.MULTIRUN:
        try:
            run(cfg, out_dir)
        except ConfigError as err:
            print(f"error: {err}", file=sys.stderr)
            raise SystemExit(EXIT_BAD_INPUT) from None
        except Stuck as err:
            print(f"error: stuck: {err}", file=sys.stderr)
            raise SystemExit(EXIT_STUCK) from None
        return
    # A sweep's job: its error goes to job.json and the sweep goes on (heural.sweep).
    _number_terminal_lines(hydra_cfg.job.num)
    started = time.perf_counter()
    try:
        run(cfg, out_dir)
    except Exception as err:  # noqa: BLE001 - any failure of one job is reported, not raised
        expected = {ConfigError: "bad input", Stuck: "stuck"}
        kind = next((name for cls, name in expected.items() if isinstance(err, cls)), type(err).__name__)
        log.error(f"error: {err}")
        if not isinstance(err, tuple(expected)):
            (out_dir / "error.txt").write_text(traceback.format_exc())
        write_status(out_dir, "failed", time.perf_counter() - started, f"{kind}: {err}")
    else:
        write_status(out_dir, "ok", time.perf_counter() - started)


def _number_terminal_lines(job: int) -> None:
    """Start a sweep job's lines in the terminal with Hydra's job number (`#2 training: ...`): jobs side by
    side (joblib) share it. Its run.log needs none."""
    for handler in logging.getLogger().handlers:
        if isinstance(handler, logging.StreamHandler) and not isinstance(handler, logging.FileHandler):
            handler.setFormatter(logging.Formatter(f"#{job} %(message)s"))


def main() -> None:
    try:
        check_command_line(sys.argv[1:])
    except ConfigError as err:
        print(f"error: {err}", file=sys.stderr)
        raise SystemExit(EXIT_BAD_INPUT) from None
    _hydra_main()


if __name__ == "__main__":
    main()
