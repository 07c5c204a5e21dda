# @package hydra.launcher
# A Slurm cluster through submitit, sized for one heural job (one training run, CPU only):
#   python -m heural.run -m hydra/launcher=slurm experiment=table1_gauss charging=true,false seed=0,1,2,3 \
#       hydra.launcher.partition=PARTITION
# Any other field of hydra/launcher=submitit_slurm (account, qos, setup, ...) overrides the same way.

defaults:
  - submitit_slurm

# Minutes before Slurm stops a job: a 300-episode training and its evaluation take about 10 here.
timeout_min: 60
# Cores per job: the network runs on one thread, the simulator on another.
cpus_per_task: 2
# Memory per job in GB: a run peaks below 1.
mem_gb: 4
# Jobs of one sweep that may run at once.
array_parallelism: 64
# The cluster's partition (null: its default).
partition: null
