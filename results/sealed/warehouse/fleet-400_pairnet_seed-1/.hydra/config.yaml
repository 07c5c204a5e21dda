fleet: 400
la: 5
charging: true
tasks: 8000
seed: 1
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
  name: movingai
  map: warehouse-10-20-10-2-1.map
  docks: auto
  n_docks: null
  robots_per_dock: 8
  origins: null
  destinations: null
battery:
  discharge_per_move: 0.1
  charge_factor: 16.0
  threshold: 30.0
  charge_to: 100.0
  rescue_steps: 300
  dock_rule: reserve
  reserve: 10.0
  top_up: 0.0
planner:
  name: pibt
  swap: true
  seed: 0
  stuck_bound: 2000
policy:
  name: pairnet
  checkpoint: null
  time_scale: 100.0
  hidden: 32
  head: 16
  robots_per_task: 8
trainer:
  episodes: 6
  teacher_episodes: 2
  episodes_per_iteration: 2
  label_share: 0.1
  temperature: 0.0
  epochs: 30
  lr: 0.003
  minibatch_size: 256
  workers: 1
  validation_lists: 2
  teacher:
    base: bruteforce_aging
    horizon: 20
    information: arrived
    samples: 1
  teacher_width: 0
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
