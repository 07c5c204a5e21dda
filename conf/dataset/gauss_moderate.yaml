# Moderate distribution shift for a gauss-trained agent: the mean and the std of N(600, 50) are
# each scaled by their own factor drawn from U[1 - shift, 1 + shift], then drawn as gauss.

# Dataset name, used in run, episode and test-set file names.
name: gauss_moderate
# Generator: gauss | uniform | gauss_moderate.
kind: gauss_moderate
# Mean arrival time t_gen in seconds before scaling.
mean: 600
# Standard deviation of t_gen in seconds before scaling.
std: 50
# Half-width of the scale factors' range: factors ~ U[1 - shift, 1 + shift], allowed [0, 1).
shift: 0.3
# Parquet task list to load instead of generating (written by heural.sim.datasets.save_parquet); null generates from the seed.
file: null
