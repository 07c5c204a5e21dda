"""Seed-pinned episode costs of the baselines on the development set's first "similar" list.

Any change to the simulator, the planner or a policy that moves these figures must be a
deliberate one: update the numbers and say why in the commit.
"""

import pytest

from heural.build import build, list_seed
from heural.config import load_option
from heural.policies.episode import run_episode
from heural.policies import make_policy
from heural.schema import DEVELOPMENT_STREAM
from heural.sim.world.datasets import generate

# (policy, charging) -> episode cost x 10^3 on open64, 10 robots, LA 5, 505 tasks, gauss list 0.
PINNED = {
    ("fifo", True): 31.2155,
    ("bruteforce", True): 30.163,
    ("greedy_cost", True): 31.4055,
    ("fifo", False): 27.539,
    ("bruteforce", False): 27.0025,
    ("greedy_cost", False): 27.31675,
}


@pytest.mark.parametrize("policy, charging", list(PINNED))
def test_pinned_cost_on_the_first_similar_list(compose_cfg, policy, charging):
    cfg = compose_cfg(f"charging={str(charging).lower()}", "tasks=505", "fleet=10")
    setup = build(cfg).setup
    dataset = generate(load_option("dataset", "gauss"), 505, setup.layout, 10, charging,
                       list_seed(DEVELOPMENT_STREAM, "gauss", 0))
    summary = run_episode(setup, make_policy(load_option("policy", policy)), dataset)
    assert summary["delivered"] == 505
    assert summary["cost"] == PINNED[policy, charging]
