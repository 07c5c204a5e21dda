# The clairvoyant reference row: the tree planner whose forks know every task of the list,
# also those yet to arrive (heural/policies/rollout_tree.py). Not an online policy: it says how
# much room an online planner leaves (docs/choices.md, "The tree teacher and the clairvoyant
# reference"). eval.baselines=[...,rollout_tree_full].
defaults:
  - rollout_tree
  - _self_

information: full
# Every slot deepened (LA 5): the two-level search made exhaustive.
width: 5
