"""analysis.stats on small hand-made lists whose answers are known, and the interval's coverage by simulation."""

import math

import numpy as np
import pytest

from analysis.stats import Comparison, can_decide, compare, fields, min_p, t_interval, verdict, wilcoxon_p

# t(0.975) with 2 and 4 degrees of freedom.
T2, T4 = 4.302652729749464, 2.7764451051977987


def test_five_lists_all_one_sign_are_a_tie_at_the_smallest_p():
    # Every list 10 % cheaper: the interval is that one value, yet 5 lists cannot give p below 2 / 32.
    c = compare([9, 18, 27, 36, 45], [10, 20, 30, 40, 50])
    assert c == Comparison(mean_a=27.0, mean_b=30.0, improvement=10.0, low=10.0, high=10.0, p=0.0625,
                           verdict="tie", lists=5)


def test_six_lists_all_one_sign_can_be_better():
    c = compare([9, 18, 27, 36, 45, 54], [10, 20, 30, 40, 50, 60])
    assert (c.improvement, c.low, c.high, c.p, c.verdict, c.lists) == (10.0, 10.0, 10.0, 0.03125, "better", 6)
    worse = compare([10, 20, 30, 40, 50, 60], [9, 18, 27, 36, 45, 54])
    assert (worse.p, worse.verdict) == (0.03125, "worse")


def test_the_t_interval_on_known_numbers():
    # B = 10 on every list: u_l = 10 (9 - a_l) = +10, 0, -10, sd 10, so 10 % ± t(2) x 10 / sqrt(3).
    low, high = t_interval([8, 9, 10], [10, 10, 10])
    half = T2 * 10 / math.sqrt(3)
    assert (low, high) == pytest.approx((10 - half, 10 + half), abs=1e-9)
    c = compare([8, 9, 10], [10, 10, 10])
    # Differences 2, 1, 0: the zero ranked and dropped, 2 of the 4 sign patterns of the other two as extreme.
    assert (c.improvement, c.p, c.verdict) == (10.0, 0.5, "tie")


def test_the_t_interval_linearises_the_ratio():
    # A = 9, B = 10, R = 0.9: u_l = 100 (0.9 b_l - a_l) / 10 = 10 (0.9 b_l - a_l) = -8, +27, -20, +10, -9.
    a, b = [8.0, 9.0, 11.0, 8.0, 9.0], [8.0, 13.0, 10.0, 10.0, 9.0]
    u = np.array([-8.0, 27.0, -20.0, 10.0, -9.0])
    half = T4 * u.std(ddof=1) / math.sqrt(5)
    assert t_interval(a, b) == pytest.approx((10 - half, 10 + half), abs=1e-9)


def test_every_difference_zero_is_a_tie_with_p_one():
    c = compare([10, 12, 11, 13], [10, 12, 11, 13])
    assert (c.improvement, c.low, c.high, c.p, c.verdict) == (0.0, 0.0, 0.0, 1.0, "tie")


def test_one_list_has_no_interval_and_is_a_tie():
    c = compare([9], [10])
    assert c.improvement == 10.0 and math.isnan(c.low) and math.isnan(c.high)
    assert (c.p, c.verdict, c.lists) == (1.0, "tie", 1)


@pytest.mark.parametrize("differences, p", [
    ([1, 2, 3, 4, 5], 2 / 2**5),      # all positive, exact: only the all-positive and all-negative signs reach T = 0
    ([1, 1, 2, 2, 3], 2 / 2**5),      # ties in the ranks (1.5, 1.5, 3.5, 3.5, 5): the same extremes
    ([1, -1, 2, 3], 2 * 3 / 2**4),    # ranks 1.5, 1.5, 3, 4; T- = 1.5: 3 of 16 sign patterns have T- <= 1.5
    ([0, 0, 1, 2, 3], 2 / 2**3),      # zeros ranked and dropped (pratt): the 3 others' signs decide
    ([1], 1.0),                        # one list
    ([0, 0, 0], 1.0),                  # all zero: scipy has no statistic
    ([0.1 + 0.2 - 0.3, 0.0], 1.0),     # zero after rounding away the float error
])
def test_wilcoxon_p(differences, p):
    assert wilcoxon_p(differences) == pytest.approx(p, abs=1e-12)


@pytest.mark.parametrize("lists, p, decides", [(1, 1.0, False), (4, 0.125, False), (5, 0.0625, False),
                                               (6, 0.03125, True), (15, 2 / 2**15, True)])
def test_the_smallest_p_of_n_lists(lists, p, decides):
    assert (min_p(lists), can_decide(lists)) == (p, decides)


@pytest.mark.parametrize("low, high, p, expected", [
    (0.5, 2.0, 0.01, "better"), (-2.0, -0.5, 0.01, "worse"),
    (0.5, 2.0, 0.0625, "tie"), (-2.0, -0.5, 0.05, "tie"),     # the interval alone is not enough
    (-0.5, 2.0, 0.001, "tie"), (0.0, 2.0, 0.001, "tie"),      # nor the p alone
    (math.nan, math.nan, 0.001, "tie"),
])
def test_the_verdict_needs_both_the_p_and_the_interval(low, high, p, expected):
    assert verdict(low, high, p) == expected


def test_fields_name_the_numbers_by_prefix_and_are_empty_without_a_comparison():
    c = compare([9, 18, 27, 36, 45], [10, 20, 30, 40, 50])
    assert fields("vs fifo", c) == {"vs fifo %": 10.0, "vs fifo low": 10.0, "vs fifo high": 10.0, "vs fifo p": 0.0625,
                                    "vs fifo verdict": "tie", "vs fifo lists": 5}
    empty = fields("vs fifo", None)
    assert math.isnan(empty["vs fifo %"]) and empty["vs fifo verdict"] == "" and empty["vs fifo lists"] == 0


@pytest.mark.parametrize("a, b, message", [
    ([], [], "one a and one b per list"),
    ([1, 2], [1], "one a and one b per list"),
    ([1, math.nan], [1, 2], "finite costs"),
])
def test_malformed_lists_are_refused(a, b, message):
    with pytest.raises(ValueError, match=message):
        compare(a, b)


# The null's spreads (x 10^3), from the committed results: PairNet against bruteforce_aging with charging on the
# similar gauss lists, where bruteforce_aging's cost has mean 28.51 and sd 0.59 over the 5 lists, PairNet's 4 seeds
# spread by 0.52 (sd) within a list, and the per-list difference of the seed mean by 0.57, of which
# sqrt(0.57^2 - 0.52^2 / 4) = 0.51 is the list's own.
REFERENCE_MEAN, REFERENCE_SD, LIST_SD, SEED_SD, SEEDS = 28.51, 0.59, 0.51, 0.52, 4
DESIGNS = 10_000


@pytest.mark.parametrize("lists", [5, 25])
def test_the_interval_covers_a_null_difference_95_times_in_100(lists):
    """Simulated designs with no true difference: the agent's cost on a list is the rule's plus a list effect
    and each seed's own deviation, its list value the mean over its seeds."""
    rng = np.random.default_rng(lists)
    b = REFERENCE_MEAN + REFERENCE_SD * rng.standard_normal((DESIGNS, lists))
    seeds = SEED_SD * rng.standard_normal((DESIGNS, lists, SEEDS))
    a = b + LIST_SD * rng.standard_normal((DESIGNS, lists)) + seeds.mean(axis=2)
    covered = sum(low <= 0 <= high for low, high in map(t_interval, a, b))
    assert 0.93 <= covered / DESIGNS <= 0.97
