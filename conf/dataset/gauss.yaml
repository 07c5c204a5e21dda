# The paper's Gaussian arrivals: t_gen ~ N(600, 50), rounded to whole seconds, clipped at 0.
# Its keys, their defaults and ranges: heural/sim/world/settings.py GaussDataset.
defaults:
  - /schema/dataset/gauss@_here_
  - _self_

name: gauss
mean: 600
std: 50
