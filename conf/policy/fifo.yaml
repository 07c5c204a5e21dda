# The paper's FIFO baseline: always the task that entered the look-ahead first.

# Policy name, a key of heural.policies.POLICIES.
name: fifo
