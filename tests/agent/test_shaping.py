"""The shaped reward charges the same total as equation 1, earlier."""

import numpy as np
import yaml

from heural.config import CONF_DIR, load_option
from heural.agent.shaping import AccruedWaiting
from heural.sim.world.distances import DistanceTable
from heural.sim.env.environment import WarehouseEnv
from heural.sim.world.layout import load_layout
from heural.sim.rules.params import SimParams
from heural.sim.setup import Setup
from heural.sim.world.settings import layout_from


def env(shaped: bool, charging: bool):
    layout = load_layout(layout_from(yaml.safe_load((CONF_DIR / "layout" / "open64.yaml").read_text())))
    dataset = load_option("dataset", "gauss")
    base = WarehouseEnv(Setup(layout, DistanceTable(layout.grid), SimParams(charging=charging), 4, 60), dataset)
    return AccruedWaiting(base) if shaped else base


def rollout(e, seed: int, actions) -> tuple[list[float], dict]:
    e.reset(seed=seed)
    rewards, i, done = [], 0, False
    while not done:
        _, reward, done, _, info = e.step(actions[i % len(actions)])
        rewards.append(reward)
        i += 1
    return rewards, info["summary"]


def test_the_shaped_return_is_the_paper_return():
    for charging in (True, False):
        for actions in ([0], [4, 1, 0, 2]):
            paper, summary = rollout(env(False, charging), 3, actions)
            shaped, same = rollout(env(True, charging), 3, actions)
            assert summary == same
            assert np.isclose(np.sum(shaped), np.sum(paper), rtol=1e-12, atol=0)
            assert np.isclose(np.sum(paper), -1e3 * summary["cost"], rtol=1e-12, atol=0)
            # The charge comes earlier: the shaped rewards are not the paper's step by step.
            assert not np.allclose(shaped, paper)
