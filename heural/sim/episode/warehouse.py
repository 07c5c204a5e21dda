"""The warehouse simulation: tasks arrive, a policy picks from the look-ahead, robots deliver.

`Warehouse` is the event loop over the episode's parts, each owning its data: the look-ahead
(`LookAhead`), the robots (`Fleet`), the dispatch bookkeeping (`Ledger`), the motion and the
goal and dock queues (`heural.sim.motion.protocol`, by the run's planner), the events (`Schedule`) and
the running figures (`EpisodeMetrics`); the floor, the distances, the planner and the rules
are the run's `Setup`, shared. Everything that changes during an episode is in those parts,
as arrays and numbers, so an episode can be forked (`fork`) and saved (`state_dict`) by one
mechanism over what each part declares (heural.sim.episode.parts). Each part alone writes its own
data: the warehouse asks it by the rule (`fleet.queue_room(j)`, `la.check(slot)`, ...), and the
compiled decision and loop by the kernels of its module (`fleet.enqueue`, `ledger.reanchor`, ...).

It jumps from event to event (a task arrival, the end of a leg or a charge, a retry) instead
of stepping every second: with A* nothing changes between events but positions along planned
paths; a step-wise planner has it step while robots are under way (Motion.next_step). Each
step t is handled in a fixed order: robots' events (in order of time, then robot id), then
arrivals into the buffer and the LA, then decisions while one is due (docs/model.md, The episode loop).
That loop runs compiled (heural.sim.episode.loop), one call from one decision to the next; it
stops for what the motion does (start a leg, a dock's queue, the steps between events) and the
warehouse asks the motion (`_advance`), so the Python side is the policy, the view and the motion:

    while wh.next_decision():
        view = wh.view()
        wh.decide(policy.choose(view).slot, view)

An episode or fork may instead `play` a rule with a compiled twin (a policy's `rule`): the loop then
takes the rule's decisions itself (heural.sim.episode.decision), and logs them when watched, with no
view, and no round trip to Python per decision: how `run_episode` plays a rule, recorded or not, and
the rollout planner its base rule in its forks.

What happens is written to the event log, which an `Observer` (the MCAP recorder) drains.
"""

from typing import NamedTuple

import numpy as np

from heural.sim.episode import decision, events, loop, parts
from heural.sim.episode.fleet import NONE, TASK_LEGS, TO_DOCK, Fleet
from heural.sim.episode.ledger import Ledger
from heural.sim.episode.look_ahead import LookAhead
from heural.sim.episode.metrics import EpisodeMetrics
from heural.sim.episode.events import ASSIGNED, UNLOGGED, EventLog
from heural.sim.episode.observer import NULL, Observer
from heural.sim.episode.parts import Part
from heural.sim.rules.reward import StepCost, as_array, step_costs
from heural.sim.episode.schedule import Schedule
from heural.sim.world.settings import INFORMATION
from heural.sim.episode.tasks import Tasks
from heural.sim.episode.view import Robots, WarehouseView


class Decision(NamedTuple):
    """What one decision did: the chosen slot and task, the robot, and equation 1's figures."""

    t: int
    la: tuple
    action: int
    task: int
    robot: int
    cost: StepCost


class Warehouse(Part):
    """One episode on a run's `Setup`: `reset` starts it, `next_decision` and `decide` run it.

    The setup (heural.sim.setup) is not imported: it builds on the motions, which build on the episode."""

    NUMBERS = ("t", "outstanding")
    PARTS = ("tasks", "fleet", "ledger", "la", "schedule", "metrics", "traffic")

    def __init__(self, setup):
        self.setup = setup
        self.layout, self.grid, self.distances = setup.layout, setup.layout.grid, setup.distances
        self.params = setup.params
        self.n = setup.fleet
        # Equation 1's constants, as the compiled decision reads them.
        self.reward = as_array(self.params.reward)

    # ----------------------------------------------------------------- episode set-up
    def reset(self, dataset, observer: Observer | None = None) -> None:
        """Start an episode on `dataset` (tasks and the robots' initial cells and SOC)."""
        p, g = self.params, self.grid
        robots = dataset.robots
        cell = g.cell_of[robots["y"].to_numpy(), robots["x"].to_numpy()]
        soc = robots["soc"].to_numpy(np.float64) if p.charging else np.full(self.n, 100.0)
        self._build(Tasks.of(dataset, g, self.distances), cell, soc)
        for j in range(self.n):
            self.traffic.place(j, int(cell[j]), 0)
        self.watch(observer or NULL)

    def _build(self, tasks: Tasks, cell: np.ndarray, soc: np.ndarray) -> None:
        """The parts of an episode at step 0 with `tasks`, the robots on `cell` with `soc`."""
        p, n = self.params, self.n
        self.tasks = tasks
        self.fleet = fleet = Fleet(n, p.planner.leg_width + p.service_steps, cell, soc)
        self.ledger = Ledger(self.setup.dispatcher, fleet.cell, fleet.soc)
        self.la = LookAhead(p.la)
        self.schedule = Schedule(n)
        self.metrics = EpisodeMetrics(n, len(tasks), len(self.layout.docks))
        self.traffic = self.setup.motion(self.setup, fleet, self.ledger, self.schedule, self.metrics)
        self.t = self.outstanding = 0
        self.ctl = np.zeros(4, dtype=np.int64)

    def watch(self, observer: Observer) -> None:
        """From now on, log what happens for `observer` (heural.sim.episode.events; a fork starts unwatched)."""
        self.log = self.traffic.log = UNLOGGED if observer is NULL else EventLog(observer)
        observer.reset(self)

    @property
    def n_tasks(self) -> int:
        return len(self.tasks)

    # ----------------------------------------------------------------- the loop
    def next_decision(self) -> bool:
        """Advance to the next moment a decision is due; False once every task is delivered."""
        return self._advance(loop.ON, NONE) == loop.DECIDE

    def _advance(self, cont: int, j: int) -> int:
        """Run the compiled loop from `cont` (heural.sim.episode.loop), by the motion (which may start legs
        in the same call: heural.sim.motion.traffic), doing for it what the motion does in Python, until a
        decision is due, the episode ends or (`ctl`) a decision's bookkeeping or a rule's play is done."""
        setup, f, ledger, la, m, tasks, traffic = self.setup, self.fleet, self.ledger, self.la, self.metrics, \
            self.tasks, self.traffic
        dispatcher, cap = ledger.dispatcher, self.n * self.params.outstanding_per_robot
        room = events.room(len(tasks), la.k, self.n)
        # Room for the cells of a few plans and the LA of a few decisions: with less left, the compiled loop
        # leaves the next to Python, which grows the buffer.
        ints_room = 8 * (f.leg_cells.shape[1] + la.k)
        # got is a bool throughout, so the compiled call has one signature (numba compiles one per types).
        got, t_end, moves, step = False, 0, 0, 0
        while True:
            log = self.log
            status, self.t, self.outstanding, rows, ints, j, a, b = traffic.advance(
                f.ints, f.floats, f.flags, f.leg_cells, f.leg_moves, f.queue, ledger.ints, ledger.floats,
                ledger.dock_free_at, la.ints, la.bounds, self.schedule.due, m.counts, m.latencies, tasks.fixed,
                tasks.started, setup.all_distances, self.grid.neighbors, self.layout.docks, dispatcher.dock_rows,
                dispatcher.bat, self.params.charging, setup.longest_trip, cap, traffic.MOVES_BETWEEN_EVENTS,
                log.table(room), log.ints_room(ints_room), log.n, log.n_ints, self.t, self.outstanding, cont, j, got,
                t_end, moves, step, self.ctl, m.figures, self.reward)
            if log is not UNLOGGED:
                log.n, log.n_ints = int(rows), int(ints)
            j, a, b = int(j), int(a), int(b)
            if status == loop.START_LEG:
                got = traffic.start_leg(j, a, b, self.t)
                t_end, moves = traffic.leg_end(j) if got and a in TASK_LEGS else (0, 0)
                cont = loop.LEG_DONE
            elif status == loop.DOCK_LEG:
                traffic.join_dock(a, j)
                got, cont = traffic.start_leg(j, TO_DOCK, int(self.layout.docks[a]), self.t), loop.DOCK_DONE
            elif status == loop.LEAVE_DOCK:
                traffic.wake(traffic.leave_dock(a), self.t)
                cont = loop.DOCK_LEFT
            elif status == loop.ADVANCE:
                step, cont = traffic.next_step(self.t, a), loop.STEP
            elif status == loop.MOVE:
                log.advance(self, a)
                traffic.move(self.t, a)
                step, cont = a, loop.MOVED
            elif status == loop.NOTHING_LEFT:
                raise RuntimeError(f"step {self.t}: nothing left to happen but {self.n_tasks - self.metrics.delivered} "
                                   "tasks undelivered")
            else:
                if status == loop.FINISH:
                    self._finish()
                return status

    def view(self) -> WarehouseView:
        """The decision due now, as policies see it (heural.sim.episode.view)."""
        slots = self.la.slots()
        tasks = self.tasks
        origin, dest = tasks.origin[slots], tasks.dest[slots]
        return WarehouseView.of(
            t=self.t, number=self.metrics.decisions, slots=slots,
            t_stamp=self.la.slot_stamps(), la_size=len(self.la), origin=origin,
            dest=dest, estimates=self.ledger.estimate(origin, dest, tasks.carry[slots], self.t), params=self.params,
            grid=self.grid, _robots=self._robots_now, _fork=self.fork)

    def decide(self, slot: int, view: WarehouseView | None = None, probs=None) -> Decision:
        """Give the task in LA `slot` to the robot `select_robot` picks; returns equation 1's figures."""
        view = view or self.view()
        if view.number != self.metrics.decisions:
            raise RuntimeError(f"step {self.t}: the view is of decision {view.number}, not of the one due")
        est, f, ledger, m = view.estimates, self.fleet, self.ledger, self.metrics
        self.la.check(slot)
        f.queue_room(est.select_robot(slot))
        j, task, t_stamp, *cost = decision.take(
            slot, est.completion, est.trto, est.t_exec, est.end_soc, self.la.ints, self.la.bounds, f.queue, f.queue_len,
            ledger.ints, ledger.floats, m.counts, m.figures, self.tasks.dest, self.t, self.reward)
        assert j != NONE, "the robot's queue had room (queue_room)"
        self.outstanding += 1
        decided = Decision(self.t, tuple(view.slots.tolist()), int(slot), int(task), int(j), StepCost(*cost))
        self.log.task(self.t, int(task), ASSIGNED, int(j))
        self.log.decision(decided, probs)
        # An idle robot starts the task now; the LA fills up again (heural.sim.episode.loop).
        self.ctl[loop.DECIDING] = 1
        self._advance(loop.AFTER_DECISION, int(j))
        return decided

    def play(self, policy, decisions: int | None = None) -> None:
        """Take up to `decisions` decisions by `policy`, fewer if every task is chosen first or the episode
        ends; None: every decision, and on to the episode's end.

        A rule with a compiled twin (`policy.rule`) is played by the compiled loop (module docstring),
        each decision taken and logged as `decide` takes and logs it, and so to the same episode and
        record; any other policy, or a decision the loop leaves to Python, goes through `view` and
        `decide`."""
        rule = policy.rule
        left = self.n_tasks if decisions is None else decisions
        while left > 0 and not self.every_task_chosen():
            if rule is not None:
                self.ctl[loop.PLAYS], self.ctl[loop.RULE], self.ctl[loop.LEAD] = left, *rule
                try:
                    status = self._advance(loop.ON, NONE)
                finally:
                    # Also when the loop raised (Stuck): no later call goes on playing.
                    left, self.ctl[loop.PLAYS], self.ctl[loop.DECIDING] = int(self.ctl[loop.PLAYS]), 0, 0
                if status == loop.FINISH:
                    return
                if status == loop.DECIDED:
                    continue
            elif not self.next_decision():
                return
            view = self.view()
            choice = policy.choose(view)
            self.decide(choice.slot, view, probs=choice.probs)
            left -= 1
        if decisions is None and self.metrics.delivered < self.n_tasks:
            # No decision is left: the loop runs to the last delivery.
            self.next_decision()

    def summary(self) -> dict:
        return self.metrics.summary()

    def cost_so_far(self) -> float:
        """Equation 1's cost of the decisions taken so far."""
        return self.metrics.cost

    def every_task_chosen(self) -> bool:
        """Whether every task of the episode was given to a robot: no decision is left."""
        return self.metrics.decisions == self.n_tasks

    def la_charge(self) -> float:
        """What equation 1 would charge the tasks now in the LA if each were started now (a look-ahead's
        terminal charge): alpha x its age, plus beta x p once past t_threshold."""
        *_, charge = step_costs(0, self.t, self.la.entry_stamps(), self.t, self.params.reward)
        return float(charge.sum())

    def _robots_now(self) -> Robots:
        cells, socs = self.fleet.at([self.t], self.params.battery, self.params.charging)
        ledger = self.ledger
        return Robots(cells[0], self.grid.xy[cells[0]], socs[0], ledger.free_at.copy(), ledger.end_cell.copy(),
                      ledger.end_soc.copy())

    def _finish(self) -> None:
        """Count what legs still under way did up to the makespan, and tell the observer."""
        f = self.fleet
        for j, t0, cells in f.legs():
            if t0 < self.t:
                self.metrics.counted(f.moves_until(j, self.t), min(self.t - t0, len(cells) - 1))
        self.log.advance(self, self.t + 1)
        self.log.finish(self)

    # ----------------------------------------------------------------- forks and saving
    def fork(self, information: str = "full", sampler=None) -> "Warehouse":
        """An independent copy of the running episode, unwatched, that continues exactly as this one would.

        It shares the read-only part (the setup: floor, distances, planner, dispatcher) and the
        task arrays, and copies the rest. `information` is what it knows of the tasks to come:
        `full` all of them; `arrived` only those that have arrived (it ends when they are
        delivered); `la_only` only the LA's, with the buffer behind the LA and the future
        replaced by `sampler(t, arrivals, buffered) -> (t_gen, origin, dest)` (sorted t_gen;
        free-cell indices; as many as it draws): t the step, arrivals the arrival times so far,
        buffered how many of them wait behind the LA (heural.policies.rollout.ArrivalStream).
        """
        if information not in INFORMATION:
            raise ValueError(f"fork: information={information!r}; allowed {', '.join(INFORMATION)}")
        new = parts.fork(self)
        if information == "arrived":
            new.tasks.keep(self.la.tail)
        elif information == "la_only":
            # The sampler is told what an online allocator knows (the step, every arrival time so far,
            # how many wait behind the LA), never the episode's length; the draws before now have arrived.
            head, tail = self.la.head, self.la.tail
            new.tasks.redraw(head, sampler(self.t, self.tasks.t_gen[:tail], tail - head), self.distances)
            new.la.redrawn(new.tasks.arrived(self.t))
            new.metrics.make_room(len(new.tasks))
        return new

    def rebuild(self) -> None:
        """A forked or restored episode starts unwatched, with a control of its own for the loop."""
        self.log = self.traffic.log = UNLOGGED
        self.ctl = np.zeros(4, dtype=np.int64)

    def state_dict(self) -> dict:
        """The whole running episode as plain lists and numbers (for torch.save(weights_only=True))."""
        return parts.state_dict(self)

    def load_state_dict(self, state: dict) -> None:
        """Continue the episode `state_dict` saved, on this warehouse's setup, unwatched."""
        self._build(Tasks.empty(), np.zeros(self.n, dtype=np.int64), np.full(self.n, 100.0))
        parts.load_state_dict(self, state)
