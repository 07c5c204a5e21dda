# The rollout planner seeing what the agent sees: the LA's tasks; the buffer behind it and the
# future redrawn (heural/policies/rollout.py). Its samples and horizon were chosen on the
# validation lists (docs/choices.md, "The rollout planner"). eval.baselines=[...,rollout_la_only].
# Its keys, their defaults and ranges: policy=rollout's (heural/policies/settings.py RolloutConfig).
defaults:
  - rollout
  - _self_

horizon: 5
information: la_only
samples: 4
