# A uniformly random LA slot each decision, seeded per episode from the run's seed.

# Policy name, a key of heural.policies.POLICIES.
name: random
