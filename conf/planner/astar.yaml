# Space-time A* per leg against a reservation table (docs/model.md, The planners): the paper's set-ups, the default.

# The planner (astar | pibt); it names the motion part that moves the robots (heural.sim.setup.MOTIONS).
name: astar
# Steps the reservation ring spans; a plan is at most this long (a power of two, >= 64).
ring: 1024
# Search horizon beyond max(d(start, goal), earliest allowed arrival) (integer >= 1).
slack: 64
# Expansions one search may make before it gives up and the robot waits (integer >= 100).
max_expansions: 20000
# Steps a parked robot is given to clear a cell before a plan through it may enter (integer >= 1).
clear_steps: 2
# Longest wait between two tries of a robot whose plans keep failing; it doubles from 1 (integer >= 1).
max_backoff: 8
# Steps a robot may fail to find any path before the episode stops as stuck (integer >= 1).
stuck_bound: 2000
