objective: best_validation_cost
direction: minimize
best_trial: 25
best_value: 31.037349999999996
best_params:
  trainer.lr: 0.00017601581221841296
  trainer.ent_coef: 0.005788503767959852
  trainer.vf_coef: 0.03666510757326352
  trainer.clip_coef: 0.15300829932440516
  trainer.update_epochs: 6
  trainer.num_steps: 256
  trainer.gamma: 0.9393426603421529
  trainer.reward_scale: 0.02435485432159115
  trainer.reward: accrued_waiting
overrides: trainer.lr=0.00017601581221841296 trainer.ent_coef=0.005788503767959852 trainer.vf_coef=0.03666510757326352 trainer.clip_coef=0.15300829932440516 trainer.update_epochs=6 trainer.num_steps=256 trainer.gamma=0.9393426603421529 trainer.reward_scale=0.02435485432159115 trainer.reward=accrued_waiting
complete: 27
counted: 27
n_trials: 40
