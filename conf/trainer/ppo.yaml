# Clipped PPO with GAE (heural/rl/ppo.py, SPEC section 6): the keys of PPOConfig, with its
# defaults (the paper's values where it gives them, else CleanRL's), plus the training budget.

# Training budget in episodes of the warehouse env, a fresh task list each: the paper's 300
# (integer >= 0; 0 evaluates the agent of policy.checkpoint without training, as Tables 4-6 do).
episodes: 300
# Validation-stream task lists the agent is scored on during training (integer >= 1): 5, as a test set has.
validation_lists: 5
# Reward learned from: paper (equation 1, charged when a task is chosen) or accrued_waiting
# (LA waiting charged as it accrues; same episode return, heural/rl/shaping.py). Tables report equation 1.
reward: paper
# Episodes between two validations; the best validated checkpoint is the one evaluated (integer >= 1).
validate_every: 10
# Discount per decision: the paper's 0.99.
gamma: 0.99
# GAE lambda: the paper's 0.95.
gae_lambda: 0.95
# Adam learning rate: the paper's 3e-4.
lr: 3.0e-4
# Entropy bonus coefficient: the paper's 0.001.
ent_coef: 0.001
# Value loss coefficient: the paper's 0.0002.
vf_coef: 0.0002
# Samples per minibatch: the paper's 32.
minibatch_size: 32
# Clip range of the probability ratio: SPEC's 0.2 (the PPO paper's and CleanRL's).
clip_coef: 0.2
# Passes over each rollout per update (integer >= 1): CleanRL's 4.
update_epochs: 4
# Warehouse envs stepped side by side in the vector env (integer >= 1): CleanRL's 4.
num_envs: 4
# Decisions per env per rollout (integer >= 1): CleanRL's 128.
num_steps: 128
# Largest global gradient norm before a step: CleanRL's 0.5.
max_grad_norm: 0.5
# Normalise advantages per minibatch (bool): CleanRL's true.
norm_adv: true
# Decay lr linearly to 0 over the run (bool): false, the paper names a constant lr.
anneal_lr: false
# Clip the value update around the rollout's values as the policy's (bool): CleanRL's true.
clip_vloss: true
# Stop an update's epochs once approx_kl exceeds this (null: never): CleanRL's null.
target_kl: null
# Factor on the rewards the trainer learns from (> 0): 1.0, the paper's equation 1 as it is; the
# episode's returns are in the thousands, so 0.01 puts values on the scale a value head fits easily.
reward_scale: 1.0
# Seed of action sampling, minibatch order and env resets: the run's seed.
seed: ${seed}
