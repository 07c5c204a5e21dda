"""The MCAP record: exact round trip, files torn by a killed run, files that are not MCAP."""

import json

import numpy as np
import pytest
from mcap.reader import make_reader

from heural.errors import ConfigError
from heural.record import SCHEMAS, TOPICS, EpisodeWriter, load_episode, read_messages

EPISODE = {
    "schema_version": 1,
    "config": {"fleet": 2, "la": 5, "charging": False},
    "seed": 7,
    "policy": "fifo",
    "layout": "tiny",
    "width": 4,
    "height": 3,
    "obstacles": [[1, 1]],
    "docks": [[0, 0]],
    "stations": {"origins": [[0, 2]], "destinations": [[3, 2]]},
}


TASK = {"task": 3, "event": "arrived", "robot": None, "origin": [0, 2], "dest": [3, 2]}
DECISION = {
    "la": [3, 3, 3, 3, 3],
    "action": 0,
    "task": 3,
    "robot": 0,
    "trto": 4,
    "ttgt": 0.75,
    "penalty": 0,
    "cost": 4.75,
    "probs": [0.2] * 5,
}
DECISION_WITHOUT_PROBS = {"la": [3], "action": 0, "task": 3, "robot": 1, "trto": 1, "ttgt": 0.0,
                          "penalty": 25, "cost": 26.0}
PLAN = {"robot": 0, "leg": "to_origin", "path": [[2, 0], [2, 1], [1, 2], [0, 2]]}
SUMMARY = {"cost": 30.75, "trto": 5.0, "makespan": 5}


def _robots(t):
    return [
        {"id": 0, "x": t % 4, "y": 0, "soc": 100.0 - t, "state": "to_origin", "task": 3},
        {"id": 1, "x": 3, "y": 2, "soc": 55.5, "state": "idle", "task": None},
    ]


def _write_episode(path):
    """Write a short episode with messages on every topic; return (topic, log_time, data)."""
    written = [("/episode", 0, EPISODE)]
    with EpisodeWriter(path) as writer:
        writer.episode(**{k: v for k, v in EPISODE.items() if k != "schema_version"})
        for t in range(3):
            writer.robots(t, _robots(t))
            written.append(("/robots", t * 10**9, {"t": t, "robots": _robots(t)}))
        writer.task(1, **TASK)
        written.append(("/tasks", 10**9, {"t": 1, **TASK}))
        writer.decision(2, **DECISION)
        written.append(("/decisions", 2 * 10**9, {"t": 2, **DECISION}))
        writer.decision(2, **DECISION_WITHOUT_PROBS)
        written.append(("/decisions", 2 * 10**9, {"t": 2, **DECISION_WITHOUT_PROBS, "probs": None}))
        writer.plan(2, **PLAN)
        written.append(("/plans", 2 * 10**9, {"t": 2, **PLAN}))
        writer.summary(5, SUMMARY)
        written.append(("/summary", 5 * 10**9, {"t": 5, **SUMMARY}))
    return written


def test_round_trip_is_exact(tmp_path):
    path = tmp_path / "nested" / "episode.mcap"
    written = _write_episode(path)

    read = [(m.topic, m.log_time, m.data) for m in read_messages(path)]
    assert read == written

    record = load_episode(path)
    assert record.complete is True
    assert record.episode == EPISODE
    assert record.robots == [data for topic, _, data in written if topic == "/robots"]
    assert record.tasks == [{"t": 1, **TASK}]
    assert record.plans == [{"t": 2, **PLAN}]
    assert [d["robot"] for d in record.decisions] == [0, 1]
    assert record.summary == {"t": 5, **SUMMARY}


def test_channels_carry_json_and_their_jsonschema(tmp_path):
    path = tmp_path / "episode.mcap"
    _write_episode(path)
    with open(path, "rb") as file:
        reader = make_reader(file)
        summary = reader.get_summary()
        channels = {c.topic: c for c in summary.channels.values()}
        assert sorted(channels) == sorted(TOPICS)
        for topic, channel in channels.items():
            assert channel.message_encoding == "json"
            assert summary.schemas[channel.schema_id].encoding == "jsonschema"
            assert json.loads(summary.schemas[channel.schema_id].data) == SCHEMAS[topic]
        for _, channel, message in reader.iter_messages(log_time_order=False):
            t = 0 if channel.topic == "/episode" else json.loads(message.data)["t"]
            assert message.log_time == message.publish_time == t * 10**9


def test_numpy_values_are_recorded_as_plain_json(tmp_path):
    path = tmp_path / "episode.mcap"
    with EpisodeWriter(path) as writer:
        writer.episode(
            config={}, seed=np.int64(3), policy="random", layout="tiny", width=np.int32(4),
            height=3, obstacles=np.array([[1, 1], [2, 1]]), docks=[], stations=None,
        )
        robot = {"id": np.int64(0), "x": 1, "y": 2, "soc": np.float32(50.5), "state": "idle",
                 "task": None}
        writer.robots(np.int64(1), [robot])
    first, second = read_messages(path)
    assert first.data["seed"] == 3 and first.data["width"] == 4
    assert first.data["obstacles"] == [[1, 1], [2, 1]] and first.data["stations"] is None
    assert second.log_time == 10**9
    assert second.data == {
        "t": 1,
        "robots": [{"id": 0, "x": 1, "y": 2, "soc": 50.5, "state": "idle", "task": None}],
    }


def _write_long(writer, steps):
    writer.episode(**{k: v for k, v in EPISODE.items() if k != "schema_version"})
    for t in range(steps):
        writer.robots(t, _robots(t))


def test_killed_run_keeps_every_flushed_chunk(tmp_path):
    path = tmp_path / "killed.mcap"
    steps = 400
    writer = EpisodeWriter(path, chunk_size=4096)
    _write_long(writer, steps)
    # No close: the file is as a killed run leaves it, without its last chunk and footer.
    messages = list(read_messages(path))
    robots = [m.data for m in messages[1:]]
    assert messages[0].data == EPISODE
    assert robots == [{"t": t, "robots": _robots(t)} for t in range(len(robots))]
    per_message = len(json.dumps({"t": 0, "robots": _robots(0)}, separators=(",", ":")))
    assert len(robots) >= steps - 4096 // per_message - 1
    assert len(robots) < steps
    record = load_episode(path)
    assert record.complete is False and record.summary is None
    writer.close()


def test_truncated_file_reads_as_a_prefix(tmp_path):
    path = tmp_path / "full.mcap"
    with EpisodeWriter(path, chunk_size=4096) as writer:
        _write_long(writer, 400)
        writer.summary(400, {"cost": 1.0})
    full = [(m.topic, m.log_time, m.data) for m in read_messages(path)]
    data = path.read_bytes()
    cut = tmp_path / "cut.mcap"
    lengths = []
    n = len(data)
    for size in (9, 40, n // 3, n // 2, n - 2000, n - 300, n - 9):
        cut.write_bytes(data[:size])
        read = [(m.topic, m.log_time, m.data) for m in read_messages(cut)]
        assert read == full[: len(read)]
        lengths.append(len(read))
        if read:
            assert load_episode(cut).complete is False
    assert lengths == sorted(lengths)
    assert 0 < lengths[3] < len(full)
    assert lengths[-1] == len(full)


@pytest.mark.parametrize("content", [b"", b"MCAP", b"not an mcap file", b"\x89MCAP1\r\nxxxx"])
def test_not_mcap_is_a_config_error(tmp_path, content):
    path = tmp_path / "bad.mcap"
    path.write_bytes(content)
    with pytest.raises(ConfigError, match="bad.mcap: not an MCAP file"):
        list(read_messages(path))
    with pytest.raises(ConfigError, match="bad.mcap"):
        load_episode(path)
