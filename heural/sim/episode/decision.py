"""A decision, compiled: the task in the chosen LA slot goes to the robot that finishes it earliest.

`take` is the one place a decision's bookkeeping is written (docs/model.md, select_robot and
Equation 1): `Warehouse.decide` calls it with the slot its policy chose, and the compiled loop
(heural.sim.episode.loop) with the slot a rule chose (`by_rule`), when an episode or fork plays
the rule without a round trip to Python per decision (`Warehouse.play`). Each write goes through a kernel
of the part that owns the array: the look-ahead, the fleet's queues, the ledger, the metrics.
"""

import numpy as np
from numba import njit

from heural.sim.episode import fleet, ledger, look_ahead, metrics
from heural.sim.rules import allocation
from heural.sim.rules.dispatch import _estimate

NONE = -1


@njit(cache=True)
def take(slot, completion, trto, t_exec, end_soc, la_ints, la_bounds, queue, queue_len, l_ints, l_floats, counts,
         figures, dest, t, reward):
    """Give the task in LA `slot` to the robot with the earliest `completion` (ties to the lower id), by the
    estimates [K, N] of the decision at step t, and count equation 1's figures (`reward`:
    heural.sim.rules.reward.as_array's).

    Returns (robot, task, t_stamp, TRTO, TTGT, penalty, total); robot NONE, with nothing changed, if
    the robot's queue has no room left (`Fleet.queue_room` widens it, in Python)."""
    j = np.argmin(completion[slot])
    if queue_len[j] == queue.shape[1]:
        return NONE, NONE, NONE, 0.0, 0.0, 0.0, 0.0
    task, t_stamp = look_ahead.take(la_ints, la_bounds, slot)
    c_trto = np.float64(trto[slot, j])
    ttgt, penalty, total = allocation.step_figures(c_trto, np.float64(t_exec[slot, j]), t_stamp, t, reward)
    metrics.decided(counts, figures, c_trto, ttgt, penalty, total)
    fleet.enqueue(queue, queue_len, j, task)
    ledger.assign(l_ints, l_floats, j, completion[slot, j], dest[task], end_soc[slot, j])
    return j, task, t_stamp, c_trto, ttgt, penalty, total


@njit(cache=True)
def by_rule(rule, lead, t, la_ints, la_bounds, queue, queue_len, l_ints, l_floats, dock_free_at, counts, figures,
            origin, dest, carry, table, dock_rows, docks, charging, bat, reward):
    """The decision due at step t, taken by rule `rule` (heural.sim.rules.allocation, with its `lead`) on the
    estimates of the LA's real tasks, as `Warehouse.decide` takes a policy's (`take`). Returns the
    slot, then what `take` returns: robot NONE if it could not (nothing changed: Python takes it). `table` is the all-pairs
    distance table (d(cell, goal) = table[goal, cell]), as `Dispatcher.estimate` reads it."""
    size = la_bounds[look_ahead.SIZE]
    tasks = la_ints[look_ahead.TASKS, :size]
    origins, carries = origin[tasks], carry[tasks]
    ints = np.empty((5, size, l_ints.shape[1]), dtype=np.int64)
    soc_after = np.empty((size, l_ints.shape[1]))
    _estimate(table, origins, origins, carries, dock_rows, t, l_ints[ledger.FREE_AT], l_ints[ledger.END_CELL],
              l_floats[ledger.END_SOC], dock_free_at, docks, charging, bat, ints, soc_after)
    t_exec, completion, trto = ints[0], ints[1], ints[3]
    slot = allocation.choose(rule, lead, completion, trto, t_exec, la_ints[look_ahead.STAMPS, :size], size, t, reward)
    return (slot,) + take(slot, completion, trto, t_exec, soc_after, la_ints, la_bounds, queue, queue_len, l_ints,
                          l_floats, counts, figures, dest, t, reward)
