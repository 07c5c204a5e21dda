"""`Recorder`: the observer that writes an episode to MCAP as it unfolds (docs/model.md, The MCAP record schema)."""

import numpy as np

from heural.record.writer import EpisodeWriter
from heural.sim.fleet import STATE_NAMES
from heural.sim.observer import Observer


class Recorder(Observer):
    """Writes every task event, decision and plan, and where every robot stands at every step."""

    def __init__(self, writer: EpisodeWriter):
        self.writer = writer

    def reset(self, wh) -> None:
        """Watch `wh` from its current step on (the start of an episode, or a fork taking over)."""
        self.wh = wh
        self.xy = wh.grid.xy
        self._frame_t = wh.t - 1

    def _cells(self, task: int) -> dict:
        o, d = self.xy[self.wh.tasks.origin[task]], self.xy[self.wh.tasks.dest[task]]
        return {"origin": [int(o[0]), int(o[1])], "dest": [int(d[0]), int(d[1])]}

    def task(self, t, task, event, robot) -> None:
        self.writer.task(t, task=int(task), event=event, robot=None if robot < 0 else int(robot), **self._cells(task))

    def decision(self, decision, probs) -> None:
        cost = decision.cost
        self.writer.decision(decision.t, la=list(decision.la), action=decision.action, task=decision.task,
                             robot=decision.robot, trto=cost.trto, ttgt=cost.ttgt, penalty=cost.penalty,
                             cost=cost.total, probs=None if probs is None else [float(x) for x in probs])

    def plan(self, leg, state) -> None:
        self.writer.plan(leg.t0, robot=leg.robot, leg=STATE_NAMES[state], path=self.xy[leg.cells].tolist())

    def advance(self, wh, until) -> None:
        """Write /robots for every step from the last one written up to, not including, `until`.

        States and tasks do not change between the simulator's events, only positions and SOC,
        so the block's columns come from one compiled look-up (Fleet.at).
        """
        steps = np.arange(max(self._frame_t + 1, 0), until)
        if not len(steps):
            return
        cells, socs = wh.fleet.at(steps, wh.params.battery, wh.params.charging)
        xy = self.xy[cells]
        socs = np.round(socs, 3)
        state, task = wh.fleet.state.tolist(), wh.fleet.task.tolist()
        for i, t in enumerate(steps.tolist()):
            self.writer.robots(t, x=xy[i, :, 0], y=xy[i, :, 1], soc=socs[i], state=state, task=task)
        self._frame_t = max(self._frame_t, until - 1)

    def finish(self, wh) -> None:
        self.writer.summary(wh.t, wh.summary())
