# heural: python -m heural.run [group=option ...] [key=value ...]
# One run trains the policy if it learns, evaluates it and the baselines on the fixed test
# sets, records episodes to MCAP and writes eval.parquet into its run directory under runs/.
#
# The run's own keys (fleet, la, charging, tasks, seed, resume, reward.*, sim.*) and every
# group's options are dataclasses: their keys, types, defaults and ranges are in
# heural/schema.py and the files it names; an option file holds only its own values.
# `python -m heural.run --cfg job` prints the whole composed config.

defaults:
  # The schema of the run's keys and nodes (heural/schema.py RunConfig): unknown keys and wrong types are refused.
  - run_schema
  # Arrival distribution of the training task lists (heural/sim/world/settings.py): gauss | uniform | gauss_moderate.
  - dataset: gauss
  # Warehouse floor (map, docks, stations; heural/sim/world/settings.py LayoutConfig): open64 | sorting64 | movingai (layout.map=PATH).
  - layout: open64
  # Battery model (heural/sim/rules/battery.py Battery); it applies when charging is true.
  - battery: default
  # How robots move (heural/planning/settings.py): astar (space-time A* per leg, the paper's set-ups) | pibt (every robot a step at a time, large fleets).
  - planner: astar
  # Task-selection policy: ppo (the paper's agent, heural/agent/settings.py AgentSpec: trained, then
  # evaluated beside the baselines) | fifo | lifo | bruteforce | random | greedy_cost | bruteforce_aging | rollout
  # (heural/policies/settings.py).
  - policy: ppo
  # PPO's hyperparameters and the training budget (heural/agent/settings.py Trainer), used when the policy learns.
  - trainer: ppo
  # Test sets, the baselines run beside the policy, and what is recorded (heural/schema.py EvalConfig):
  # default (the sealed stream, 25 lists) | development (7357) | paper5 (5 lists) | validation (where choices are made).
  - eval: default
  # Live training curves: null (none) | tensorboard (event files in the run directory, heural/agent/scalars.py)
  # | mlflow (a local MLflow store, heural/agent/tracking.py; the extra `.[tracking]`).
  - logger: null
  - _self_
  # A paper setup bundling the choices above (conf/experiment/, one file per table); null: none.
  - experiment: null
  # A learned agent other than the paper's: pairnet (policy=pairnet trainer=dagger) | paper; null: the policy and trainer above.
  - agent: null
  # A hyperparameter search, run with -m (conf/hparams_search/, docs/search.md): ppo | pairnet; null: none.
  - hparams_search: null

trainer:
  # Seed of action sampling, minibatch order and env resets: the run's seed.
  seed: ${seed}

hydra:
  run:
    # One folder per run, named by its policy, dataset and layout.
    dir: runs/${now:%Y-%m-%d}/${now:%H-%M-%S}_${policy.name}_${dataset.name}_${layout.name}
  sweep:
    # One folder per sweep, one subfolder per job: its number, then its overrides.
    dir: runs/multirun/${now:%Y-%m-%d}/${now:%H-%M-%S}
    subdir: ${hydra.job.num}_${hydra.job.override_dirname}
  help:
    # The end of `python -m heural.run --help`: heural's exit codes, then Hydra's own footer.
    footer: |-
      Exit codes: 0 done; 1 a sweep with a failed job (each job's job.json says why) or a bug;
      2 bad input, one line on stderr; 3 a robot stuck past planner.stuck_bound, one line
      naming the step, the robot and its cells (robots on this layout block each other for good).

      Powered by Hydra (https://hydra.cc)
      Use --hydra-help to view Hydra specific help
  job_logging:
    # Hydra's job logging writes run.log in the run directory; the terminal gets the bare
    # messages, so the cost table stays readable, and run.log each with its time and source.
    formatters:
      plain:
        format: '%(message)s'
    handlers:
      console:
        formatter: plain
  callbacks:
    # After a sweep: one line per job, and exit 1 if any failed (heural/sweep.py).
    sweep_report:
      _target_: heural.sweep.SweepReport
  job:
    config:
      override_dirname:
        # A path would nest folders (a checkpoint, a map, a task list, a store); the job number keeps such jobs apart.
        exclude_keys: [policy.checkpoint, layout.map, dataset.file, logger.tracking_uri]
    # Stay in the directory the run was started from; outputs go to the run directory.
    chdir: false
