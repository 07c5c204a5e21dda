"""The MCAP record: exact round trip, every schema version, files torn by a killed run, the size guard.

data/tiny_v1.mcap and data/tiny_v2.mcap are one episode recorded twice, by the writer of
schema version 1 (commit 57c67e1) and of version 2: fifo on an open 8 x 5 floor with a dock
at (0, 4), 3 robots starting at (0, 0), (7, 4), (4, 2) with SOC 100, 61.5, 70.25, 5 tasks,
LA 2, charging with 2 % a move and a threshold of 50 %; 40 steps, both robots 0 and 1 charge.
"""

import json
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader

from heural.errors import ConfigError
from heural.record import (
    ROBOT_STATES, SCHEMAS, TOPICS, EpisodeWriter, RecordingTooLarge, RobotFrames, load_episode, read_messages,
)
from heural.record.schema import schemas
from heural.sim.episode.fleet import RobotState

DATA = Path(__file__).parent / "data"

EPISODE = {
    "schema_version": 3,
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
    """The writer's arguments at step t: robot 0 heads for task 3, robot 1 waits idle."""
    return {"x": [t % 4, 3], "y": [0, 2], "soc": [100.0 - t, 55.5], "state": [1, 0], "task": [3, -1]}


def _robots_message(t):
    return {"t": t, "x": [t % 4, 3], "y": [0, 2], "soc": [100.0 - t, 55.5], "state": ["to_origin", "idle"],
            "task": [3, None]}


def _write_episode(path):
    """Write a short episode with messages on every topic; return (topic, log_time, data)."""
    written = [("/episode", 0, EPISODE)]
    with EpisodeWriter(path) as writer:
        writer.episode(**{k: v for k, v in EPISODE.items() if k != "schema_version"})
        for t in range(3):
            writer.robots(t, **_robots(t))
            written.append(("/robots", t * 10**9, _robots_message(t)))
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
    assert record.robots == RobotFrames(
        t=np.array([0, 1, 2]),
        x=np.array([[0, 3], [1, 3], [2, 3]]),
        y=np.array([[0, 2]] * 3),
        soc=np.array([[100.0, 55.5], [99.0, 55.5], [98.0, 55.5]]),
        state=np.array([[1, 0]] * 3),
        task=np.array([[3, -1]] * 3),
    )
    assert [column.dtype for column in vars(record.robots).values()] == [np.int64] * 3 + [np.float64, np.int8, np.int64]
    assert record.robots.xy[1].tolist() == [[1, 0], [3, 2]]
    assert record.tasks == [{"t": 1, **TASK}]
    assert record.plans == [{"t": 2, **PLAN}]
    assert [d["robot"] for d in record.decisions] == [0, 1]
    assert record.summary == {"t": 5, **SUMMARY}


def test_robot_frames_compare_by_their_columns():
    frames = RobotFrames(*(np.zeros((2, 3)) for _ in range(6)))
    same = RobotFrames(*(np.zeros((2, 3)) for _ in range(6)))
    other = RobotFrames(*(np.zeros((2, 3)) for _ in range(5)), np.ones((2, 3)))
    assert frames == same and frames != other and frames != "frames"
    assert len(frames) == 2 and frames.n == 3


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
        writer.robots(np.int64(1), x=np.array([1, 0]), y=np.array([2, 0], np.int32),
                      soc=np.array([50.5, 12.25], np.float32), state=np.array([0, 5]), task=np.array([-1, 7]))
    first, second = read_messages(path)
    assert first.data["seed"] == 3 and first.data["width"] == 4
    assert first.data["obstacles"] == [[1, 1], [2, 1]] and first.data["stations"] is None
    assert second.log_time == 10**9
    assert second.data == {"t": 1, "x": [1, 0], "y": [2, 0], "soc": [50.5, 12.25], "state": ["idle", "aside"],
                           "task": [None, 7]}


def test_robots_are_the_json_text_json_writes(tmp_path):
    path = tmp_path / "episode.mcap"
    steps = [
        {"x": [0, 63, 7], "y": [5, 0, 7], "soc": [100, 0.1, 12.345], "state": [0, 4, 5], "task": [-1, 0, 504]},
        {"x": [1, 63, 7], "y": [5, 1, 7], "soc": [99.8, 0.1, 1e-05], "state": [1, 4, 5], "task": [12, 0, -1]},
    ]
    with EpisodeWriter(path) as writer:
        for t, columns in enumerate(steps):
            writer.robots(t, **columns)
    with open(path, "rb") as file:
        written = [message.data for _, _, message in make_reader(file).iter_messages()]
    expected = [{"t": t, **columns, "state": [ROBOT_STATES[code] for code in columns["state"]],
                 "task": [None if i < 0 else i for i in columns["task"]]} for t, columns in enumerate(steps)]
    assert written == [json.dumps(message, separators=(",", ":")).encode() for message in expected]


def test_the_simulators_state_codes_are_the_records():
    # The simulator passes its state codes as they are; the writer names them by ROBOT_STATES,
    # which must stay the names of docs/model.md, The MCAP record schema, whatever the enum is called in the code.
    assert ROBOT_STATES == ("idle", "to_origin", "to_dest", "to_dock", "charging", "aside", "stranded")
    assert [ROBOT_STATES[s] for s in RobotState] == [s.name.lower() for s in RobotState]


def test_columns_of_different_lengths_are_refused(tmp_path):
    with EpisodeWriter(tmp_path / "episode.mcap") as writer:
        with pytest.raises(ValueError, match=r"robots at step 4: columns of lengths \[2, 2, 1, 2, 2\]"):
            writer.robots(4, **{**_robots(4), "soc": [1.0]})


def test_the_version_1_file_reads_as_its_version_2_twin():
    old, new = load_episode(DATA / "tiny_v1.mcap"), load_episode(DATA / "tiny_v2.mcap")
    assert (old.episode.pop("schema_version"), new.episode.pop("schema_version")) == (1, 2)
    assert old.episode == new.episode
    assert old.robots == new.robots
    assert (old.tasks, old.plans, old.decisions, old.summary) == (new.tasks, new.plans, new.decisions, new.summary)
    assert old.complete and new.complete

    robots = old.robots
    assert len(robots) == 40 and robots.n == 3
    np.testing.assert_array_equal(robots.t, np.arange(40))
    assert robots.x[[0, 20, 39]].tolist() == [[0, 7, 4], [5, 0, 7], [6, 0, 7]]
    assert robots.y[[0, 20, 39]].tolist() == [[0, 4, 2], [2, 4, 1], [2, 0, 1]]
    assert robots.soc[[0, 20, 39]].tolist() == [[100.0, 61.5, 70.25], [62.0, 100.0, 54.25], [80.0, 72.0, 54.25]]
    assert robots.state[[0, 20, 39]].tolist() == [[1, 0, 0], [2, 1, 0], [0, 0, 0]]
    assert robots.task[[0, 20, 39]].tolist() == [[0, -1, -1], [1, 3, -1], [-1, -1, -1]]
    # Robot 1 charges at steps 18-19, robot 0 at 27-28, both on the dock (0, 4).
    assert np.argwhere(robots.state == 4).tolist() == [[18, 1], [19, 1], [27, 0], [28, 0]]
    assert {(int(robots.x[k, j]), int(robots.y[k, j])) for k, j in np.argwhere(robots.state == 4)} == {(0, 4)}


@pytest.mark.parametrize("version", [1, 2])
def test_each_fixture_carries_the_schemas_of_its_version(version):
    with open(DATA / f"tiny_v{version}.mcap", "rb") as file:
        summary = make_reader(file).get_summary()
    carried = {c.topic: json.loads(summary.schemas[c.schema_id].data) for c in summary.channels.values()}
    assert carried == schemas(version)
    assert schemas(1)["/robots"] != schemas(2)["/robots"] != schemas(3)["/robots"] and SCHEMAS == schemas(3)
    # Version 3 names one state more: a robot stranded on a flat battery.
    assert schemas(3)["/robots"]["properties"]["state"]["items"]["enum"] == [*schemas(2)["/robots"]["properties"][
        "state"]["items"]["enum"], "stranded"]


def _write_long(writer, steps):
    writer.episode(**{k: v for k, v in EPISODE.items() if k != "schema_version"})
    for t in range(steps):
        writer.robots(t, **_robots(t))


def test_killed_run_keeps_every_flushed_chunk(tmp_path):
    path = tmp_path / "killed.mcap"
    steps = 400
    writer = EpisodeWriter(path, chunk_size=4096)
    _write_long(writer, steps)
    # No close: the file is as a killed run leaves it, without its last chunk and footer.
    messages = list(read_messages(path))
    robots = [m.data for m in messages[1:]]
    assert messages[0].data == EPISODE
    assert robots == [_robots_message(t) for t in range(len(robots))]
    per_message = len(json.dumps(_robots_message(0), separators=(",", ":")))
    assert len(robots) >= steps - 4096 // per_message - 1
    assert len(robots) < steps
    record = load_episode(path)
    assert record.complete is False and record.summary is None and len(record.robots) == len(robots)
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


def test_a_recording_past_its_bound_is_removed(tmp_path):
    path = tmp_path / "episode.mcap"
    with pytest.raises(RecordingTooLarge) as raised:
        with EpisodeWriter(path, chunk_size=1024, max_bytes=20_000) as writer:
            _write_long(writer, 10_000)
    assert isinstance(raised.value, ConfigError)
    (message,) = str(raised.value).splitlines()
    step = int(message.split(" at step ")[1].split()[0])
    assert message == (f"{path}: the recording passed its bound of 20,000 bytes at step {step} and was removed; "
                       f"raise the bound with eval.max_record_mb")
    # Chunks of 1 KiB of JSON compress to a few hundred bytes: the bound is passed within a chunk of it.
    assert 200 < step < 10_000
    assert not path.exists()


def test_the_bound_holds_for_the_summary_written_at_close(tmp_path):
    unbounded = tmp_path / "unbounded.mcap"
    writer = EpisodeWriter(unbounded, chunk_size=1024)
    _write_long(writer, 300)
    writer.summary(300, {"cost": 1.0})
    before_close = unbounded.stat().st_size
    writer.close()
    size = unbounded.stat().st_size
    assert before_close < size

    for max_bytes, kept in ((size, True), (size - 1, False)):
        path = tmp_path / f"bounded_{max_bytes}.mcap"
        writer = EpisodeWriter(path, chunk_size=1024, max_bytes=max_bytes)
        _write_long(writer, 300)
        writer.summary(300, {"cost": 1.0})
        if kept:
            writer.close()
            assert path.read_bytes() == unbounded.read_bytes()
        else:
            with pytest.raises(RecordingTooLarge, match=f"bound of {max_bytes:,} bytes at step 300 "):
                writer.close()
            assert not path.exists()
        writer.close()
