# The paper's Gaussian arrivals: t_gen ~ N(600, 50), rounded to whole seconds, clipped at 0.

# Dataset name, used in run, episode and test-set file names.
name: gauss
# Generator: gauss | uniform | gauss_moderate.
kind: gauss
# Mean arrival time t_gen in seconds.
mean: 600
# Standard deviation of t_gen in seconds.
std: 50
# Parquet task list to load instead of generating (written by heural.sim.datasets.save_parquet); null generates from the seed.
file: null
