"""`EpisodeWriter`: the one writer of an episode's MCAP file (docs/model.md, The MCAP record schema)."""

import json
from itertools import accumulate
from pathlib import Path

import numpy as np

from heural.errors import ConfigError
from heural.record import schema
from heural.record.mcap_file import McapFile

_NS_PER_STEP = 10**9
# A robot state's code and its JSON text.
_STATE_TEXT = {code: f'"{name}"' for code, name in enumerate(schema.ROBOT_STATES)}


class RecordingTooLarge(ConfigError):
    """A recording passed the writer's `max_bytes`; the partial file is gone."""


def _plain(value):
    """Turn the numpy scalars and arrays json cannot encode into plain Python values.

    It is json's `default` hook, so it runs only on what json does not know itself: plain
    ints, floats, lists and dicts (all the simulator passes per step) cost nothing extra.
    """
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(f"{type(value).__name__} cannot be recorded as JSON")


_encode = json.JSONEncoder(separators=(",", ":"), default=_plain).encode


def _as_list(column):
    return column.tolist() if isinstance(column, np.ndarray) else column


class _Texts(dict):
    """The JSON text of each value a /robots column takes, made the first time it is seen.

    Cells, SOC values and task ids repeat from step to step, so most steps format nothing
    new: json's repr of a float is otherwise the largest cost of the message.
    """

    def __init__(self, encode):
        super().__init__()
        self._encode = encode

    def __missing__(self, value) -> str:
        text = self[value] = self._encode(value)
        return text


def _task_text(task: int) -> str:
    return "null" if task < 0 else _encode(task)


class EpisodeWriter:
    """Write one episode to `path` as MCAP: JSON messages, log_time = publish_time = t x 1e9 ns.

    Chunks are zstd-compressed (zstandard comes with `mcap`) and carry CRCs, as do the data
    and summary sections. The chunk boundary is ours, not the mcap Writer's: once
    `chunk_size` bytes of messages are pending, the chunk is written and the file flushed,
    so a run killed mid-episode loses at most the last chunk. The `/episode` message is
    flushed at once, so even such a file says what it holds.

    With `max_bytes`, a file that grows past that many bytes is removed, and the write that
    passed the bound raises RecordingTooLarge: an episode that never ends cannot fill the disk.
    """

    def __init__(self, path, chunk_size: int = 32 * 1024, max_bytes: int | None = None):
        self._path = Path(path)
        self._path.parent.mkdir(parents=True, exist_ok=True)
        self._file = open(self._path, "wb")
        self._mcap = McapFile(self._file, profile="", library="heural")
        self._chunk_size = chunk_size
        self._max_bytes = max_bytes
        self._pending = 0
        self._t = 0
        self._closed = False
        self._cells, self._soc, self._tasks = _Texts(_encode), _Texts(_encode), _Texts(_task_text)
        self._channels = {}
        for topic, topic_schema in schema.SCHEMAS.items():
            schema_id = self._mcap.schema(name=topic.lstrip("/"), encoding="jsonschema",
                                          data=json.dumps(topic_schema).encode())
            self._channels[topic] = self._mcap.channel(topic=topic, message_encoding="json", schema_id=schema_id)
        self._channel_of = np.array([self._channels[topic] for topic in schema.TOPICS], np.int64)

    def _write(self, topic: str, t, message: dict) -> None:
        """Add one message at step t, encoded as JSON."""
        self._add(topic, t, _encode(message).encode())

    def _add(self, topic: str, t, data: bytes) -> None:
        """Add one message's JSON at step t; write and flush the chunk once it is big enough."""
        self.add_many(np.array([schema.TOPICS.index(topic)]), np.array([t], np.int64), [data])

    def add_many(self, topics: np.ndarray, steps: np.ndarray, datas: list[bytes]) -> None:
        """Add messages in order, message k's JSON `datas[k]` on topic `schema.TOPICS[topics[k]]` at step
        `steps[k]` (int64 arrays): what as many `_add` calls would write, the chunks cut after the same
        messages, each chunk's part packed at once."""
        ids = self._channel_of[topics]
        times = steps * _NS_PER_STEP
        # sent[k]: the bytes of messages 0..k; the chunk is cut after the first message that brings
        # the pending bytes to chunk_size.
        sent = np.cumsum(np.fromiter(map(len, datas), np.int64, len(datas)))
        start, before = 0, 0
        while start < len(datas):
            last = int(np.searchsorted(sent, self._chunk_size - self._pending + before))
            if last >= len(datas):
                self._mcap.add(ids[start:], times[start:], datas[start:])
                self._t = int(steps[-1])
                self._pending += int(sent[-1]) - before
                return
            self._mcap.add(ids[start:last + 1], times[start:last + 1], datas[start:last + 1])
            self._t = int(steps[last])
            self._flush()
            start, before = last + 1, int(sent[last])

    def _flush(self) -> None:
        """Write the chunk in progress to disk and flush the file."""
        self._mcap.cut()
        self._pending = 0
        self._guard()

    def _guard(self) -> None:
        """Remove the file and raise RecordingTooLarge once it holds more than `max_bytes`."""
        if self._max_bytes is None or self._file.tell() <= self._max_bytes:
            return
        self._closed = True
        self._file.close()
        self._path.unlink()
        raise RecordingTooLarge(
            f"{self._path}: the recording passed its bound of {self._max_bytes:,} bytes at step {self._t} and was "
            f"removed; raise the bound with eval.max_record_mb")

    def episode(
        self, *, config, seed, policy, layout, width, height, obstacles, docks, stations
    ) -> None:
        """Record what the episode ran on; `stations` is None on a layout without stations."""
        self._write(
            schema.EPISODE,
            0,
            {
                "schema_version": schema.SCHEMA_VERSION,
                "config": config,
                "seed": seed,
                "policy": policy,
                "layout": layout,
                "width": width,
                "height": height,
                "obstacles": obstacles,
                "docks": docks,
                "stations": stations,
            },
        )
        self._flush()

    def robots(self, t, *, x, y, soc, state, task) -> None:
        """Record every robot at step t as columns, index = robot id (schema version 2).

        One entry per robot in each: the cell `x`, `y`; `soc` in %; `state` as codes into
        ROBOT_STATES; `task` the task id or -1 for none. Lists or numpy arrays, which are
        turned into lists once. This runs at every step, so the JSON is joined from the
        columns' cached texts (_Texts): it is the text json would write for the same columns.
        """
        x, y, soc, state, task = map(_as_list, (x, y, soc, state, task))
        if not len(x) == len(y) == len(soc) == len(state) == len(task):
            raise ValueError(f"robots at step {t}: columns of lengths {[len(c) for c in (x, y, soc, state, task)]}")
        join, cells = ",".join, self._cells.__getitem__
        self._add(schema.ROBOTS, t, (
            f'{{"t":{int(t)},"x":[{join(map(cells, x))}],"y":[{join(map(cells, y))}],'
            f'"soc":[{join(map(self._soc.__getitem__, soc))}],"state":[{join(map(_STATE_TEXT.__getitem__, state))}],'
            f'"task":[{join(map(self._tasks.__getitem__, task))}]}}').encode())

    def task(self, t, *, task, event, robot, origin, dest) -> None:
        """Record a change of a task's state; `robot` is None until it is assigned."""
        self._write(
            schema.TASKS,
            t,
            {
                "t": t,
                "task": task,
                "event": event,
                "robot": robot,
                "origin": origin,
                "dest": dest,
            },
        )

    def plan(self, t, *, robot, leg, path) -> None:
        """Record a planned leg: `path` holds the robot's cells from step t on, one per step."""
        self._write(schema.PLANS, t, {"t": t, "robot": robot, "leg": leg, "path": path})

    def decision(
        self, t, *, la, action, task, robot, trto, ttgt, penalty, cost, probs=None
    ) -> None:
        """Record one decision: the LA's task ids, the chosen slot, task and robot, and the
        terms of eq. 1; `probs` is the policy's distribution over the LA, when it has one."""
        self._write(
            schema.DECISIONS,
            t,
            {
                "t": t,
                "la": la,
                "action": action,
                "task": task,
                "robot": robot,
                "trto": trto,
                "ttgt": ttgt,
                "penalty": penalty,
                "cost": cost,
                "probs": probs,
            },
        )

    def summary(self, t, summary: dict) -> None:
        """Record the episode's cost, its components and realized figures, as the last message."""
        self._write(schema.SUMMARY, t, {"t": t, **summary})

    def close(self) -> None:
        """Write the last chunk, the summary section and the footer; a second call does nothing."""
        if self._closed:
            return
        self._mcap.finish()
        self._guard()
        self._closed = True
        self._file.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc_info) -> None:
        self.close()
