"""The world an episode runs in: the floor (grid, layout), its distances, and the datasets drawn or read on it."""
