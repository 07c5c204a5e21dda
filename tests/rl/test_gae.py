"""compute_gae: hand-computed figures, its two limits (lambda 1 and 0), and the cut at dones."""

import numpy as np
import pytest
import torch

from heural.rl.gae import compute_gae

GAMMA, LAM = 0.9, 0.8


def discounted_returns(rewards, dones, last_value, gamma):
    """Monte Carlo returns per env, restarted after every done, bootstrapped from last_value at the end."""
    returns = np.zeros_like(rewards)
    running = last_value * (1.0 - dones[-1])
    for t in reversed(range(len(rewards))):
        running = rewards[t] + gamma * running * (1.0 - dones[t])
        returns[t] = running
    return returns


def random_rollout(seed, n_steps=7, n_envs=3):
    rng = np.random.default_rng(seed)
    rewards = rng.normal(size=(n_steps, n_envs))
    values = rng.normal(size=(n_steps, n_envs))
    dones = (rng.random((n_steps, n_envs)) < 0.3).astype(np.float64)
    return rewards, values, dones, rng.normal(size=n_envs)


def test_one_env_with_a_done_in_the_middle():
    # gamma 0.9, lambda 0.8 (gamma * lambda = 0.72); the episode ends with step 1.
    # t=2: delta = 3 + 0.9 * 2.0 - 1.5 = 3.3                      A = 3.3
    # t=1: done, no bootstrap: delta = 2 - 1.0 = 1.0             A = 1.0
    # t=0: delta = 1 + 0.9 * 1.0 - 0.5 = 1.4                      A = 1.4 + 0.72 * 1.0 = 2.12
    # returns = A + V = [2.62, 2.0, 4.8]
    rewards = np.array([[1.0], [2.0], [3.0]])
    values = np.array([[0.5], [1.0], [1.5]])
    dones = np.array([[0.0], [1.0], [0.0]])
    adv, ret = compute_gae(rewards, values, dones, np.array([2.0]), np.array([0.0]), GAMMA, LAM)
    np.testing.assert_allclose(adv[:, 0], [2.12, 1.0, 3.3], rtol=1e-12)
    np.testing.assert_allclose(ret[:, 0], [2.62, 2.0, 4.8], rtol=1e-12)


def test_two_envs():
    # env 0 is the case above. env 1 ends with the last step, so last_value 5.0 is not used:
    # t=2: delta = 1 - 0.6 = 0.4                                  A = 0.4
    # t=1: delta = 0 + 0.9 * 0.6 - 0.4 = 0.14                     A = 0.14 + 0.72 * 0.4 = 0.428
    # t=0: delta = 0 + 0.9 * 0.4 - 0.2 = 0.16                     A = 0.16 + 0.72 * 0.428 = 0.46816
    # returns = [0.66816, 0.828, 1.0]
    rewards = np.array([[1.0, 0.0], [2.0, 0.0], [3.0, 1.0]])
    values = np.array([[0.5, 0.2], [1.0, 0.4], [1.5, 0.6]])
    dones = np.array([[False, False], [True, False], [False, True]])
    adv, ret = compute_gae(rewards, values, dones, np.array([2.0, 5.0]), np.array([False, True]), GAMMA, LAM)
    np.testing.assert_allclose(adv, [[2.12, 0.46816], [1.0, 0.428], [3.3, 0.4]], rtol=1e-12)
    np.testing.assert_allclose(ret, [[2.62, 0.66816], [2.0, 0.828], [4.8, 1.0]], rtol=1e-12)


def test_torch_gives_the_numpy_figures():
    rewards, values, dones, last_value = random_rollout(0)
    last_done = np.array([0.0, 1.0, 0.0])
    adv_np, ret_np = compute_gae(rewards, values, dones, last_value, last_done, GAMMA, LAM)
    adv_t, ret_t = compute_gae(
        torch.tensor(rewards), torch.tensor(values), torch.tensor(dones).bool(),
        torch.tensor(last_value), torch.tensor(last_done), GAMMA, LAM,
    )
    assert isinstance(adv_t, torch.Tensor) and adv_t.dtype == torch.float64
    np.testing.assert_allclose(adv_t.numpy(), adv_np, rtol=1e-12)
    np.testing.assert_allclose(ret_t.numpy(), ret_np, rtol=1e-12)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_lambda_one_is_monte_carlo(seed):
    rewards, values, dones, last_value = random_rollout(seed)
    adv, ret = compute_gae(rewards, values, dones, last_value, np.zeros(3), GAMMA, 1.0)
    expected = discounted_returns(rewards, dones, last_value, GAMMA)
    np.testing.assert_allclose(ret, expected, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(adv, expected - values, rtol=1e-10, atol=1e-12)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_lambda_zero_is_the_td_error(seed):
    rewards, values, dones, last_value = random_rollout(seed)
    next_values = np.concatenate([values[1:], last_value[None]])
    adv, _ = compute_gae(rewards, values, dones, last_value, np.zeros(3), GAMMA, 0.0)
    np.testing.assert_allclose(adv, rewards + GAMMA * (1.0 - dones) * next_values - values, rtol=1e-12)


def test_nothing_crosses_a_done():
    rewards, values, dones, last_value = random_rollout(3)
    dones[:] = 0.0
    dones[3] = 1.0
    adv, ret = compute_gae(rewards, values, dones, last_value, np.zeros(3), GAMMA, LAM)
    # Whatever happens after the done, the steps up to it keep their figures.
    rewards[4:] += 100.0
    values[4:] -= 50.0
    adv2, ret2 = compute_gae(rewards, values, dones, last_value + 7.0, np.zeros(3), GAMMA, LAM)
    np.testing.assert_array_equal(adv2[:4], adv[:4])
    np.testing.assert_array_equal(ret2[:4], ret[:4])


def test_last_done_cuts_the_bootstrap():
    rewards, values, dones, last_value = random_rollout(4)
    dones[-1] = 0.0
    cut, _ = compute_gae(rewards, values, dones, last_value, np.ones(3), GAMMA, LAM)
    ended, _ = compute_gae(rewards, values, np.concatenate([dones[:-1], np.ones((1, 3))]), last_value,
                           np.zeros(3), GAMMA, LAM)
    np.testing.assert_array_equal(cut, ended)
