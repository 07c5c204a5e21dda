"""HeuralNet: shapes, the exact parameter count, permutation symmetry, masking, the paper's wait trick, gradients, seeding.

Observations are random arrays of the shapes `observe` produces, except for the last test,
which runs the network on the real env's observations in both absent modes.
"""

from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import torch
import yaml

from heural.agent.network import HeuralNet, describe, parameter_count
from heural.agent.settings import AgentSpec
from heural.rl.rollout import obs_to_tensor as obs_to_tensors
from heural.sim.world.distances import DistanceTable
from heural.sim.env.environment import WarehouseEnv
from heural.sim.world.layout import load_layout
from heural.sim.env.observation import ABSENT_WAIT
from heural.sim.rules.params import SimParams
from heural.sim.setup import Setup
from heural.sim.world.settings import layout_from
from heural.config import load_option

# The paper's network: AgentSpec's sizes (the one place they are written), on the paper's task features.
PAPER = dict(hidden=AgentSpec.hidden, head=AgentSpec.head, heuristic=False)

CONF = Path(__file__).resolve().parents[2] / "conf"


def random_obs(rng, k, n, features, batch=None, present=None):
    """Observation arrays in [0, 1) with the first `present` robots (all by default) unmasked."""
    lead = () if batch is None else (batch,)
    mask = np.zeros((*lead, n), np.float32)
    mask[..., :n if present is None else present] = 1.0
    return {
        "tasks": rng.random((*lead, k, 6), dtype=np.float32),
        "robots": rng.random((*lead, n, features), dtype=np.float32),
        "robot_mask": mask,
    }


def run(net, obs):
    with torch.no_grad():
        return net(obs_to_tensors(obs))


@pytest.fixture
def net4():
    torch.manual_seed(0)
    return HeuralNet(4, **PAPER)


@pytest.mark.parametrize("features", [3, 4])
@pytest.mark.parametrize("k", [5, 3])
@pytest.mark.parametrize("n", [10, 20])
def test_shapes_batched_and_unbatched(features, k, n):
    torch.manual_seed(0)
    net = HeuralNet(features, **PAPER)
    rng = np.random.default_rng(0)
    logits, value = run(net, random_obs(rng, k, n, features, batch=7))
    assert logits.shape == (7, k) and value.shape == (7,)
    obs = random_obs(rng, k, n, features)
    logits, value = run(net, obs)
    assert logits.shape == (k,) and value.shape == ()
    batched_logits, batched_value = run(net, {key: a[None] for key, a in obs.items()})
    torch.testing.assert_close(batched_logits[0], logits)
    torch.testing.assert_close(batched_value[0], value)


def test_parameter_count_is_the_papers_network():
    # Each Linear(a, b) has a * b + b parameters; hidden 16, head 8:
    #   robot encoder   4*16+16 + 16*16+16 =  80 + 272 = 352  (3 features: 64 + 272 = 336)
    #   robot attention 16*16+16 + 16*1+1  = 272 +  17 = 289
    #   task encoder    6*16+16 + 16*16+16 = 112 + 272 = 384
    #   task attention                                 = 289
    #   slot head       48*8+8 + 8*1+1     = 392 +   9 = 401
    #   value head      32*8+8 + 8*1+1     = 264 +   9 = 273
    #   total, charging: 352 + 289 + 384 + 289 + 401 + 273 = 1988; without: 1988 - 16 = 1972
    assert parameter_count(HeuralNet(4, **PAPER)) == 1988
    assert parameter_count(HeuralNet(3, **PAPER)) == 1972
    assert describe(HeuralNet(4, **PAPER)) == "HeuralNet: 1,988 parameters (robot features 4, hidden 16, head 8)"
    # hidden 32, head 4: 4*32+32 + 32*32+32 + 32*32+32 + 32+1 + 6*32+32 + 32*32+32 + 32*32+32 + 32+1
    #   + 96*4+4 + 4+1 + 64*4+4 + 4+1 = 160 + 1056 + 1056 + 33 + 224 + 1056 + 1056 + 33 + 388 + 5 + 260 + 5
    assert parameter_count(HeuralNet(4, hidden=32, head=4, heuristic=False)) == 5332
    # heuristic task features: 3 more inputs to the task encoder's first layer, 3 x 16 more weights.
    assert parameter_count(HeuralNet(4, hidden=PAPER['hidden'], head=PAPER['head'], heuristic=True)) == 1988 + 48


def test_robots_shuffled_change_nothing(net4):
    rng = np.random.default_rng(1)
    obs = random_obs(rng, 5, 10, 4, batch=3, present=7)
    perm = rng.permutation(10)
    shuffled = {**obs, "robots": obs["robots"][:, perm], "robot_mask": obs["robot_mask"][:, perm]}
    logits, value = run(net4, obs)
    logits_s, value_s = run(net4, shuffled)
    torch.testing.assert_close(logits_s, logits)
    torch.testing.assert_close(value_s, value)


def test_permuted_slots_permute_the_logits(net4):
    rng = np.random.default_rng(2)
    obs = random_obs(rng, 5, 10, 4, batch=3)
    perm = np.array([3, 0, 4, 1, 2])
    logits, value = run(net4, obs)
    logits_p, value_p = run(net4, {**obs, "tasks": obs["tasks"][:, perm]})
    torch.testing.assert_close(logits_p, logits[:, perm])
    torch.testing.assert_close(value_p, value)
    assert not torch.allclose(logits_p, logits)


def test_masked_robots_change_nothing_and_present_ones_do(net4):
    rng = np.random.default_rng(3)
    small = random_obs(rng, 5, 4, 4, batch=2)
    padded = random_obs(rng, 5, 10, 4, batch=2, present=4)
    padded["tasks"] = small["tasks"]
    padded["robots"][:, :4] = small["robots"]
    padded["robots"][:, 4:] *= 1e6
    logits, value = run(net4, small)
    logits_p, value_p = run(net4, padded)
    torch.testing.assert_close(logits_p, logits)
    torch.testing.assert_close(value_p, value)

    padded["robots"][:, 4:] /= 1e6
    padded["robot_mask"][:, 4] = 1.0
    logits_1, value_1 = run(net4, padded)
    assert not torch.allclose(logits_1, logits)
    assert not torch.allclose(value_1, value)


def test_no_robot_present_still_gives_finite_outputs(net4):
    obs = random_obs(np.random.default_rng(4), 5, 10, 4, present=0)
    logits, value = run(net4, obs)
    assert torch.isfinite(logits).all() and torch.isfinite(value)


@pytest.mark.parametrize("features", [3, 4])
def test_wait_trick_is_finite_and_differs_from_masking(features):
    """The paper shows absent robots as present ones with a huge wait; the masked version leaves them out.

    Both are deterministic functions of the observation, so either is reproducible, and they
    run on the same network, so their results are comparable; but they are different inputs
    (the wait rows still add a_j E^R_j to the robot sum), hence different outputs.
    """
    torch.manual_seed(0)
    net = HeuralNet(features, **PAPER)
    masked = random_obs(np.random.default_rng(5), 5, 10, features, batch=2, present=4)
    masked["robots"][:, 4:] = 0.0
    wait = {key: a.copy() for key, a in masked.items()}
    wait["robot_mask"][:] = 1.0
    wait["robots"][:, 4:, 2] = ABSENT_WAIT
    if features == 4:
        wait["robots"][:, 4:, 3] = 1.0
    logits_w, value_w = run(net, wait)
    logits_m, value_m = run(net, masked)
    assert torch.isfinite(logits_w).all() and torch.isfinite(value_w).all()
    assert not torch.allclose(logits_w, logits_m)
    assert not torch.allclose(value_w, value_m)
    torch.testing.assert_close(run(net, wait)[0], logits_w, rtol=0, atol=0)


def test_gradients_reach_every_parameter(net4):
    obs = obs_to_tensors(random_obs(np.random.default_rng(6), 5, 10, 4, batch=16, present=8))
    logits, value = net4(obs)
    dist = torch.distributions.Categorical(logits=logits)
    action = torch.arange(16) % 5
    loss = -dist.log_prob(action).mean() - 0.001 * dist.entropy().mean() + ((value - 1.0) ** 2).mean()
    loss.backward()
    for name, p in net4.named_parameters():
        assert p.grad is not None and p.grad.abs().sum() > 0, name


def test_same_seed_same_parameters():
    def params(seed):
        torch.manual_seed(seed)
        return [p.detach().clone() for p in HeuralNet(4, **PAPER).parameters()]

    assert all(torch.equal(a, b) for a, b in zip(params(7), params(7)))
    assert not all(torch.equal(a, b) for a, b in zip(params(7), params(8)))


def test_obs_to_tensors_keeps_the_batch_and_casts_to_float32():
    obs = {"tasks": np.zeros((3, 5, 6)), "robots": np.ones((3, 10, 4), np.float32), "robot_mask": np.ones((3, 10))}
    tensors = obs_to_tensors(obs)
    assert {key: tuple(t.shape) for key, t in tensors.items()} == {key: a.shape for key, a in obs.items()}
    assert all(t.dtype == torch.float32 for t in tensors.values())


@pytest.mark.filterwarnings("ignore:.*maximum value is infinity")
def test_runs_on_the_env_in_both_absent_modes_and_a_vector_env():
    """Masked padding reproduces the unpadded fleet's outputs on real observations; the wait trick does not."""
    layout = load_layout(layout_from(yaml.safe_load((CONF / "layout" / "open64.yaml").read_text())))
    distances = DistanceTable(layout.grid)
    gauss = load_option("dataset", "gauss")

    def make(**kwargs):
        return WarehouseEnv(Setup(layout, distances, SimParams(la=5, charging=True), 4, 20), gauss, **kwargs)

    torch.manual_seed(0)
    net = HeuralNet(4, **PAPER)
    exact = run(net, make().reset(seed=1)[0])
    masked = run(net, make(max_robots=7).reset(seed=1)[0])
    wait = run(net, make(max_robots=7, absent="wait").reset(seed=1)[0])
    torch.testing.assert_close(masked, exact)
    assert not torch.allclose(wait[0], exact[0])

    envs = gym.vector.SyncVectorEnv([lambda: make(max_robots=7) for _ in range(2)])
    obs, _ = envs.reset(seed=[1, 2])
    logits, value = run(net, obs)
    assert logits.shape == (2, 5) and value.shape == (2,)
    torch.testing.assert_close(logits[0], exact[0])
    envs.close()


@pytest.mark.parametrize("robot_features, heuristic", [(4, False), (3, False), (4, True)])
def test_numpy_inference_gives_the_torch_logits(robot_features, heuristic):
    torch.manual_seed(3)
    net = HeuralNet(robot_features, hidden=PAPER['hidden'], head=PAPER['head'], heuristic=heuristic)
    rng = np.random.default_rng(0)
    for n in (1, 10, 20):
        obs = {"tasks": rng.random((5, 9 if heuristic else 6), dtype=np.float32),
               "robots": rng.random((n, robot_features), dtype=np.float32),
               "robot_mask": (rng.random(n) < 0.7).astype(np.float32)}
        with torch.no_grad():
            expected, _ = net({k: torch.from_numpy(v) for k, v in obs.items()})
        got = net.inference().logits(obs)
        np.testing.assert_allclose(got, expected.numpy(), rtol=1e-5, atol=1e-6)
        assert got.dtype == np.float32 and int(np.argmax(got)) == int(torch.argmax(expected))


def test_the_compiled_logits_of_copies_of_slot_0_are_equal_so_greedy_takes_slot_0(net4):
    """The LA pads itself with copies of slot 0: the same row gives the same logit, and a tie goes to slot 0."""
    rng = np.random.default_rng(4)
    fast = net4.inference()
    for la_size in (1, 2, 4):
        tasks = rng.random((5, 6), dtype=np.float32)
        tasks[la_size:] = tasks[0]
        obs = {"tasks": tasks, "robots": rng.random((10, 4), dtype=np.float32), "robot_mask": np.ones(10, np.float32)}
        logits = fast.logits(obs)
        assert (logits[la_size:] == logits[0]).all()
        with torch.no_grad():
            expected, _ = net4({k: torch.from_numpy(v) for k, v in obs.items()})
        np.testing.assert_allclose(logits, expected.numpy(), rtol=1e-5, atol=1e-6)
        if la_size == 1:
            assert int(np.argmax(logits)) == 0
