"""The trained HeuRAL-MATE agent behind the same interface as the baselines."""

import numpy as np
import torch

from heural.policies.base import Choice, Policy
from heural.rl.ppo import obs_to_tensor


class Learned(Policy):
    """A HeuralNet choosing the LA slot: the argmax of its logits (`greedy`), or a sample.

    `max_robots`, `time_scale` and `absent` shape the observation as in training, so an agent
    trained on N robots runs a smaller fleet with the rest masked (or, the paper's way,
    present with a huge wait); `heuristic` adds select_robot's estimates to the task rows.
    """

    def __init__(self, net: torch.nn.Module, name: str, *, greedy: bool, max_robots: int,
                 time_scale: float, absent: str = "mask", heuristic: bool = False):
        self.net = net.eval()
        self.name = name
        self.greedy = greedy
        self.max_robots, self.time_scale, self.absent, self.heuristic = max_robots, time_scale, absent, heuristic
        self.rng = torch.Generator()

    def reset(self, seed: int | None) -> None:
        self.rng.manual_seed(0 if seed is None else seed)

    @torch.no_grad()
    def choose(self, view) -> Choice:
        logits, _ = self.net(obs_to_tensor(view.observe(self.max_robots, self.time_scale, self.absent, self.heuristic)))
        probs = torch.softmax(logits, dim=-1)
        if self.greedy:
            slot = int(torch.argmax(logits))
        else:
            slot = int(torch.multinomial(probs, 1, generator=self.rng))
        return Choice(slot, np.asarray(probs))
