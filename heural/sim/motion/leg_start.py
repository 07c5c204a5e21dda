"""A*'s leg start, compiled: a robot's turn in the goal and dock queues, the plain search, the leg set off.

`Traffic` (heural.sim.motion.traffic) calls `start_leg` for a leg the episode's loop asks for, and
its compiled `advance` calls it inside the loop's own call; what it leaves (the goal's holder
cannot move, or the plain search failed) goes back to Traffic, which goes around parked robots
in Python (heural.planning.planner.Planner.plan_around) and applies the result through
`got_leg`, so no rule has two copies. The rules are the module docstring's of traffic.py; the
battery's cut of a leg where the charge runs out is docs/model.md's (The battery and the docks).
"""

import numpy as np
from numba import njit

from heural.planning.planner import _plan_leg
from heural.planning.reservation import ALWAYS, _reserve, extended, held_by, last_stop
from heural.sim.episode import fleet as _fleet, schedule as _schedule
from heural.sim.episode.fleet import NONE, TO_DEST, TO_DOCK, TO_ORIGIN
from heural.sim.motion import queues as _queues

# What the compiled `start_leg` did: j set off (the value: the steps it waited), waits for its turn,
# cannot plan while the goal's holder cannot move (the value: that robot), or found no plain path.
SET_OFF, WAITS, BLOCKED, NO_PATH = range(4)


@njit(cache=True)
def moves_left(soc, rate):
    """The moves each robot's charge covers at `rate` % a move (heural.sim.rules.battery.moves_left)."""
    out = np.empty(soc.shape[0], dtype=np.int64)
    for j in range(soc.shape[0]):
        out[j] = _fleet._moves_left(soc[j], rate)
    return out


@njit(cache=True)
def start_leg(f_ints, f_floats, f_flags, leg_cells, leg_moves, goal_first, goal_next, goal_of, dock_first, dock_next,
              approach, due, fail_since, neighbors, h, near_h, stamp, owner, base, cells, slack, max_expansions, nodes,
              index, seen, mark, buckets, path, j, s, goal, t, service_steps, rate):
    """Robot j heads for `goal` in RobotState s at step t: the goal and dock queues' turn (module
    docstring), then the planner's holder rule and plain search (heural.planning.planner.Planner.plan),
    and the leg set off (`got_leg`). Returns (status, value): the statuses above. The fleet comes as
    its blocks (`Fleet.ints`, `Fleet.floats`, `Fleet.flags`): numba unboxes each argument, so fewer is faster.
    `h` is d(., goal); `near_h` d(., the approach of j's dock) on a dock leg by the `reserve` rule.

    With a battery (`rate` % a move, else 0) the leg is cut where j's charge runs out, at the latest
    cell where it may stop (heural.planning.reservation.last_stop), before it is reserved; a cut
    that would not leave the start while j has charge is no plain path; a robot with no move left
    strands at once, whatever its turn, and so does one that must wait its turn without the charge
    to reach its goal."""
    state, wait_since, intent_state, intent_goal = (f_ints[_fleet.STATE], f_ints[_fleet.WAIT_SINCE],
                                                    f_ints[_fleet.INTENT_STATE], f_ints[_fleet.INTENT_GOAL])
    dock_of, cell, leg_t0, leg_len = f_ints[_fleet.DOCK_OF], f_ints[_fleet.CELL], f_ints[_fleet.LEG_T0], \
        f_ints[_fleet.LEG_LEN]
    waiting = f_flags[_fleet.WAITING]
    _fleet.head_for(state, j, s)
    first = goal_first[goal]
    to = goal
    if s == TO_DOCK:
        to = _queues.dock_goal(dock_first, dock_next, approach, waiting, due, dock_of[j], j, cell[j], goal, t)
    turn = to != NONE and (first == NONE or first == j)
    left = _fleet._moves_left(f_floats[_fleet.SOC, j], rate) if rate else 0
    if rate and cell[j] != goal and (left == 0 or (not turn and left < h[cell[j]])):
        # Flat where it stands, or to wait its turn with too little charge to reach the goal (an obstacle that
        # cannot make way): a leg of its one cell (which it holds), cut short of the goal, ends at once and the
        # loop strands it; its queues keep it.
        path[0] = cell[j]
        waited = _fleet.set_off(waiting, wait_since, intent_state, intent_goal, leg_t0, leg_len, leg_cells, leg_moves,
                                j, t, path[:1], t)
        _fleet.cut(intent_state, intent_goal, j, s, goal)
        fail_since[j] = NONE
        _schedule.at(due, t, j)
        return SET_OFF, waited
    if not turn:
        if first != NONE:
            _queues.queue_for(goal_first, goal_next, goal_of, goal, j)
        _fleet.wait(waiting, wait_since, intent_state, intent_goal, j, s, goal, t)
        return WAITS, 0
    movable = _fleet._movable(state, waiting, f_floats[_fleet.SOC], rate, j)
    if to != goal:
        # The dock's approach: taken only if nobody holds it or queues for it, else j waits where it stands.
        n = -1
        if goal_first[to] == NONE and (cells[1, to] < 0 or cells[1, to] == j):
            n = _plan_leg(neighbors, near_h, stamp, owner, base, cells, movable, ALWAYS, j, cell[j], to, t, slack,
                          max_expansions, nodes, index, seen, mark, buckets, path, False)
        if n < 0:
            _fleet.wait(waiting, wait_since, intent_state, intent_goal, j, s, goal, t)
            return WAITS, 0
        if rate:
            n = last_stop(stamp, owner, base, cells, j, t, path[:n], _fleet._moves_left(f_floats[_fleet.SOC, j], rate))
        _reserve(stamp, owner, base, cells, j, t, path[:n])
        waited = got_leg(waiting, wait_since, intent_state, intent_goal, leg_t0, leg_len, leg_cells, leg_moves,
                         goal_first, goal_next, goal_of, due, fail_since, stamp, owner, base, cells, j, s, to, cell[j],
                         t, path[:n], service_steps)
        if path[n - 1] != to:
            # Cut where its charge runs out: its intent is the dock, whose approach or turn it asks for again.
            _fleet.cut(intent_state, intent_goal, j, s, goal)
        return SET_OFF, waited
    holder = held_by(cells, movable, j, goal)
    if holder >= 0:
        return BLOCKED, holder
    n = _plan_leg(neighbors, h, stamp, owner, base, cells, movable, ALWAYS, j, cell[j], goal, t, slack,
                  max_expansions, nodes, index, seen, mark, buckets, path, False)
    if n < 0:
        return NO_PATH, 0
    if rate:
        budget = _fleet._moves_left(f_floats[_fleet.SOC, j], rate)
        full, n = n, last_stop(stamp, owner, base, cells, j, t, path[:n], budget)
        if n == 1 and full > 1 and budget > 0:
            return NO_PATH, 0
    _reserve(stamp, owner, base, cells, j, t, path[:n])
    return SET_OFF, got_leg(waiting, wait_since, intent_state, intent_goal, leg_t0, leg_len, leg_cells, leg_moves,
                            goal_first, goal_next, goal_of, due, fail_since, stamp, owner, base, cells, j, s, goal,
                            cell[j], t, path[:n], service_steps)


@njit(cache=True)
def got_leg(waiting, wait_since, intent_state, intent_goal, leg_t0, leg_len, leg_cells, leg_moves, goal_first,
            goal_next, goal_of, due, fail_since, stamp, owner, base, cells, j, s, goal, start, t, path,
            service_steps):
    """Robot j, on `start`, got `path` (reserved, from step t) to `goal` in RobotState s: it leaves the
    goal's queue, and the cell it leaves may be the next robot's goal; on a task leg it stays its
    service on the goal; it sets off, its back-off starts afresh, and its event is the leg's end.
    A path cut short of the goal (where j's charge runs out) keeps the goal as j's intent.
    Returns the steps it waited."""
    _queues.wake(waiting, due, _queues.claim(goal_first, goal_next, goal_of, goal), t)
    if goal != start:
        _queues.wake(waiting, due, goal_first[start], t)
    cut = path[path.shape[0] - 1] != goal
    if (s == TO_ORIGIN or s == TO_DEST) and service_steps and not cut:
        path = extended(stamp, owner, base, cells, j, t, path, service_steps)
    waited = _fleet.set_off(waiting, wait_since, intent_state, intent_goal, leg_t0, leg_len, leg_cells, leg_moves,
                            j, t, path, t)
    if cut:
        _fleet.cut(intent_state, intent_goal, j, s, goal)
    fail_since[j] = NONE
    _schedule.at(due, t + path.shape[0] - 1, j)
    return waited
