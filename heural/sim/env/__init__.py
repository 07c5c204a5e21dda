"""The Gymnasium environment around the episode, and the agent's observation of a decision."""
