# @package _global_
# A search over the paper's agent's PPO hyperparameters (docs/search.md), at the paper's budget of
# 300 training episodes a trial (trainer.episodes' default):
#   python -m heural.run -m hparams_search=ppo [hydra/launcher=joblib] [hydra.sweep.dir=DIR]
# Each trial trains and returns its best validation cost (x 10^3; train.csv, checkpoints/best.pt); no
# test list is played. The study is study.db in hydra.sweep.dir: the same command with the same
# folder resumes it. The sweeper's keys: hydra_plugins/heural_optuna/optuna_sweeper.py.
# Equation 1's weights (reward.*) are not searched: they define the cost that is measured.
defaults:
  - override /policy: ppo
  - override /trainer: ppo
  - override /hydra/sweeper: optuna

hydra:
  # A search is a sweep: -m may be left out.
  mode: MULTIRUN
  sweep:
    # A trial's folder is its number; its parameters are in trials.csv (they would make too long a name).
    subdir: ${hydra.job.num}
  sweeper:
    direction: minimize
    n_trials: 40
    # Trials asked at once: two side by side on the 2 cores of hydra/launcher=joblib.
    n_jobs: 2
    sampler:
      _target_: optuna.samplers.TPESampler
      # The run's seed.
      seed: ${seed}
      # Random trials before TPE models the others: Optuna's default.
      n_startup_trials: 10
    params:
      # Around the paper's values (lr 3e-4, ent_coef 0.001, vf_coef 0.0002, gamma 0.99) and CleanRL's
      # (clip_coef 0.2, update_epochs 4, num_steps 128); reward_scale 1 is the raw reward.
      trainer.lr: tag(log, interval(1e-5, 3e-3))
      trainer.ent_coef: tag(log, interval(1e-4, 0.1))
      trainer.vf_coef: tag(log, interval(1e-4, 1.0))
      trainer.clip_coef: interval(0.1, 0.3)
      trainer.update_epochs: int(interval(1, 10))
      trainer.num_steps: choice(32, 64, 128, 256)
      trainer.gamma: interval(0.9, 0.999)
      trainer.reward_scale: tag(log, interval(1e-3, 1.0))
      # The reward shaping: equation 1 as the paper charges it, or its waiting charged as it accrues.
      trainer.reward: choice(paper, accrued_waiting)
