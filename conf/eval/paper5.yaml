# The paper's protocol: 5 lists per test set, on the sealed stream; an ablation beside the default
# 25, which give a per-list test its power. eval=paper5 eval.test_seed=7357: 5 development lists.
# Its keys: heural/schema.py EvalConfig.
defaults:
  - default
  - _self_

lists: 5
