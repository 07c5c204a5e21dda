# @package _global_
# The allocator at warehouse scale: 400 robots on the Moving AI map warehouse-10-20-10-2-1
# (161 x 63), PIBT, charging at docks sized to the fleet (README, "The allocator at warehouse scale"):
#   python -m heural.run experiment=warehouse_400 policy=fifo 'eval.baselines=[bruteforce_aging]'
#   python -m heural.run experiment=warehouse_400 agent=pairnet seed=0        # PairNet trained here
# experiment=warehouse_100 is the same at 100 robots. The runs of the README's table: analysis/rebuild.py.

defaults:
  - override /dataset: gauss
  - override /layout: movingai
  - override /planner: pibt

# Robots in the warehouse.
fleet: 400
# Look-ahead length K: the paper's 5 at every fleet (docs/choices.md, "The allocator at warehouse scale").
la: 5
# Tasks per episode: 20 a robot, as the scale benchmark's.
tasks: 8000
# Robots discharge and charge at docks.
charging: true
layout:
  map: warehouse-10-20-10-2-1.map
  # One dock per 8 robots (docs/model.md, The battery and the docks).
  n_docks: null
  robots_per_dock: 8
battery:
  # The scale benchmark's 0.1 % a move and dock rule (heural.bench.scale): docks booked ahead, the next
  # robot waiting beside its dock (docs/model.md, The battery and the docks).
  discharge_per_move: 0.1
  dock_rule: reserve
