# @package _global_
# make run's short default experiment, a few minutes on a laptop:
#   python -m heural.run experiment=quickstart
# The agent trains briefly on the default setup (gauss, open64, 10 robots, LA 5, 505 tasks,
# charging), then it and the baselines run on the test sets and its first episodes are recorded.

# A small budget: enough to see training move, far from the paper's 300 episodes.
trainer:
  # Training episodes.
  episodes: 40
  # Validation lists the best checkpoint is picked on.
  validation_lists: 2

# A demonstration, not a result: 5 lists of the development set, so that trying the code never
# draws the sealed test lists (docs/choices.md, "Which stream each choice was made on").
eval:
  lists: 5
  test_seed: 7357
