# The paper's uniform arrivals: t_gen ~ U[0, 1200), floored to whole seconds.
# Its keys, their defaults and ranges: heural/sim/world/settings.py UniformDataset.
defaults:
  - /schema/dataset/uniform@_here_
  - _self_

name: uniform
low: 0
high: 1200
