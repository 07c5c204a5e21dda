# The myopic optimum of equation 1: the LA task whose step cost, with select_robot's robot, is lowest.

# Policy name, a key of heural.policies.POLICIES.
name: greedy_cost
