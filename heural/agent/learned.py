"""A trained agent behind the same interface as the baselines, and `load_agent`: the HeuRAL-MATE
network (`ppo`) or PairNet (`pairnet`)."""

from pathlib import Path

import numpy as np

from heural.agent import checkpoint
from heural.agent.network import HeuralNet
from heural.agent.pairnet import PairNet
from heural.agent.settings import AgentSpec, PairSpec
from heural.errors import ConfigError
from heural.policies.base import Choice, Policy, TrainedOn
from heural.sim.setup import Setup
from heural.sim.episode.view import DecisionView


class Learned(Policy):
    """A network (HeuralNet, PairNet) choosing the LA slot: the argmax of its logits (`greedy`), or a sample.

    The observation is shaped as in training (`spec`): an agent trained on N robots runs a
    smaller fleet with the rest masked (or, the paper's way, present with a huge wait). It
    decides through `HeuralNet.inference`, a numpy copy of the weights as they are when it is
    made: make a new one to act with weights trained further.
    """

    def __init__(self, net: HeuralNet | PairNet, spec: AgentSpec | PairSpec, fleet: int, *, greedy: bool,
                 name: str | None = None, trained_on: TrainedOn | None = None):
        self.net = net
        self.numpy = net.inference()
        self.spec = spec
        self.rows = spec.rows(fleet)
        self.greedy = greedy
        self.name = name or (spec.name if greedy else f"{spec.name}_sampled")
        self.trained_on = trained_on
        self.rng = np.random.default_rng(0)

    def reset(self, seed: int | None) -> None:
        self.rng = np.random.default_rng(0 if seed is None else seed)

    def observe(self, view: DecisionView) -> dict[str, np.ndarray]:
        return self.spec.observe(view, self.rows)

    def choose(self, view: DecisionView) -> Choice:
        logits = self.numpy.logits(self.observe(view)).astype(np.float64)
        probs = np.exp(logits - logits.max())
        probs /= probs.sum()
        if self.greedy:
            slot = int(np.argmax(logits))
        else:
            slot = min(int(np.searchsorted(np.cumsum(probs), self.rng.random(), side="right")), len(probs) - 1)
        return Choice(slot, probs)


def load_agent(setup: Setup, spec: AgentSpec | PairSpec, path: Path | str | None = None, *, greedy: bool = True) -> Learned:
    """The agent of checkpoint `path` (default: spec.checkpoint) for the run's setup; a checkpoint
    that is missing, unreadable or does not fit the spec is one ConfigError line."""
    path = path or spec.checkpoint
    if not path:
        raise ConfigError(f"policy {spec.name}: no checkpoint to load; set policy.checkpoint=PATH")
    net = spec.net(setup.params.charging)
    state = checkpoint.load(Path(path), net)
    return Learned(net, spec, setup.fleet, greedy=greedy, trained_on=state["trained_on"])


def from_config(options: AgentSpec | PairSpec, setup: Setup, greedy: bool = True) -> Learned:
    """make_policy's entry for `ppo` and `pairnet`: the policy's option, with policy.checkpoint set."""
    return load_agent(setup, options, greedy=greedy)
