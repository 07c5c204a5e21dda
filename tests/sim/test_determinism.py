"""The same seed gives the same episode, bit for bit (docs/model.md, Bad input and reproducibility), on both shipped layouts."""

from pathlib import Path

import pytest
import yaml

from heural.policies import RULES, make_policy
from heural.sim.world.datasets import generate
from heural.sim.world.distances import DistanceTable
from heural.sim.world.layout import load_layout
from heural.sim.rules.params import SimParams
from heural.sim.setup import Setup
from heural.sim.episode.warehouse import Warehouse
from heural.policies.settings import rule_options
from heural.sim.world.settings import layout_from
from heural.config import load_option

CONF = Path(__file__).resolve().parents[2] / "conf"
FLEET, TASKS = 10, 60


@pytest.fixture(scope="module", params=["open64", "sorting64"])
def world(request):
    layout = load_layout(layout_from(yaml.safe_load((CONF / "layout" / f"{request.param}.yaml").read_text())))
    return layout, DistanceTable(layout.grid)


def episode(world, policy_name: str, charging: bool, seed: int) -> dict:
    layout, distances = world
    dataset = generate(load_option("dataset", "gauss"), TASKS, layout, FLEET, charging, seed)
    wh = Warehouse(Setup(layout, distances, SimParams(la=5, charging=charging), FLEET, TASKS))
    wh.reset(dataset)
    policy = make_policy(rule_options(policy_name))
    policy.reset(seed)
    while wh.next_decision():
        view = wh.view()
        choice = policy.choose(view)
        wh.decide(choice.slot, view, choice.probs)
    return wh.summary()


@pytest.mark.parametrize("charging", [True, False])
@pytest.mark.parametrize("policy_name", RULES)
def test_same_seed_same_summary(world, policy_name, charging):
    first = episode(world, policy_name, charging, seed=3)
    assert first["delivered"] == TASKS
    assert episode(world, policy_name, charging, seed=3) == first


def test_another_seed_another_episode(world):
    assert episode(world, "fifo", True, seed=3) != episode(world, "fifo", True, seed=4)


def test_pinned_fifo_cost_open64():
    """Regression figures: fifo on open64, gauss seed 0, 60 tasks, 10 robots, no charging, K = 5."""
    layout = load_layout(layout_from(yaml.safe_load((CONF / "layout" / "open64.yaml").read_text())))
    summary = episode((layout, DistanceTable(layout.grid)), "fifo", False, seed=0)
    assert (summary["cost"], summary["trto"], summary["ttgt"], summary["penalty"]) == (3.23125, 1.609, 2.163, 0.0)
    assert (summary["makespan"], summary["moves"], summary["delivered"]) == (1029, 4162, 60)
