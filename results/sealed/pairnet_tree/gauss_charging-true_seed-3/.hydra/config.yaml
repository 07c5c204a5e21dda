fleet: 10
la: 5
charging: true
tasks: 505
seed: 3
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
planner:
  name: astar
  ring: 1024
  slack: 64
  max_expansions: 20000
  clear_steps: 2
  max_backoff: 8
  stuck_bound: 2000
policy:
  name: pairnet
  checkpoint: null
  time_scale: 100.0
  hidden: 32
  head: 16
trainer:
  episodes: 56
  teacher_episodes: 8
  episodes_per_iteration: 12
  label_share: 0.5
  temperature: 0.0
  epochs: 30
  lr: 0.003
  minibatch_size: 256
  workers: 1
  validation_lists: 5
  teacher:
    base: bruteforce_aging
    horizon: 20
    information: arrived
    samples: 1
  teacher_width: 3
  expert_iteration: true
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
  sets: []
  test_seed: 481742732
  stream: test
  baselines:
  - fifo
  - lifo
  - bruteforce
  - greedy_cost
  - bruteforce_aging
  record: 0
  rrd: true
  validate: true
  max_record_mb: 1024
logger: null
