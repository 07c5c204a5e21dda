# The development set: the test stream every choice before the sealed one was measured on
# (docs/choices.md, "Which stream each choice was made on"). Its figures are labelled
# `development` in eval.parquet, never a test result. Its keys: heural/schema.py EvalConfig.
defaults:
  - default
  - _self_

test_seed: 7357
