"""The rule-based allocators' choices, compiled: which LA slot each rule takes, from the estimates.

Each rule is written once here, over the arrays of `select_robot`'s estimates (heural.sim.rules.dispatch),
so that the rules' policies (heural.policies.baselines) and the compiled loop, which plays a rule in
an episode or fork without a round trip to Python per decision (heural.sim.episode.loop,
`Warehouse.play`), choose by the same code. Every rule reads the first `size` slots: the real tasks of the LA, or all
K slots, copies of slot 0 included, which a rule never prefers to slot 0 (each rule's ties go to
the lower slot), so either gives the same choice.
"""

import numpy as np
from numba import njit

from heural.sim.rules import reward as _reward

# The rules by code, as `Warehouse.play` passes them to the compiled loop (the policies' `rule`).
FIFO, LIFO, BRUTEFORCE, GREEDY_COST, BRUTEFORCE_AGING = range(5)

# Equation 1's compiled twins (heural.sim.rules.reward writes each once).
_figures, _total = njit(cache=True)(_reward.figures), njit(cache=True)(_reward.total)


@njit(cache=True)
def step_figures(trto, t_exec, t_stamp, now, reward):
    """heural.sim.rules.reward.step_costs for one task, compiled: (TTGT, penalty, total); `reward` is
    heural.sim.rules.reward.as_array's."""
    ttgt, penalty = _figures(t_exec, t_stamp, now, reward[2], reward[3])
    return ttgt, penalty, _total(trto, ttgt, penalty, reward[0], reward[1])


@njit(cache=True)
def bruteforce(completion, size):
    """The slot of the (task, robot) pair that finishes earliest; ties to the lower slot, then robot."""
    best, best_i = completion[0, 0], 0
    for i in range(size):
        for j in range(completion.shape[1]):
            if completion[i, j] < best:
                best, best_i = completion[i, j], i
    return best_i


@njit(cache=True)
def greedy_cost(completion, trto, t_exec, t_stamp, size, now, reward):
    """The slot with the lowest step cost of equation 1, each with the robot `select_robot` picks (the
    earliest completion, ties to the lower robot); ties to the lower slot. `reward` is
    heural.sim.rules.reward.as_array's."""
    best, best_i = np.inf, 0
    for i in range(size):
        j = np.argmin(completion[i])
        total = step_figures(trto[i, j], t_exec[i, j], t_stamp[i], now, reward)[2]
        if total < best:
            best, best_i = total, i
    return best_i


@njit(cache=True)
def bruteforce_aging(completion, t_stamp, size, now, t_threshold, lead):
    """The oldest slot whose LA age `now - t_stamp` lies in [t_threshold - lead, t_threshold] (ties to the
    lower slot), else bruteforce's."""
    oldest, oldest_i = -1, -1
    for i in range(size):
        age = now - t_stamp[i]
        if t_threshold - lead <= age <= t_threshold and age > oldest:
            oldest, oldest_i = age, i
    return oldest_i if oldest_i >= 0 else bruteforce(completion, size)


@njit(cache=True)
def choose(rule, lead, completion, trto, t_exec, t_stamp, size, now, reward):
    """The slot rule `rule` (a code above) takes among the first `size`; `lead` is bruteforce_aging's."""
    if rule == FIFO:
        return 0
    if rule == LIFO:
        return size - 1
    if rule == BRUTEFORCE:
        return bruteforce(completion, size)
    if rule == GREEDY_COST:
        return greedy_cost(completion, trto, t_exec, t_stamp, size, now, reward)
    return bruteforce_aging(completion, t_stamp, size, now, np.int64(reward[3]), lead)
