# The rollout planner searched one decision deeper over its best `width` first slots
# (heural/policies/rollout_tree.py); its width and horizon were chosen on the validation lists
# (docs/choices.md, "The tree teacher and the clairvoyant reference"). information=full makes it
# the clairvoyant reference row: eval.baselines=[...,rollout_tree_full].
# Its keys, their defaults and ranges: heural/policies/settings.py TreeConfig.
name: rollout_tree
base: bruteforce_aging
horizon: 20
information: arrived
samples: 1
width: 2
