"""One run's work: train the policy if it learns, then evaluate it and the baselines on the fixed test sets.

`heural.run` is the command line around it; it imports this module (and with it torch, numba
and the simulator) only once the command line has passed its check, so that bad input is
answered without them. `heural.run.run` is this module's `run`.
"""

import dataclasses
import logging
from pathlib import Path

import pandas as pd
from hydra.core.hydra_config import HydraConfig
from hydra.types import RunMode
from omegaconf import DictConfig

from heural.agent import dagger, scalars
from heural.agent.learned import load_agent
from heural.agent.settings import AgentSpec, DaggerConfig, MLflow, PairSpec, TensorBoard, Trainer
from heural.agent.tracking import Tracked, open_run
from heural.agent.train import train
from heural.agent.training import TrainingJob
from heural.build import Run, build, validation_lists
from heural.checks import flat_keys
from heural.config import load_option
from heural.errors import ConfigError
from heural.evaluate import cost_table, episode_path, evaluate, refuse_sealed
from heural.finished_episodes import FILE as FINISHED
from heural.policies import make_policy
from heural.policies.base import TrainedOn
from heural.provenance import write_provenance
from heural.replay import replay
from heural.schema import RunConfig, evaluated_stream

# The command's name: run.log tags a run's lines with it.
log = logging.getLogger("heural.run")


def run(cfg: DictConfig, out_dir: Path) -> pd.DataFrame:
    """Train the policy if it learns, then evaluate it and the baselines on the fixed test sets;
    returns eval.parquet's rows."""
    out_dir = Path(out_dir)
    built = build(cfg)
    config, setup = built.config, built.setup
    learns = isinstance(config.policy, AgentSpec | PairSpec)
    trains = learns and not config.policy.checkpoint
    continues = check_run_folder(out_dir, config.resume, trains)
    # A run continues its training, or else (resume=true having passed the check) its evaluation.
    write_provenance(out_dir, evaluated_stream(config.eval)[1], resumed=continues or (config.resume and not trains))
    tracking = open_run(config.logger, flat_keys(built.composed), out_dir, config.resume, sweep_folder(out_dir)) \
        if isinstance(config.logger, MLflow) else None
    if learns:
        policies = trained_agent(built, out_dir, continues, tracking)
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
    log.info(f"cost x 10^3, mean over {config.eval.lists} lists of the {frame['stream'].iloc[0]} stream: "
             f"{setup.layout.name}, {setup.fleet} robots, "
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
    if tracking is not None:
        tracking.finish(frame, out_dir)
    return frame


def sweep_folder(out_dir: Path) -> str | None:
    """The folder of the sweep whose job writes to `out_dir` (it names the job's MLflow experiment); None
    for a single run, or for a run Hydra did not start (the compose API's)."""
    if not HydraConfig.initialized() or HydraConfig.get().mode != RunMode.MULTIRUN:
        return None
    hydra_cfg = HydraConfig.get()
    return str(hydra_cfg.sweep.dir) if Path(hydra_cfg.runtime.output_dir).resolve() == out_dir.resolve() else None


def trained_agent(built: Run, out_dir: Path, continues: bool, tracking: Tracked | None = None) -> dict:
    """The agent (ppo or pairnet), greedy and sampled: trained here (continuing checkpoints/last.pt if
    `continues`, its curves to the MLflow run `tracking` if any), or loaded from policy.checkpoint."""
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
        # A run the sealed stream is refused to is refused before its training, not after it.
        refuse_sealed(evaluated_stream(config.eval)[0])
        trained_on = TrainedOn(fleet=setup.fleet, tasks=setup.n_tasks, dataset=config.dataset.name,
                               charging=config.charging, seed=config.seed, variant=variant(config))
        job = TrainingJob(setup=setup, dataset=config.dataset, validation=validation_lists(built), out_dir=out_dir,
                          trained_on=trained_on, config=built.composed, resume=continues, tracking=tracking)
        if isinstance(spec, PairSpec):
            path = dagger.train(job, spec, trainer)
        else:
            tensorboard = out_dir / scalars.FOLDER if isinstance(config.logger, TensorBoard) else None
            path = train(job, spec, trainer, tensorboard=tensorboard)
    return {spec.name: load_agent(setup, spec, path, greedy=True),
            f"{spec.name}_sampled": load_agent(setup, spec, path, greedy=False)}


# What a run writes into its folder (Hydra's own .hydra/ and run.log aside).
RESULTS = ("checkpoints", "train.csv", "eval.parquet", FINISHED, "episodes", "episode.rrd", scalars.FOLDER)


def check_run_folder(out_dir: Path, resume: bool, trains: bool) -> bool:
    """A folder holding an earlier run's results is never written into silently: only resume=true
    continues it, and resume=true needs a run to continue. Returns whether training continues from
    checkpoints/last.pt.

    A run continues from its checkpoints if it trains, and from the rows of the episodes its
    evaluation finished if it was stopped there (heural.finished_episodes): an evaluation-only run,
    or a training run stopped after its training. A run killed before its first last.pt may have
    left a best.pt (the first validation comes before the first checkpoint) and nothing else:
    resume=true starts it afresh, since with nothing to continue from, the run from its start is
    the one it would have been.
    """
    found = [name for name in RESULTS if (out_dir / name).exists()]
    if not resume:
        if found:
            raise ConfigError(f"{out_dir} holds an earlier run ({', '.join(found)}): continue it with resume=true, "
                              "or write to a fresh folder (leave hydra.run.dir to its default, or give a new one)")
        return False
    if not trains:
        if "eval.parquet" not in found and FINISHED in found and set(found) <= {FINISHED, "episodes"}:
            return False
        raise ConfigError(f"resume=true continues a stopped run: a training run's checkpoints/last.pt, or an "
                          f"evaluation's {FINISHED} without its eval.parquet; {out_dir} holds neither")
    checkpoints = out_dir / "checkpoints"
    if (checkpoints / "last.pt").is_file():
        return True
    # What a kill before the first last.pt leaves: best.pt, and a temporary file of heural.files.atomic_write.
    partial = [p for p in checkpoints.iterdir() if p.name == "best.pt" or p.name.endswith(".tmp")] \
        if found == ["checkpoints"] else []
    if found != ["checkpoints"] or len(partial) != len(list(checkpoints.iterdir())):
        raise ConfigError(f"resume=true: {out_dir} holds no checkpoints/last.pt to continue from; "
                          "run without resume=true to start a new one")
    for path in partial:
        path.unlink()
    log.info(f"resume=true: {out_dir} was stopped before its first checkpoint; training starts afresh")
    return False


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
