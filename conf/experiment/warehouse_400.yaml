# @package _global_
# The allocator at warehouse scale at 400 robots: experiment=warehouse_100's set-up (the Moving AI map
# warehouse-10-20-10-2-1, PIBT, charging at docks sized to the fleet), with four times the fleet:
#   python -m heural.run experiment=warehouse_400 policy=fifo 'eval.baselines=[bruteforce_aging]'
#   python -m heural.run experiment=warehouse_400 agent=pairnet seed=0        # PairNet trained here
# The runs of the README's table: analysis/rebuild.py.

defaults:
  - warehouse_100
  - _self_

# Robots in the warehouse.
fleet: 400
# Tasks per episode: 20 a robot.
tasks: 8000
