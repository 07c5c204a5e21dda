objective: best_validation_cost
direction: minimize
best_trial: 36
best_value: 31.007800000000003
best_params:
  trainer.lr: 0.00012930851887949066
  trainer.ent_coef: 0.022739512877840314
  trainer.vf_coef: 0.014153403927334971
  trainer.clip_coef: 0.12416313802417188
  trainer.update_epochs: 3
  trainer.num_steps: 128
  trainer.gamma: 0.9479452628164097
  trainer.reward_scale: 0.0064861884544592085
  trainer.reward: accrued_waiting
overrides: trainer.lr=0.00012930851887949066 trainer.ent_coef=0.022739512877840314 trainer.vf_coef=0.014153403927334971 trainer.clip_coef=0.12416313802417188 trainer.update_epochs=3 trainer.num_steps=128 trainer.gamma=0.9479452628164097 trainer.reward_scale=0.0064861884544592085 trainer.reward=accrued_waiting
complete: 40
counted: 40
n_trials: 40
