"""What a simulator needs from a multi-robot path planner that it drives one step at a time.

A `Solver` moves every robot one step per call and knows nothing of warehouses: no tasks,
batteries or docks. The simulator owns those rules and speaks to the solver in three arrays
over free-cell indices (heural.sim.world.grid): where each robot stands, where it should go, and
which robots must stay put this step. Whatever the solver keeps between steps (priorities,
committed paths, a reservation table) is its own state, which `state_dict` exports as plain
arrays and numbers, so that an episode using it can be forked and saved.

The contract of `step(pos, goal, fixed) -> next_pos`, for every solver:

- `pos`, `goal`: int32 [N], distinct free cells in `pos`; every goal reachable from its robot.
- `fixed`: bool [N]; `next_pos[j] == pos[j]` wherever it is set (charging, loading).
- A robot whose goal is its own cell is parked: it stays unless another robot needs its
  cell, and it may then be pushed aside (its goal is unchanged, so it comes back unless the
  simulator parks it where it was pushed).
- `next_pos[j]` is `pos[j]` or a 4-neighbour of it; no two robots share a cell in `next_pos`
  (vertex conflict) and no two swap cells (edge conflict). Rotations along a cycle of
  three or more robots are allowed, as in the validator.
- The goals may change between calls at will; the solver must not assume a robot reaches
  the goal it was given.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np


@runtime_checkable
class Solver(Protocol):
    """A step-wise multi-robot planner: one `step` call advances every robot one step."""

    def reset(self, pos: np.ndarray, seed: int) -> None:
        """Start an episode with the robots on `pos` (int32 [N]); `seed` fixes every tie-break."""

    def step(self, pos: np.ndarray, goal: np.ndarray, fixed: np.ndarray) -> np.ndarray:
        """The robots' cells one step on (a new int32 [N]), under the contract above."""

    def fork(self) -> Solver:
        """An independent copy that continues bit for bit as this one would, sharing the map."""

    def state_dict(self) -> dict:
        """Everything the episode has changed, as numpy arrays and numbers (copies)."""

    def load_state_dict(self, state: dict) -> None:
        """Continue from a `state_dict()` taken on a solver built for the same map."""
