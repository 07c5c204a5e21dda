# The rollout planner searched one decision deeper over its best `width` first slots
# (heural/policies/rollout_tree.py); its width was chosen on the validation lists, its horizon is
# the rollout's (docs/choices.md, "The tree teacher and the clairvoyant reference").
# rollout_tree_full.yaml extends it into the clairvoyant reference row.
# Its keys, their defaults and ranges: heural/policies/settings.py TreeConfig.
name: rollout_tree
base: bruteforce_aging
horizon: 20
information: arrived
samples: 1
width: 3
