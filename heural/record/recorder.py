"""`Recorder`: the observer that writes an episode to MCAP from its event log (docs/model.md, The MCAP record schema)."""

import numpy as np

from heural.record import schema
from heural.record.messages import MessageTexts
from heural.record.writer import EpisodeWriter
from heural.sim.episode.events import DECISION, PLAN, Events, joined
from heural.sim.episode.observer import Observer

# The messages a batch gathers before they are built and written: a few of the writer's chunks.
BATCH = 512
# The topics' codes for EpisodeWriter.add_many.
_ROBOTS, _TASKS, _PLANS, _DECISIONS = (schema.TOPICS.index(t) for t in
                                       (schema.ROBOTS, schema.TASKS, schema.PLANS, schema.DECISIONS))


class Recorder(Observer):
    """Writes every task event, decision and plan, and where every robot stands at every step.

    At each advance it keeps a copy of the events drained and the robots' columns of the steps
    now final (one compiled look-up, Fleet.at: states and tasks do not change between events). Once a batch holds `BATCH` messages, or the episode ends,
    it builds each topic's texts at once (heural.record.messages) and writes them in the
    order they happened: at each advance, the step's events, then the steps up to the next
    one. A run killed mid-episode loses the batch in progress as well as the writer's last chunk.
    """

    def __init__(self, writer: EpisodeWriter):
        self.writer = writer
        self.wh = None

    def reset(self, wh) -> None:
        """Watch `wh` from its current step on (the start of an episode, or a fork taking over, when what
        the episode watched before logged since its last advance is written first, with the batch)."""
        if self.wh is not None and self.wh is not wh:
            self._keep(self.wh.log.drain(), 0, 0)
            self._write()
        self.wh = wh
        self.texts = MessageTexts(wh.grid.xy)
        self._frame_t = wh.t - 1
        self._open_batch()

    def _open_batch(self) -> None:
        """An empty batch. It is flat lists of numbers, bytes and arrays, which the garbage collector does
        not track: a tuple an advance, alive until the batch is written, would make it sweep the heap often."""
        self._events, self._steps, self._pending = [], [], 0  # per advance: its events, its steps
        self._rows, self._ints, self._floats = [], [], []  # per advance with events (Events.packed)
        self._starts, self._cells, self._socs, self._state, self._task = [], [], [], [], []  # per advance with steps

    def _keep(self, events: Events, start: int, until: int) -> None:
        """Add `events` and the robots' columns at steps start..until-1 to the batch."""
        if len(events.rows):
            rows, ints, floats = events.packed()
            self._rows.append(rows)
            self._ints.append(ints)
            self._floats.append(floats)
        if until > start:
            wh = self.wh
            cells, socs = wh.fleet.at(np.arange(start, until), wh.params.battery, wh.params.charging)
            self._starts.append(start)
            self._cells.append(cells)
            self._socs.append(socs)
            self._state.append(wh.fleet.state.copy())
            self._task.append(wh.fleet.task.copy())
        self._events.append(len(events.rows))
        self._steps.append(max(until - start, 0))
        self._pending += len(events.rows) + until - start

    def advance(self, wh, events: Events, until: int) -> None:
        """Keep the events drained and /robots for every step from the last one kept up to, not including, `until`."""
        start = max(self._frame_t + 1, 0)
        self._keep(events, start, until)
        self._frame_t = max(self._frame_t, until - 1)
        if self._pending >= BATCH:
            self._write()

    def finish(self, wh) -> None:
        self._write()
        self.writer.summary(wh.t, wh.summary())

    def _write(self) -> None:
        """Build the batch's messages, each topic's at once, and write them in order: each advance's events, then its steps."""
        counts = np.column_stack([self._events, self._steps]).astype(np.int64).ravel()
        is_frame = np.repeat(np.tile([False, True], len(counts) // 2), counts)
        if len(is_frame):
            datas = np.empty(len(is_frame), object)
            topics = np.full(len(is_frame), _ROBOTS, np.int64)
            steps = np.empty(len(is_frame), np.int64)
            if self._rows:
                events = joined(self._rows, self._ints, self._floats)
                datas[~is_frame], topics[~is_frame] = self._event_texts(events)
                steps[~is_frame] = events.rows["t"]
            if self._starts:
                per_advance = counts[1::2][counts[1::2] > 0]
                # Each advance's steps run on from its first.
                t = np.arange(int(per_advance.sum())) + np.repeat(
                    np.array(self._starts) - (np.cumsum(per_advance) - per_advance), per_advance)
                datas[is_frame] = self.texts.robots(t, np.concatenate(self._cells), np.concatenate(self._socs),
                                                    np.stack(self._state), np.stack(self._task), per_advance)
                steps[is_frame] = t
            self.writer.add_many(topics, steps, datas.tolist())
        self._open_batch()

    def _event_texts(self, events: Events) -> tuple[np.ndarray, np.ndarray]:
        """The messages of the logged events, in their order: their texts and topic codes."""
        rows = events.rows
        kind = rows["kind"]
        texts, names = np.empty(len(rows), object), np.empty(len(rows), np.int64)
        origin, dest = self.wh.tasks.origin, self.wh.tasks.dest
        for mask, topic, build in (
                (kind < PLAN, _TASKS, lambda r: self.texts.tasks_events(r, origin, dest)),
                (kind == PLAN, _PLANS, lambda r: self.texts.plans(r, events.ints)),
                (kind == DECISION, _DECISIONS, lambda r: self.texts.decisions(r, events.ints, events.floats))):
            if mask.any():
                texts[mask] = build(rows[mask])
                names[mask] = topic
        return texts, names
