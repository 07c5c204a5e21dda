"""`Recorder`: the observer that writes an episode to MCAP from its event log (docs/model.md, The MCAP record schema)."""

import numpy as np

from heural.record import schema
from heural.record.messages import MessageTexts
from heural.record.writer import EpisodeWriter
from heural.sim.events import DECISION, PLAN, Events
from heural.sim.observer import Observer

# The messages a batch gathers before they are built and written: about a chunk's worth (EpisodeWriter).
BATCH = 256


class Recorder(Observer):
    """Writes every task event, decision and plan, and where every robot stands at every step.

    At each advance it keeps the drained events and the robots' columns of the steps now
    final (one compiled look-up, Fleet.at: states and tasks do not change between events);
    once a batch holds `BATCH` messages, or the episode ends, it builds their texts per topic
    in bulk (heural.record.messages) and writes them in the order they happened: at each
    advance, the events of the step, then the steps up to the next one. A run killed
    mid-episode loses the batch in progress as well as the writer's last chunk.
    """

    def __init__(self, writer: EpisodeWriter):
        self.writer = writer
        self.wh = None

    def reset(self, wh) -> None:
        """Watch `wh` from its current step on (the start of an episode, or a fork taking over,
        when what the episode watched before logged since its last advance is written first)."""
        if self.wh is not None and self.wh is not wh:
            self._keep(self.wh.log.drain(), np.zeros(0, np.int64))
            self._write()
        self.wh = wh
        self.texts = MessageTexts(wh.grid.xy)
        self._frame_t = wh.t - 1
        self._blocks, self._pending = [], 0

    def _keep(self, events: Events, steps: np.ndarray) -> None:
        """Keep a copy of `events` and the robots' columns at `steps`, to be written with the batch."""
        wh = self.wh
        frames = None
        if len(steps):
            cells, socs = wh.fleet.at(steps, wh.params.battery, wh.params.charging)
            frames = (steps, cells, socs, wh.fleet.state.copy(), wh.fleet.task.copy())
        self._blocks.append((events.rows.copy(), events.ints.copy(), events.floats.copy(), frames))
        self._pending += len(events.rows) + len(steps)

    def advance(self, wh, events: Events, until: int) -> None:
        """Keep the events drained and /robots for every step from the last one kept up to, not including, `until`."""
        steps = np.arange(max(self._frame_t + 1, 0), until)
        self._keep(events, steps)
        self._frame_t = max(self._frame_t, until - 1)
        if self._pending >= BATCH:
            self._write()

    def finish(self, wh) -> None:
        self._write()
        self.writer.summary(wh.t, wh.summary())

    def _write(self) -> None:
        """Build the batch's messages, each topic's at once, and write them in order: each block's events, then its steps."""
        if not self._blocks:
            return
        blocks, self._blocks, self._pending = self._blocks, [], 0
        counts = np.array([(len(rows), len(frames[0]) if frames else 0) for rows, _, _, frames in blocks], np.int64)
        is_frame = np.repeat(np.tile([False, True], len(blocks)), counts.ravel())
        datas = np.empty(len(is_frame), object)
        topics = np.full(len(is_frame), schema.ROBOTS, object)
        steps = np.empty(len(is_frame), np.int64)
        if counts[:, 0].any():
            rows = self._events(blocks)
            datas[~is_frame], topics[~is_frame], steps[~is_frame] = self._event_texts(rows, *self._buffers(blocks))
        framed = [frames for *_, frames in blocks if frames]
        if framed:
            t, cells, socs, state, task = (np.concatenate(column) for column in zip(*(
                (f[0], f[1], f[2], f[3][None], f[4][None]) for f in framed)))
            per_block = [len(f[0]) for f in framed]
            state, task = np.repeat(state, per_block, axis=0), np.repeat(task, per_block, axis=0)
            datas[is_frame] = self.texts.robots(t, cells, socs, state, task)
            steps[is_frame] = t
        self.writer.add_many(topics.tolist(), steps.tolist(), datas.tolist())

    @staticmethod
    def _events(blocks) -> np.ndarray:
        """The blocks' rows as one array, their offsets into the joined buffers (`_buffers`)."""
        rows = np.concatenate([r for r, *_ in blocks])
        sizes = np.array([(len(r), len(i), len(f)) for r, i, f, _ in blocks], np.int64)
        bases = np.cumsum(sizes[:, 1:], axis=0) - sizes[:, 1:]
        ints_base, floats_base = (np.repeat(bases[:, k], sizes[:, 0]) for k in (0, 1))
        for name, base in (("lo", ints_base), ("hi", ints_base), ("plo", floats_base), ("phi", floats_base)):
            rows[name] += base
        return rows

    @staticmethod
    def _buffers(blocks) -> tuple[np.ndarray, np.ndarray]:
        return np.concatenate([i for _, i, _, _ in blocks]), np.concatenate([f for _, _, f, _ in blocks])

    def _event_texts(self, rows, ints, floats) -> tuple[list, list, np.ndarray]:
        """The messages of the event rows, in their order: their texts, topics and steps."""
        kind = rows["kind"]
        texts, names = np.empty(len(rows), object), np.empty(len(rows), object)
        tasks, plans, decisions = kind < PLAN, kind == PLAN, kind == DECISION
        origin, dest = self.wh.tasks.origin, self.wh.tasks.dest
        for mask, topic, build in ((tasks, schema.TASKS, lambda r: self.texts.tasks_events(r, origin, dest)),
                                   (plans, schema.PLANS, lambda r: self.texts.plans(r, ints)),
                                   (decisions, schema.DECISIONS, lambda r: self.texts.decisions(r, ints, floats))):
            if mask.any():
                texts[mask] = build(rows[mask])
                names[mask] = topic
        return texts, names, rows["t"]
