objective: best_validation_cost
direction: minimize
best_trial: 12
best_value: 31.011450000000004
best_params:
  trainer.lr: 0.00029188338453783907
  trainer.ent_coef: 0.0010210870851022976
  trainer.vf_coef: 0.10552310774434258
  trainer.clip_coef: 0.16890257572824274
  trainer.update_epochs: 4
  trainer.num_steps: 128
  trainer.gamma: 0.9561897076099733
  trainer.reward_scale: 0.0010803422492759109
  trainer.reward: accrued_waiting
overrides: trainer.lr=0.00029188338453783907 trainer.ent_coef=0.0010210870851022976 trainer.vf_coef=0.10552310774434258 trainer.clip_coef=0.16890257572824274 trainer.update_epochs=4 trainer.num_steps=128 trainer.gamma=0.9561897076099733 trainer.reward_scale=0.0010803422492759109 trainer.reward=accrued_waiting
complete: 40
counted: 40
n_trials: 40
