"""The episode loop between two decisions, compiled: one call runs every event until a decision is due.

`Warehouse.next_decision` and `Warehouse.decide` (heural.sim.episode.warehouse) call `advance`,
which runs the loop of docs/model.md (The episode loop) over the parts' arrays: robots' events
in order of time, then robot id (`_on_event`, `_next_job`, `_go_charge`), the re-anchoring of
the dispatch summary, the metrics, the arrivals into the buffer and the LA, and the event log's
rows. Every write goes through a kernel of the part that owns the array (fleet, ledger,
look-ahead, schedule, metrics, tasks, events); this module owns no episode state, only `ctl`, its
own control between two calls, which the warehouse holds for it and sets (a fork's starts at zero).

What belongs to the motion (heural.sim.motion.protocol) stays behind its protocol: the loop stops
and says what it needs, the warehouse asks the motion, and the loop goes on from where it
stopped (`cont`):

- `START_LEG` (robot, state, goal): start the robot's leg; then `LEG_DONE`, with whether it set
  off and, on a task leg, its `leg_end`, to re-anchor it on;
- `DOCK_LEG` (robot, dock): it joins the dock's queue and heads there; then `DOCK_DONE`;
- `LEAVE_DOCK` (robot, dock): its charge ended; the dock's next robot is woken; then `DOCK_LEFT`;
- `ADVANCE` (the next event's step): the motion says the next step (`next_step`); then `STEP`,
  after which the loop either moves on itself (`between` false: robots only follow planned legs,
  and nobody watches) or stops with `MOVE` (the step) for the observer and the motion's `move`,
  then `MOVED`.

A decision is the policy's, in Python (`DECIDE`; the warehouse goes on with `AFTER_DECISION`),
unless the loop is to play a rule (`ctl`, `PLAYS`: `Warehouse.play`): then it takes and logs the
next `PLAYS` decisions itself, each by the rule's compiled choice (heural.sim.episode.decision),
and stops with `DECIDED` after the last. The motion runs this loop (`Motion.advance`): A*'s
(heural.sim.motion.traffic) from a compiled call of its own that starts the common legs itself.
The parts come as their blocks (heural.sim.episode.parts, ROWS), numba's cost being per argument.

A stop always comes last in the rule that makes it (a leg is started at the end of each
branch), so going on from it is the rest of the loop, never the rest of a rule.
"""

from collections import namedtuple

import numpy as np
from numba import njit

from heural.sim.episode import decision, events, fleet, ledger, look_ahead, metrics, schedule, tasks
from heural.sim.episode.states import ASIDE, CHARGING, IDLE, STRANDED, TO_DEST, TO_DOCK, TO_ORIGIN
from heural.sim.rules import battery
from heural.sim.rules.dispatch import RESCUE, RESERVE
from heural.sim.world.distances import bfs_rows as _bfs_rows, d_or_bfs as _d

NONE = -1
# What `advance` stopped for (module docstring).
GO, DECIDE, FINISH, START_LEG, DOCK_LEG, LEAVE_DOCK, ADVANCE, MOVE, NOTHING_LEFT, DECIDED = range(10)
# Where it goes on from.
ON, LEG_DONE, DOCK_DONE, DOCK_LEFT, STEP, MOVED, AFTER_DECISION = range(7)
# The places of `ctl`, the loop's control between calls: whether it goes on after a decision, how many
# decisions it is still to take itself, and by which rule (heural.sim.rules.allocation) with what lead.
DECIDING, PLAYS, RULE, LEAD = range(4)

# The arrays every rule of the loop reads, by name: what `advance` unpacks from the parts' blocks once a call.
Episode = namedtuple("Episode", (
    "cell soc state task waiting intent_state intent_goal charge_start charge_end dock_of leg_len leg_cells "
    "leg_moves queue queue_len free_at end_cell end_soc dock_free_at la_tasks la_stamps la_bounds due counts "
    "latencies t_gen origin dest carry started table neighbors docks dock_rows bat charging longest_trip rows "
    "log_ints l_ints l_floats la_ints figures reward"))

_is_full = njit(cache=True)(battery.is_full)
_needs_charge = njit(cache=True)(battery.needs_charge)
_charge_steps = njit(cache=True)(battery.charge_steps)
_moves_left = njit(cache=True)(battery.moves_left)


@njit(cache=True)
def advance(f_ints, f_floats, f_flags, leg_cells, leg_moves, queue, l_ints, l_floats, dock_free_at, la_ints, la_bounds,
            due, counts, latencies, fixed, started, table, neighbors, docks, dock_rows, bat, charging, longest_trip, cap,
            between, rows, log_ints, n_rows, n_ints, t, outstanding, cont, j, got, t_end, moves, step, ctl, figures,
            reward):
    """Go on from `cont` (module docstring) at step t, and run the loop until it must stop.

    Returns (status, t, outstanding, n_rows, n_ints, robot, a, b): why it stopped and with what, the
    step, the tasks given and not delivered, and the log's row and ints counts (rows: `EventLog.table`,
    log_ints: `EventLog.ints_room`, both empty when unwatched). With ctl[DECIDING] (after a decision),
    it fills the LA once it has gone on and stops (`DECIDED`), unless it is playing a rule (module
    docstring). `figures`: the metrics' sums of equation 1; `reward`: its constants (reward.as_array)."""
    # The parts come as blocks, one array per dtype (numba unboxes each argument), their fields rows of them.
    cell, state, task, intent_state, intent_goal = (f_ints[fleet.CELL], f_ints[fleet.STATE], f_ints[fleet.TASK],
                                                    f_ints[fleet.INTENT_STATE], f_ints[fleet.INTENT_GOAL])
    charge_start, charge_end, dock_of = f_ints[fleet.CHARGE_START], f_ints[fleet.CHARGE_END], f_ints[fleet.DOCK_OF]
    leg_len, queue_len, soc, waiting = f_ints[fleet.LEG_LEN], f_ints[fleet.QUEUE_LEN], f_floats[fleet.SOC], \
        f_flags[fleet.WAITING]
    free_at, end_cell, end_soc = l_ints[ledger.FREE_AT], l_ints[ledger.END_CELL], l_floats[ledger.END_SOC]
    la_tasks, la_stamps = la_ints[look_ahead.TASKS], la_ints[look_ahead.STAMPS]
    t_gen, origin, dest, carry = fixed[tasks.T_GEN], fixed[tasks.ORIGIN], fixed[tasks.DEST], fixed[tasks.CARRY]
    # The arrays every rule below reads (`Episode`), and the numbers they move: the log's rows and ints, the tasks out.
    ep = Episode(cell, soc, state, task, waiting, intent_state, intent_goal, charge_start, charge_end, dock_of, leg_len,
                 leg_cells, leg_moves, queue, queue_len, free_at, end_cell, end_soc, dock_free_at, la_tasks, la_stamps,
                 la_bounds, due, counts, latencies, t_gen, origin, dest, carry, started, table, neighbors, docks,
                 dock_rows, bat, charging, longest_trip, rows, log_ints, l_ints, l_floats, la_ints, figures, reward)
    nums = np.array([n_rows, outstanding, n_ints])
    status, a, b = GO, 0, 0
    if cont == LEG_DONE:
        if got:
            _reanchor(ep, j, t_end, moves)
    elif cont == DOCK_DONE:
        if got:
            _reanchor(ep, j, 0, 0)
        if waiting[j]:
            _reanchor(ep, j, 0, 0)
    elif cont == DOCK_LEFT:
        status, a, b = _next_job(ep, j, t)
    elif cont == AFTER_DECISION:
        if state[j] == IDLE and not waiting[j]:
            status, a, b = _next_job(ep, j, t)
    elif cont == STEP:
        if step == NONE:
            return NOTHING_LEFT, t, nums[1], nums[0], nums[2], NONE, 0, 0
        nxt = max(step, t + 1)
        if between or rows.shape[0]:
            return MOVE, t, nums[1], nums[0], nums[2], NONE, nxt, 0
        t = nxt
    elif cont == MOVED:
        t = step
    while True:
        if status != GO:
            return status, t, nums[1], nums[0], nums[2], j, a, b
        if ctl[DECIDING]:
            _fill_la(ep, nums, t)
            ctl[DECIDING] = 0
            if not ctl[PLAYS] or counts[metrics.DECISIONS] == t_gen.shape[0]:
                return DECIDED, t, nums[1], nums[0], nums[2], NONE, 0, 0
        k = schedule.pop(due, t)
        while k != NONE:
            status, a, b = _on_event(ep, nums, k, t)
            if status != GO:
                return status, t, nums[1], nums[0], nums[2], k, a, b
            k = schedule.pop(due, t)
        _admit_arrivals(ep, nums, t)
        if la_bounds[look_ahead.SIZE] and nums[1] < cap:
            j = _play(ep, nums, t, ctl)
            if j == NONE:
                return DECIDE, t, nums[1], nums[0], nums[2], NONE, 0, 0
            # Then as after a decision of the policy's (AFTER_DECISION).
            if state[j] == IDLE and not waiting[j]:
                status, a, b = _next_job(ep, j, t)
            continue
        if counts[metrics.DELIVERED] == t_gen.shape[0]:
            metrics.finish_charges(counts, state == CHARGING, charge_end, t)
            return FINISH, t, nums[1], nums[0], nums[2], NONE, 0, 0
        event = schedule.next_time(due)
        arrival = tasks.arrival(t_gen, la_bounds[look_ahead.TAIL])
        if arrival != NONE:
            event = arrival if event == NONE else min(event, arrival)
        if between or rows.shape[0]:
            return ADVANCE, t, nums[1], nums[0], nums[2], NONE, event, 0
        if event == NONE:
            return NOTHING_LEFT, t, nums[1], nums[0], nums[2], NONE, 0, 0
        t = max(event, t + 1)


@njit(cache=True)
def _play(ep, nums, t, ctl):
    """The decision due at step t, by the rule the loop plays (module docstring): the robot given the task,
    or NONE if the loop is not playing one, or cannot take this decision itself (it is left to Python:
    no all-pairs table, or, in a watched episode, too little room left in the log). A watched episode's
    decision is logged as `Warehouse.decide` logs a policy's: the task's assignment, then the decision."""
    rows, k = ep.rows, ep.la_tasks.shape[0]
    if not ctl[PLAYS] or not ep.table.shape[0] or rows.shape[0] and not events.has_room(
            rows, nums[0], ep.log_ints, nums[2], ep.t_gen.shape[0], k, ep.cell.shape[0], k):
        return NONE
    la = look_ahead.padded(ep.la_tasks, ep.la_bounds[look_ahead.SIZE])
    slot, j, task, _, trto, ttgt, penalty, total = decision.by_rule(
        ctl[RULE], ctl[LEAD], t, ep.la_ints, ep.la_bounds, ep.queue, ep.queue_len, ep.l_ints, ep.l_floats,
        ep.dock_free_at, ep.counts, ep.figures, ep.origin, ep.dest, ep.carry, ep.table, ep.dock_rows, ep.docks,
        ep.charging, ep.bat, ep.reward)
    if j != NONE:
        nums[1] += 1
        ctl[PLAYS] -= 1
        ctl[DECIDING] = 1
        if rows.shape[0]:
            nums[0] = events.task_row(ep.rows, nums[0], t, task, events.ASSIGNED, j)
            nums[0], nums[2] = events.decision_row(rows, nums[0], ep.log_ints, nums[2], t, task, j, slot, la, trto,
                                                   ttgt, penalty, total)
    return j


@njit(cache=True)
def _on_event(ep, nums, j, t):
    """Robot j's event at step t: the end of its wait, of its charge, of its rescue or of its leg (docs/model.md,
    The episode loop; The battery and the docks)."""
    if ep.waiting[j]:
        return START_LEG, ep.intent_state[j], ep.intent_goal[j]
    st = ep.state[j]
    if st == CHARGING:
        fleet.charged(ep.soc, ep.state, ep.intent_state, ep.intent_goal, j, ep.bat[3])
        return LEAVE_DOCK, ep.dock_of[j], 0
    if st == STRANDED:
        # Rescued: charged in place to the level it charges below (bat[2]), from which a dock is in reach.
        fleet.rescued(ep.soc, j, ep.bat[2])
        return _resume(ep, j, t)
    if st == IDLE and ep.bat[RESERVE]:
        # Pushed below the charging level while idle (the `reserve` rule, heural.sim.motion.stepwise).
        return _next_job(ep, j, t)
    leg, steps = fleet.end_leg(ep.cell, ep.leg_len, ep.leg_cells, ep.leg_moves, j)
    fleet.spent(ep.soc, j, metrics.moved(ep.counts, leg, steps, ep.soc[j], ep.charging, ep.bat[0]))
    # An intent on a task or dock leg: the motion cut it where the charge runs out (or short of it, or to its
    # one cell: the robot must stay, heural.sim.motion.leg_start.start_leg); an aside may use the last of the
    # charge, or leave a robot queuing for a dock too little to get there. Then the robot strands where it
    # stands until its rescue; with charge left on a cut leg it plans again.
    cut = st != ASIDE and ep.intent_state[j] != NONE
    left = _moves_left(ep.soc[j], ep.bat[0]) if ep.charging else 1
    short = st == ASIDE and ep.intent_state[j] == TO_DOCK and ep.charging and \
        left < _d(ep.table, ep.neighbors, ep.cell[j], ep.intent_goal[j])
    if (cut or st == ASIDE) and left == 0 or short or (cut and steps == 0):
        fleet.strand(ep.state, j)
        metrics.stranded(ep.counts, np.int64(ep.bat[RESCUE]))
        schedule.at(ep.due, t + np.int64(ep.bat[RESCUE]), j)
        return GO, 0, 0
    if cut:
        return START_LEG, ep.intent_state[j], ep.intent_goal[j]
    k = ep.task[j]
    if st == TO_ORIGIN:
        nums[0] = events.task_row(ep.rows, nums[0], t, k, events.PICKED, j)
        return START_LEG, TO_DEST, ep.dest[k]
    if st == TO_DEST:
        nums[0] = events.task_row(ep.rows, nums[0], t, k, events.DELIVERED, j)
        fleet.deliver(ep.task, j)
        nums[1] -= 1
        metrics.deliver(ep.counts, ep.latencies, t, ep.t_gen[k], ep.started[k])
        return _next_job(ep, j, t)
    if st == TO_DOCK:
        dock = ep.docks[ep.dock_of[j]]
        if ep.cell[j] != dock:
            # On the dock's approach (the `reserve` rule, heural.sim.motion.queues): it steps on when its turn comes.
            return START_LEG, TO_DOCK, dock
        end = t + _charge_steps(ep.soc[j], ep.bat[3], ep.bat[1])
        if ep.bat[RESERVE]:
            ledger.docked(ep.dock_free_at, ep.dock_of[j], ep.charge_end[j], end)
        fleet.begin_charge(ep.state, ep.charge_start, ep.charge_end, j, t, end)
        metrics.charge_visit(ep.counts, end - t)
        schedule.at(ep.due, end, j)
        _reanchor(ep, j, 0, 0)
        return GO, 0, 0
    if st == ASIDE:
        return _resume(ep, j, t)
    return GO, 0, 0


@njit(cache=True)
def _resume(ep, j, t):
    """Robot j, back from an aside or a rescue, resumes the leg it had to go on (its intent), or its next job."""
    if ep.intent_state[j] != NONE:
        return START_LEG, ep.intent_state[j], ep.intent_goal[j]
    fleet.stand_idle(ep.state, ep.intent_state, ep.intent_goal, j)
    return _next_job(ep, j, t)


@njit(cache=True)
def _next_job(ep, j, t):
    """Start robot j's next queued task, charging first if the trip would end below the threshold.

    A robot left with nothing queued charges now if some task waiting in the LA would take
    it below the threshold (or if it is below it already): it could not take that task
    without the detour, and charging while it has nothing to do keeps the charge out of
    the way of the tasks it is given next (docs/choices.md, "Battery calibration"); else it may top up
    (`battery.top_up`, `ledger.top_up_dock`).

    A fully charged robot starts the task whatever it needs: charging cannot help, and
    heural.build.check_battery_covers_trips guarantees that it still reaches a dock afterwards.
    """
    rate, threshold = ep.bat[0], ep.bat[2]
    full = _is_full(ep.soc[j], ep.bat[3])
    if ep.queue_len[j]:
        k = ep.queue[j, 0]
        o = ep.origin[k]
        # d(cell, o) + d(o, d), carry[k] being the latter.
        trip = _d(ep.table, ep.neighbors, ep.cell[j], o) + ep.carry[k]
        if ep.charging and _needs_charge(ep.soc[j], trip, rate, threshold) and not full:
            return _go_charge(ep, j, t)
        fleet.take_task(ep.queue, ep.queue_len, ep.task, j)
        tasks.start(ep.started, k, t)
        return START_LEG, TO_ORIGIN, o
    if ep.charging and not full and _needs_charge(ep.soc[j], ep.longest_trip, rate, threshold) \
            and _needs_charge(ep.soc[j], _longest_la_trip(ep, j), rate, threshold):
        return _go_charge(ep, j, t)
    k = ledger.top_up_dock(ep.dock_rows, ep.dock_free_at, ep.cell[j], ep.soc[j], t, ep.bat) if ep.charging else -1
    if k >= 0:
        return _go_charge(ep, j, t, k)
    fleet.stand_idle(ep.state, ep.intent_state, ep.intent_goal, j)
    ledger.free(ep.free_at, ep.end_cell, ep.end_soc, j, t, ep.cell[j], ep.soc[j])
    return GO, 0, 0


@njit(cache=True)
def _longest_la_trip(ep, j):
    """The most moves any task now in the LA would take robot j from its cell: to the origin, then the carry."""
    cell, table, la_tasks, la_bounds, origin, carry = ep.cell, ep.table, ep.la_tasks, ep.la_bounds, ep.origin, ep.carry
    size = la_bounds[look_ahead.SIZE]
    if not size:
        return 0
    # The grid is undirected: d(o, cell) = d(cell, o).
    longest = 0
    if table.shape[0]:
        for i in range(size):
            longest = max(longest, np.int64(table[cell[j], origin[la_tasks[i]]]) + carry[la_tasks[i]])
        return longest
    row = _bfs_rows(ep.neighbors, np.array([cell[j]]))[0]
    for i in range(size):
        longest = max(longest, np.int64(row[origin[la_tasks[i]]]) + carry[la_tasks[i]])
    return longest


@njit(cache=True)
def _go_charge(ep, j, t, k=-1):
    """Book the dock where j can start charging earliest (or dock k); it joins its queue and heads there (`DOCK_LEG`).

    j's summary is anchored on the booked charge at once, also while it waits for its turn (`DOCK_DONE`).
    """
    k, end = ledger.book_dock(ep.dock_rows, ep.dock_free_at, ep.cell[j], ep.soc[j], t, ep.bat, k)
    fleet.book_dock(ep.dock_of, ep.charge_end, j, k, end)
    return DOCK_LEG, k, 0


@njit(cache=True)
def _reanchor(ep, j, t_end, moves):
    """Robot j's summary in the ledger, re-anchored on its leg (ending at step t_end after `moves` moves) or charge."""
    goals = ep.origin[ep.queue[j, :ep.queue_len[j]]]
    if ep.table.shape[0]:
        dist, of_goal = ep.table, goals
    else:
        dist, of_goal = _bfs_rows(ep.neighbors, goals), np.arange(goals.shape[0])
    ledger.reanchor(ep.state, ep.charge_end, ep.cell, ep.dock_of, ep.task, ep.soc, ep.queue, ep.queue_len, ep.docks,
                    t_end, moves, ep.origin, ep.dest, ep.carry, dist, of_goal, ep.dock_rows, ep.dock_free_at,
                    ep.charging, ep.bat, ep.free_at, ep.end_cell, ep.end_soc, j)


@njit(cache=True)
def _admit_arrivals(ep, nums, t):
    """The tasks that arrived by step t join the buffer, and the LA fills from it."""
    t_gen, la_bounds = ep.t_gen, ep.la_bounds
    arrival = tasks.arrival(t_gen, la_bounds[look_ahead.TAIL])
    if arrival != NONE and arrival <= t:
        first, stop = look_ahead.arrive(la_bounds, tasks.arrived(t_gen, t))
        for k in range(first, stop):
            nums[0] = events.task_row(ep.rows, nums[0], t, k, events.ARRIVED, NONE)
    _fill_la(ep, nums, t)


@njit(cache=True)
def _fill_la(ep, nums, t):
    """Free LA places take tasks from the buffer, stamped t."""
    la_tasks, la_stamps, la_bounds = ep.la_tasks, ep.la_stamps, ep.la_bounds
    if la_bounds[look_ahead.HEAD] < la_bounds[look_ahead.TAIL] and la_bounds[look_ahead.SIZE] < la_tasks.shape[0]:
        first, stop = look_ahead.fill(la_tasks, la_stamps, la_bounds, t)
        for k in range(first, stop):
            nums[0] = events.task_row(ep.rows, nums[0], t, k, events.LA_ENTER, NONE)
