# HeuRAL-MATE: the paper's embedding/attention network trained by PPO (trainer/ppo.yaml).

# Policy name.
name: ppo
# A checkpoint to evaluate instead of training (a path; null: train, then evaluate the best one).
checkpoint: null
# Robot rows of the observation (null: the fleet); an agent runs any fleet up to it.
max_robots: null
# Seconds per unit of the observation's time features (> 0).
time_scale: 100.0
# How rows beyond the fleet are shown: mask (left out of the robot sum) or wait (the paper's huge wait).
absent: mask
# Task rows of the observation: paper (its 6 features) or heuristic (also select_robot's start
# wait, delivery time and TRTO for the task: an ablation, the paper's network pools robots first).
task_features: paper
# Width of the embeddings and attention layers: the paper's 16.
hidden: 16
# Width of the slot and value heads: the paper's 8.
head: 8
