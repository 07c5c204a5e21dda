# Bruteforce, but a task about to pass reward t_threshold in the LA is taken first (the oldest such).

# Policy name, a key of heural.policies.POLICIES.
name: bruteforce_aging
# Steps before t_threshold from which an LA task counts as about to be penalised (integer >= 0).
lead: 10
