# Moderate distribution shift for a gauss-trained agent: the mean and the std of N(600, 50) are
# each scaled by their own factor drawn from U[1 - 0.3, 1 + 0.3], then drawn as gauss.
# Its keys, their defaults and ranges: heural/sim/world/settings.py GaussModerateDataset.
defaults:
  - /schema/dataset/gauss_moderate@_here_
  - _self_

name: gauss_moderate
mean: 600
std: 50
shift: 0.3
