hydra:
  run:
    dir: results/sealed/random/uniform_charging-false_seed-0
  sweep:
    dir: runs/multirun/${now:%Y-%m-%d}/${now:%H-%M-%S}
    subdir: ${hydra.job.num}_${hydra.job.override_dirname}
  launcher:
    _target_: hydra._internal.core_plugins.basic_launcher.BasicLauncher
  sweeper:
    _target_: hydra._internal.core_plugins.basic_sweeper.BasicSweeper
    max_batch_size: null
    params: null
  help:
    app_name: ${hydra.job.name}
    header: '${hydra.help.app_name} is powered by Hydra.

      '
    footer: 'Exit codes: 0 done; 1 a sweep with a failed job (each job''s job.json
      says why) or a bug;

      2 bad input, one line on stderr; 3 a robot stuck past planner.stuck_bound, one
      line

      naming the step, the robot and its cells (robots on this layout block each other
      for good).


      Powered by Hydra (https://hydra.cc)

      Use --hydra-help to view Hydra specific help'
    template: '${hydra.help.header}

      == Configuration groups ==

      Compose your configuration from those groups (group=option)


      $APP_CONFIG_GROUPS


      == Config ==

      Override anything in the config (foo.bar=value)


      $CONFIG


      ${hydra.help.footer}

      '
  hydra_help:
    template: 'Hydra (${hydra.runtime.version})

      See https://hydra.cc for more info.


      == Flags ==

      $FLAGS_HELP


      == Configuration groups ==

      Compose your configuration from those groups (For example, append hydra/job_logging=disabled
      to command line)


      $HYDRA_CONFIG_GROUPS


      Use ''--cfg hydra'' to Show the Hydra config.

      '
    hydra_help: ???
  hydra_logging:
    version: 1
    formatters:
      simple:
        format: '[%(asctime)s][HYDRA] %(message)s'
    handlers:
      console:
        class: logging.StreamHandler
        formatter: simple
        stream: ext://sys.stdout
    root:
      level: INFO
      handlers:
      - console
    loggers:
      logging_example:
        level: DEBUG
    disable_existing_loggers: false
  job_logging:
    version: 1
    formatters:
      simple:
        format: '[%(asctime)s][%(name)s][%(levelname)s] - %(message)s'
      plain:
        format: '%(message)s'
    handlers:
      console:
        class: logging.StreamHandler
        formatter: plain
        stream: ext://sys.stdout
      file:
        class: logging.FileHandler
        formatter: simple
        filename: ${hydra.runtime.output_dir}/${hydra.job.name}.log
    root:
      level: INFO
      handlers:
      - console
      - file
    disable_existing_loggers: false
  env: {}
  mode: RUN
  searchpath: []
  callbacks:
    sweep_report:
      _target_: heural.sweep.SweepReport
  output_subdir: .hydra
  overrides:
    hydra:
    - hydra.run.dir=results/sealed/random/uniform_charging-false_seed-0
    - hydra.mode=RUN
    task:
    - policy=random
    - seed=0
    - dataset=uniform
    - charging=false
    - eval.baselines=[]
    - eval.record=0
  job:
    name: run
    chdir: false
    override_dirname: charging=false,dataset=uniform,eval.baselines=[],eval.record=0,policy=random,seed=0
    id: ???
    num: ???
    config_name: config
    env_set: {}
    env_copy: []
    config:
      override_dirname:
        kv_sep: '='
        item_sep: ','
        exclude_keys:
        - policy.checkpoint
        - layout.map
        - dataset.file
  runtime:
    version: 1.3.8
    version_base: '1.3'
    cwd: /work/rebuild
    config_sources:
    - path: hydra.conf
      schema: pkg
      provider: hydra
    - path: heural.conf
      schema: pkg
      provider: main
    - path: ''
      schema: structured
      provider: schema
    output_dir: /work/rebuild/results/sealed/random/uniform_charging-false_seed-0
    choices:
      agent: null
      experiment: null
      logger: null
      eval: default
      trainer: ppo
      policy: random
      planner: astar
      battery: default
      layout: open64
      dataset: uniform
      hydra/env: default
      hydra/callbacks: null
      hydra/job_logging: default
      hydra/hydra_logging: default
      hydra/hydra_help: default
      hydra/help: default
      hydra/sweeper: basic
      hydra/launcher: basic
      hydra/output: default
  verbose: false
