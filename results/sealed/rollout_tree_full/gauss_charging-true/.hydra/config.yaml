fleet: 10
la: 5
charging: true
tasks: 505
seed: 0
resume: false
reward:
  alpha: 0.75
  beta: 1.0
  penalty: 25.0
  t_threshold: 75
sim:
  outstanding_per_robot: 1
  service_steps: 0
dataset:
  name: gauss
  kind: gauss
  mean: 600
  std: 50
  file: null
layout:
  name: open64
  map: open64.map
  docks:
  - - 0
    - 16
  - - 0
    - 47
  - - 63
    - 16
  - - 63
    - 47
  - - 16
    - 0
  - - 47
    - 0
  - - 16
    - 63
  - - 47
    - 63
  n_docks: null
  robots_per_dock: null
  origins: null
  destinations: null
battery:
  discharge_per_move: 0.15
  charge_factor: 16.0
  threshold: 30.0
  charge_to: 100.0
  rescue_steps: 300
  dock_rule: queue
  reserve: 10.0
  top_up: 0.0
planner:
  name: astar
  ring: 1024
  slack: 64
  max_expansions: 20000
  clear_steps: 2
  max_backoff: 8
  stuck_bound: 2000
policy:
  base: bruteforce_aging
  horizon: 20
  information: full
  samples: 1
  name: rollout_tree
  width: 5
trainer:
  episodes: 300
  validation_lists: 5
  reward: paper
  validate_every: 10
  gamma: 0.99
  gae_lambda: 0.95
  lr: 0.0003
  ent_coef: 0.001
  vf_coef: 0.0002
  minibatch_size: 32
  clip_coef: 0.2
  update_epochs: 4
  num_envs: 4
  num_steps: 128
  max_grad_norm: 0.5
  norm_adv: true
  anneal_lr: false
  clip_vloss: true
  target_kl: null
  reward_scale: 1.0
  seed: ${seed}
eval:
  lists: 25
  test_sets:
    gauss:
      similar: gauss
      moderately_different: gauss_moderate
      totally_different: uniform
    uniform:
      similar: uniform
      different: gauss
    gauss_moderate:
      similar: gauss_moderate
      different: gauss
  sets:
  - similar
  test_seed: 481742732
  stream: test
  baselines: []
  record: 0
  rrd: true
  validate: true
  max_record_mb: 1024
logger: null
