# @package _global_
# A search over PairNet's DAgger training and its rollout teacher (docs/search.md), at DAgger's
# default budget of 56 labelled task lists a trial:
#   python -m heural.run -m hparams_search=pairnet [hydra/launcher=joblib] [hydra.sweep.dir=DIR]
# Each trial trains and returns the student's best validation cost (x 10^3); no test list is played.
# The study is study.db in hydra.sweep.dir: the same command with the same folder resumes it.
defaults:
  - override /policy: pairnet
  - override /trainer: dagger
  - override /hydra/sweeper: optuna

hydra:
  # A search is a sweep: -m may be left out.
  mode: MULTIRUN
  sweep:
    # A trial's folder is its number; its parameters are in trials.csv.
    subdir: ${hydra.job.num}
  sweeper:
    direction: minimize
    n_trials: 40
    # DAgger labels with trainer.workers=2 processes: one trial at a time fills the 2 cores.
    n_jobs: 1
    sampler:
      _target_: optuna.samplers.TPESampler
      seed: ${seed}
      n_startup_trials: 10
    params:
      # Around DAgger's defaults (heural/agent/settings.py DaggerConfig: lr 3e-3, 30 epochs, one-hot targets,
      # half the student's decisions labelled, expert iteration) and the teacher's (bruteforce_aging
      # played 20 decisions deep, forks that know the tasks arrived).
      trainer.lr: tag(log, interval(3e-4, 3e-2))
      trainer.epochs: int(interval(5, 60))
      trainer.temperature: choice(0, 1, 5, 25)
      trainer.label_share: interval(0.25, 1.0)
      trainer.expert_iteration: choice(true, false)
      trainer.teacher.base: choice(bruteforce_aging, bruteforce, greedy_cost, fifo)
      trainer.teacher.horizon: int(interval(5, 40))
      trainer.teacher.information: choice(arrived, full)
      trainer.teacher_width: choice(0, 2)
