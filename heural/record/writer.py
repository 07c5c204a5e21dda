"""`EpisodeWriter`: the one writer of an episode's MCAP file (SPEC section 7)."""

import json
import sys
from pathlib import Path

import numpy as np
from mcap.writer import CompressionType, Writer

from heural.record import schema

_NS_PER_STEP = 10**9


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


class EpisodeWriter:
    """Write one episode to `path` as MCAP: JSON messages, log_time = publish_time = t x 1e9 ns.

    Chunks are zstd-compressed (zstandard comes with `mcap`). The chunk boundary is ours,
    not the mcap Writer's: once `chunk_size` bytes of messages are pending, the chunk is
    written and the file flushed, so a run killed mid-episode loses at most the last chunk.
    The `/episode` message is flushed at once, so even such a file says what it holds.
    """

    def __init__(self, path, chunk_size: int = 32 * 1024):
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        self._file = open(path, "wb")
        # sys.maxsize: the mcap Writer never cuts a chunk by itself (see _write).
        self._mcap = Writer(self._file, chunk_size=sys.maxsize, compression=CompressionType.ZSTD)
        self._mcap.start(profile="", library="heural")
        self._chunk_size = chunk_size
        self._pending = 0
        self._closed = False
        self._channels = {}
        for topic, topic_schema in schema.SCHEMAS.items():
            schema_id = self._mcap.register_schema(
                name=topic.lstrip("/"),
                encoding="jsonschema",
                data=json.dumps(topic_schema).encode(),
            )
            self._channels[topic] = self._mcap.register_channel(
                topic=topic, message_encoding="json", schema_id=schema_id
            )

    def _write(self, topic: str, t, message: dict) -> None:
        """Add one message at step t; write and flush the chunk once it is big enough."""
        data = _encode(message).encode()
        time = int(t) * _NS_PER_STEP
        self._mcap.add_message(self._channels[topic], log_time=time, data=data, publish_time=time)
        self._pending += len(data)
        if self._pending >= self._chunk_size:
            self._flush()

    def _flush(self) -> None:
        """Write the chunk in progress to disk (mcap's flush also flushes the file)."""
        self._mcap.flush()
        self._pending = 0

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

    def robots(self, t, robots) -> None:
        """Record every robot at step t: dicts with id, x, y, soc, state, task."""
        self._write(schema.ROBOTS, t, {"t": t, "robots": robots})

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
        self._closed = True
        self._mcap.finish()
        self._file.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc_info) -> None:
        self.close()
