"""The learned agent: the HeuRAL-MATE network, rollout storage with compute_gae, the PPO update, checkpointing."""
