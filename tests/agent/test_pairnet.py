"""PairNet: its features worked out by hand on the tiny floor, the numpy and torch forwards agree,
robots are a set, slots permute, copies are never chosen, and the policy registry builds it.

The tiny floor is 8 x 5 with no obstacles (d is the Manhattan distance), one dock at (0, 4).
"""

import numpy as np
import pytest
import torch

from heural.agent.settings import PairSpec
from heural.agent.pairnet import COPY_LOGIT, PairNet, observe_pairs, pair_features, slot_features, soonest_robots
from heural.sim.rules.params import SimParams

# PairSpec's sizes (the one place they are written).
SIZES = dict(hidden=PairSpec.hidden, head=PairSpec.head)

# Three tasks at t = 0 (t_gen, ox, oy, dx, dy); robot 0 at (2, 0), robot 1 at (7, 4).
A, B, C = (0, 1, 0, 0, 0), (0, 3, 0, 1, 1), (0, 7, 4, 6, 4)
ROBOTS = [(2, 0), (7, 4)]
W_H = 8 + 5


def first_view(tiny_warehouse, tasks, la=3, robots=ROBOTS, charging=False):
    wh = tiny_warehouse(SimParams(la=la, charging=charging), tasks, robots)
    assert wh.next_decision()
    return wh.view()


def test_pair_features_are_select_robots_estimates_per_task_and_robot(tiny_warehouse):
    view = first_view(tiny_warehouse, [A, B, C])
    # d(robot, origin) + d(o, d): robot 0 finishes A, B, C at 2, 4, 10; robot 1 at 11, 11, 1.
    np.testing.assert_array_equal(view.estimates.completion, [[2, 11], [4, 11], [10, 1]])
    f = pair_features(view, time_scale=1.0)
    assert f.shape == (3, 2, 13) and f.dtype == np.float32
    np.testing.assert_array_equal(f[..., 0], 0)                                  # both free now
    np.testing.assert_array_equal(f[..., 1], [[2, 11], [4, 11], [10, 1]])
    np.testing.assert_allclose(f[..., 2], np.array([[1, 10], [1, 8], [9, 0]]) / W_H, rtol=1e-6)
    np.testing.assert_array_equal(f[..., 3], [[0, 9], [0, 7], [9, 0]])          # behind the task's best robot
    np.testing.assert_array_equal(f[..., 4], [[1, 10], [3, 10], [9, 0]])        # behind bruteforce's pair (C, 1)
    np.testing.assert_array_equal(f[..., 5], [[1, 0], [1, 0], [0, 1]])
    np.testing.assert_array_equal(f[..., 6], 0)
    np.testing.assert_array_equal(f[..., 7], 1)                                  # 100 % SOC, no charging
    np.testing.assert_array_equal(f[..., 8], 0)
    np.testing.assert_allclose(f[..., 9], [[2 / 3, 1 / 3]] * 3, rtol=1e-6)       # robot 0 is best for A and B
    np.testing.assert_allclose(f[..., 10], [[2 / 8, 7 / 8]] * 3, rtol=1e-6)
    np.testing.assert_allclose(f[..., 11], [[0, 4 / 5]] * 3, rtol=1e-6)
    # Losing its best robot costs A 11 - 2 = 9, B 11 - 4 = 7 (robot 0), C 10 - 1 = 9 (robot 1);
    # what taking robot j for slot i costs the others leaves slot i's own loss out.
    np.testing.assert_array_equal(f[..., 12], [[7, 9], [9, 9], [16, 0]])


def test_each_task_is_shown_its_soonest_robots_with_the_features_of_the_whole_fleet(tiny_warehouse):
    view = first_view(tiny_warehouse, [A, B, C])
    full = pair_features(view, time_scale=1.0)
    # Robot 0 is the soonest for A and B, robot 1 for C: one robot shown is select_robot's own.
    one = observe_pairs(view, 1.0, shown=1)["pairs"]
    np.testing.assert_array_equal(one, full[[0, 1, 2], [0, 0, 1]][:, None])
    assert (one[..., 5] == 1).all()
    # Columns 9 and 12 still count the robot left out: robot 0 is best for 2 of the 3 real slots.
    np.testing.assert_allclose(one[:2, 0, 9], 2 / 3, rtol=1e-6)
    # As many as the fleet, or more, or none given, is the whole fleet in its own order.
    for m in (2, 5):
        np.testing.assert_array_equal(observe_pairs(view, 1.0, shown=m)["pairs"], full)
    np.testing.assert_array_equal(observe_pairs(view, 1.0)["pairs"], full)
    assert [PairSpec(robots_per_task=m).rows(400) for m in (0, 16, 500)] == [400, 16, 400]


def test_ties_in_completion_are_shown_by_robot_index():
    np.testing.assert_array_equal(soonest_robots(np.array([[5, 3, 3, 1], [2, 2, 2, 2]]), 3), [[3, 1, 2], [0, 1, 2]])


def test_slot_features_are_age_penalty_time_carry_copies_places_and_step_cost(tiny_warehouse):
    view = first_view(tiny_warehouse, [A, B])
    s = slot_features(view, time_scale=1.0)
    assert s.shape == (3, 11) and s.dtype == np.float32
    np.testing.assert_array_equal(s[:, 0], 0)                                    # just entered
    np.testing.assert_array_equal(s[:, 1], 75)                                   # t_threshold left
    np.testing.assert_array_equal(s[:, 2], 0)
    np.testing.assert_allclose(s[:, 3], np.array([1, 3, 1]) / W_H, rtol=1e-6)    # slot 2 is a copy of A
    np.testing.assert_array_equal(s[:, 4], [0, 0, 1])
    np.testing.assert_allclose(s[:, 5:9], [[1 / 8, 0, 0, 0], [3 / 8, 0, 1 / 8, 1 / 5], [1 / 8, 0, 0, 0]], rtol=1e-6)
    np.testing.assert_array_equal(s[:, 9], [1, 1, 1])                            # TRTO 1, no wait, no penalty
    np.testing.assert_allclose(s[:, 10], 2 / 3, rtol=1e-6)
    np.testing.assert_array_equal(observe_pairs(view, 1.0)["real"], [1, 1, 0])


def test_a_robot_below_the_threshold_shows_its_charging_detour(tiny_warehouse):
    view = first_view(tiny_warehouse, [A, B, C], robots=[(2, 0, 30.0), (7, 4, 100.0)], charging=True)
    f = pair_features(view, time_scale=1.0)
    np.testing.assert_array_equal(f[..., 6], [[1, 0], [1, 0], [1, 0]])
    # Robot 0 goes to the dock (6 moves), charges from 29.1 % to 100 % at 2.4 % a step (30 steps).
    np.testing.assert_array_equal(f[:, 0, 0], [36, 36, 36])


def random_obs(b=3, k=5, n=4, seed=0):
    rng = np.random.default_rng(seed)
    pairs = rng.random((b, k, n, 13), dtype=np.float32)
    pairs[..., 5] = 0
    pairs[np.arange(b)[:, None], np.arange(k)[None], rng.integers(n, size=(b, k)), 5] = 1
    real = np.ones((b, k), dtype=np.float32)
    real[0, 3:] = 0
    return {"pairs": pairs, "slots": rng.random((b, k, 11), dtype=np.float32), "real": real}


def torch_logits(net, obs):
    with torch.no_grad():
        return net({key: torch.from_numpy(value) for key, value in obs.items()})[0].numpy()


def test_the_numpy_and_torch_forwards_agree():
    torch.manual_seed(0)
    net = PairNet(**SIZES)
    obs = random_obs()
    expected = torch_logits(net, obs)
    fast = net.inference()
    for i in range(3):
        np.testing.assert_allclose(fast.logits({key: value[i] for key, value in obs.items()}), expected[i],
                                   rtol=1e-5, atol=1e-5)


def test_gates_far_below_zero_still_give_finite_logits_that_agree_with_torch():
    """An attention whose every robot gate is far below 0 (here -40) is a weighted mean of tiny weights,
    not 0 / 0: the numpy forward stays finite and equal to torch's."""
    torch.manual_seed(0)
    net = PairNet(**SIZES)
    with torch.no_grad():
        net.robot_attention[2].weight.zero_()
        net.robot_attention[2].bias.fill_(-40.0)
    obs = random_obs()
    expected = torch_logits(net, obs)
    fast = net.inference()
    for i in range(3):
        logits = fast.logits({key: value[i] for key, value in obs.items()})
        assert np.isfinite(logits).all()
        np.testing.assert_allclose(logits, expected[i], rtol=1e-5, atol=1e-5)


def test_robots_are_a_set_slots_permute_and_copies_are_never_chosen():
    torch.manual_seed(1)
    net = PairNet(**SIZES)
    obs = random_obs()
    logits = torch_logits(net, obs)
    robots = {**obs, "pairs": obs["pairs"][:, :, ::-1].copy()}
    np.testing.assert_allclose(torch_logits(net, robots), logits, rtol=1e-5, atol=1e-5)
    order = np.array([2, 0, 1, 4, 3])  # row 0's copies stay behind its real slots
    order_0 = np.array([2, 0, 1, 3, 4])
    slots = {key: np.stack([value[0][order_0], *(v[order] for v in value[1:])]) for key, value in obs.items()}
    permuted = torch_logits(net, slots)
    np.testing.assert_allclose(permuted[0], logits[0][order_0], rtol=1e-5, atol=1e-5)
    np.testing.assert_allclose(permuted[1:], logits[1:, order], rtol=1e-5, atol=1e-5)
    assert (logits[0, 3:] < COPY_LOGIT / 2).all() and (logits[0, :3] > COPY_LOGIT / 2).all()


def test_a_fleet_of_any_size_runs_through_the_same_weights():
    torch.manual_seed(2)
    net = PairNet(**SIZES)
    for n in (1, 4, 20):
        logits = torch_logits(net, random_obs(n=n))
        assert logits.shape == (3, 5) and np.isfinite(logits[1:]).all()


def test_an_unbatched_observation_gives_k_logits_and_a_scalar_value():
    net = PairNet(hidden=8, head=4)
    obs = {key: torch.from_numpy(value[1]) for key, value in random_obs().items()}
    logits, value = net(obs)
    assert logits.shape == (5,) and value.shape == ()
    assert net.describe().startswith("PairNet: ") and "hidden 8, head 4" in net.describe()
