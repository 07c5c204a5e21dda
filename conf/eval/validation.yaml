# The validation lists, where choices are made: list i of dataset D is SeedSequence((2, crc32(D), i)),
# the very lists the trainers validate on (their first trainer.validation_lists), labelled `validation`
# in eval.parquet. A trained agent's best.pt was picked on those first lists, so its figure there
# flatters it: compare rules and planners here, agents on lists past trainer.validation_lists.
# Its keys: heural/schema.py EvalConfig.
defaults:
  - default
  - _self_

stream: validation
lists: 5
