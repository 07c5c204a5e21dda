# The paper's uniform arrivals: t_gen ~ U[0, 1200), floored to whole seconds.

# Dataset name, used in run, episode and test-set file names.
name: uniform
# Generator: gauss | uniform | gauss_moderate.
kind: uniform
# Earliest arrival time t_gen in seconds (inclusive).
low: 0
# Latest arrival time t_gen in seconds (exclusive).
high: 1200
# Parquet task list to load instead of generating (written by heural.sim.datasets.save_parquet); null generates from the seed.
file: null
