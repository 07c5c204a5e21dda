"""Paired comparisons of two policies' costs over task lists: the % improvement, its 95 % interval, a p and a verdict.

The unit is the task list. A list is the one thing drawn independently: every policy plays the
same lists, and a deterministic rule has one cost on each, so a (training seed, list) pair is
not a unit; repeating the rule's cost for each of the agent's seeds and testing the pairs as if
independent makes one list count four times (with 5 lists that gave p < 0.001 where no test
over 5 lists can go below 0.0625). So `compare` takes one value per list and side: a seeded
policy's (an agent, a randomized rule) is its mean over its seeds on that list, made by the
caller (`analysis.cells.paired_units`).

The estimate is the tables' % improvement of a over b, positive when a is cheaper:

    improvement = 100 x (B - A) / B,    A = mean over lists l of A_l,  A_l = a's mean over its seeds on l,

and B likewise: every list weighs the same, whatever its number of seeds, which is the headline's
definition (the agent's cell is its mean over seeds, then the mean over cells), so that our number
stays comparable with the paper's 8.58 % and 10.74 %.

Interval: a t-interval over the lists of the ratio's linearisation. The improvement is a smooth
function of the two means, 100 (1 - A / B); to first order its error is the mean over lists of

    u_l = 100 (R B_l - A_l) / B,    R = A / B,

so the interval is improvement ± t(0.975, n - 1) x sd(u) / sqrt(n), n lists, sd with ddof 1. Why
this and not the others. A bootstrap over 5 lists is too narrow (its variance is (n - 1) / n of
the sample's and its quantiles normal, not t: a two-way bootstrap over seeds and lists covered
82-90 % for a nominal 95 % in simulation), and a two-level bootstrap would need a correction of its
own, checked the same way. The t-interval is exact for a difference of normal per-list values at
any n, and near exact for this ratio when B varies little between lists (its sd is about 2 % of B
here); the values are means of 4 seeds' costs on one list of 505 tasks, near normal. Of the two t-intervals, per-list %
improvements have a mean (the mean of ratios) that is not the reported number; the
linearisation's interval is centred on the reported number itself, and with B's spread over lists
about 2 % of B the two differ by hundredths of a point. The interval is for the agents trained
(their seeds fixed): a seed that is good on every list moves every A_l alike, which is part of
what those agents are, not noise between lists. Lists are taken as exchangeable, also when a
pooled row mixes test sets: a difference between test sets then widens the interval, never
narrows it. tests/analysis/test_stats.py measures its coverage on simulated nulls shaped like
the committed results (PairNet against bruteforce_aging with charging: list and
seed-within-list spreads of about 0.5 x 10^3): within 2 points of 95 % at 5 and at 25 lists.
One list gives no interval (NaN); lists whose linearised values are all equal give the estimate
as both ends.

Test: the Wilcoxon signed-rank test (scipy.stats.wilcoxon, two-sided) on the per-list
differences b - a, rounded to ROUND decimals so that differences equal in exact arithmetic tie.
Zeros are kept in the ranking and their ranks dropped (zero_method "pratt"): a list on which
both policies cost the same is evidence of no difference, and dropping it ("wilcox") would make
the test more confident. scipy (1.15 on) takes the exact null distribution up to 50 lists without
ties or zeros, an exhaustive permutation of the signs up to 13 lists with them, and the normal
approximation beyond. If every difference is 0, scipy has no statistic; the two policies did the
same on every list and p is 1. With n lists the smallest p is 2 / 2^n (`min_p`): 0.0625 at 5.

Verdict, one rule everywhere: "better" (a cheaper) or "worse" needs both p < ALPHA and an
interval on that side of 0; anything else is a "tie". The two answer different doubts (the
t-interval leans on near-normal values, the rank test on none), and a claim survives only if
both hold. So with 5 lists or fewer nothing is better or worse (`can_decide`), and the tables say
so rather than show a silent tie.
"""

import math
from dataclasses import dataclass

import numpy as np
from scipy.stats import t as student_t
from scipy.stats import wilcoxon

CONFIDENCE = 0.95
# The level p must be below for a verdict other than a tie.
ALPHA = 0.05
# Decimals kept in the per-list differences before ranking (costs are x 10^3 with float rounding).
ROUND = 9


@dataclass(frozen=True)
class Comparison:
    """Policy a against policy b over paired lists; `improvement` and its interval in %, positive when a is cheaper."""

    mean_a: float
    mean_b: float
    improvement: float
    low: float
    high: float
    p: float
    verdict: str
    lists: int


def fields(prefix: str, comparison: Comparison | None) -> dict:
    """A comparison as table columns `<prefix> %`, `<prefix> low`, ... (the CSV's, which the Markdown reads back).

    No comparison (no common list) gives NaN numbers and an empty verdict.
    """
    c = comparison or Comparison(*[math.nan] * 6, verdict="", lists=0)
    return {f"{prefix} %": c.improvement, f"{prefix} low": c.low, f"{prefix} high": c.high, f"{prefix} p": c.p,
            f"{prefix} verdict": c.verdict, f"{prefix} lists": c.lists}


def compare(a, b) -> Comparison:
    """Compare `a` with `b`, one value per list each (a side's mean over its seeds on the list), paired by position.

    Raises ValueError on empty, unequal or non-finite input.
    """
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if not len(a) or len(a) != len(b):
        raise ValueError(f"compare needs one a and one b per list, got lengths {len(a)} and {len(b)}")
    if not (np.isfinite(a).all() and np.isfinite(b).all()):
        raise ValueError("compare needs finite costs")
    mean_a, mean_b = float(a.mean()), float(b.mean())
    improvement = 100 * (mean_b - mean_a) / mean_b
    low, high = t_interval(a, b)
    p = wilcoxon_p(b - a)
    return Comparison(mean_a=mean_a, mean_b=mean_b, improvement=improvement, low=low, high=high, p=p,
                      verdict=verdict(low, high, p), lists=len(a))


def t_interval(a, b) -> tuple[float, float]:
    """The CONFIDENCE t-interval of 100 (B - A) / B over lists, from the ratio's linearisation (module docstring).

    NaN for one list.
    """
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    n = len(a)
    if n < 2:
        return math.nan, math.nan
    mean_a, mean_b = a.mean(), b.mean()
    improvement = 100 * (mean_b - mean_a) / mean_b
    linear = 100 * (mean_a / mean_b * b - a) / mean_b
    half = float(student_t.ppf((1 + CONFIDENCE) / 2, n - 1) * linear.std(ddof=1) / math.sqrt(n))
    return float(improvement - half), float(improvement + half)


def wilcoxon_p(differences) -> float:
    """The two-sided Wilcoxon signed-rank p-value of paired differences (see the module docstring); 1 if all are 0."""
    d = np.round(np.asarray(differences, dtype=float), ROUND)
    if not d.any():
        return 1.0
    return float(wilcoxon(d, zero_method="pratt").pvalue)


def min_p(lists: int) -> float:
    """The smallest two-sided Wilcoxon p that `lists` paired lists can give: every sign alike, 2 / 2^n."""
    return min(1.0, 2 / 2**lists)


def can_decide(lists: int) -> bool:
    """Whether `lists` lists can give p < ALPHA at all, hence a verdict other than a tie (6 lists or more)."""
    return min_p(lists) < ALPHA


def verdict(low: float, high: float, p: float) -> str:
    """"better" if p < ALPHA and the interval lies above 0, "worse" if p < ALPHA and below, else "tie"."""
    if p < ALPHA and low > 0:
        return "better"
    if p < ALPHA and high < 0:
        return "worse"
    return "tie"
