"""The Hydra entry point: `python -m heural.run [group=option ...] [key=value ...]`.

`run(cfg, out_dir)` is the plain function that does the work (heural.job; tests call it
through Hydra's compose API); `main` is the thin command-line wrapper. It checks the command
line (heural.cli) before anything heavy is imported, so that bad input is answered at once:
torch, numba and the simulator come in with heural.job, only once the check has passed. Its
exit codes:

- 0: done;
- 1: a sweep with a failed job (`heural.sweep.SweepReport` lists them), or a bug (a traceback);
- 2: bad input, in one line on stderr: the command line (`heural.cli`), a config value, a
  map, a dataset file, an output folder that cannot be written;
- 3: a robot stuck past `planner.stuck_bound` (`heural.sim.motion.protocol.Stuck`), in one line
  naming the step, the robot and its cells: the layout lets robots block each other for good.

In a sweep (`-m`) a job that fails records why in its job.json (`bad input: ...`,
`stuck: ...`) and the others go on. In a search (a sweeper whose config names an `objective`,
hydra/sweeper=optuna) a job is a trial (heural.sweep.search_trial): it trains, plays no test
list, and returns the objective, or None when it failed.

What a run says goes through Python's logging, which Hydra's job logging sends to the
terminal and to run.log in the run directory (conf/config.yaml, `hydra.job_logging`); the
one-line errors go to stderr, the exit codes' contract. Training and evaluation show their
progress (heural.progress): a bar on a terminal for a single run, log lines otherwise.
"""

import logging
import sys
import time
import traceback
from pathlib import Path

import hydra
from hydra.core.hydra_config import HydraConfig
from hydra.types import RunMode
from omegaconf import DictConfig

from heural.cli import check_command_line
from heural.compose import CONF_SEARCH_PATH, CONFIG_NAME, VERSION_BASE
from heural.errors import ConfigError
from heural.sweep import search_trial, write_status

EXIT_BAD_INPUT, EXIT_STUCK = 2, 3
# By name: run as `python -m heural.run`, this module's __name__ is __main__.
log = logging.getLogger("heural.run")


def __getattr__(name: str):
    # heural.run.run is heural.job.run, imported on first use: importing it here would import torch
    # before the command line is checked.
    if name == "run":
        from heural.job import run

        return run
    raise AttributeError(f"module 'heural.run' has no attribute {name!r}")


@hydra.main(version_base=VERSION_BASE, config_path=CONF_SEARCH_PATH, config_name=CONFIG_NAME)
def _hydra_main(cfg: DictConfig) -> float | None:
    # The work's modules (torch, numba, the simulator), now that the command line has passed its check.
    from heural.job import run
    from heural.progress import show_bars
    from heural.sim.motion.protocol import Stuck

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
    searched = hydra_cfg.sweeper.get("objective") is not None
    try:
        value = search_trial(cfg, out_dir) if searched else run(cfg, out_dir)
    except Exception as err:  # noqa: BLE001 - any failure of one job is reported, not raised
        expected = {ConfigError: "bad input", Stuck: "stuck"}
        kind = next((name for cls, name in expected.items() if isinstance(err, cls)), type(err).__name__)
        log.error(f"error: {err}")
        if not isinstance(err, tuple(expected)):
            (out_dir / "error.txt").write_text(traceback.format_exc())
        write_status(out_dir, "failed", time.perf_counter() - started, f"{kind}: {err}")
        return None
    value = value if searched else None
    write_status(out_dir, "ok", time.perf_counter() - started, value=value)
    return value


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
