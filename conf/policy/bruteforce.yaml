# The paper's brute-force optimal baseline: the LA task x robot pair that finishes earliest by d.

# Policy name, a key of heural.policies.POLICIES.
name: bruteforce
