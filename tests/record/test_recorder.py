"""The recorder drains the event log into the same MCAP content as before, and its parts agree with mcap and json.

The digests pin what heural.record.reader reads back from short recorded episodes: every
message's topic, log time and decoded data, as sorted-key JSON. They were computed with the
recorder that took one call per event (main before the event log), so the content is the
same to the bit; the files were also byte for byte the same, which is not pinned here, as
the compressed bytes depend on the zstd library.
"""

import hashlib
import io
import json
import sys

import numpy as np
import pytest
from hydra import compose, initialize_config_dir
from mcap.writer import CompressionType, Writer

import heural.config
from heural.build import build
from heural.policies import make_policy
from heural.policies.episode import run_episode
from heural.record import EpisodeWriter, Recorder, read_messages
from heural.record.mcap_file import McapFile
from heural.record.messages import MessageTexts
from heural.sim.world.datasets import generate
from heural.sim.episode.events import ASSIGNED, DECISION, PLAN, UNLOGGED, EventLog, joined
from heural.sim.episode.fleet import TO_DEST, TO_ORIGIN
from heural.sim.rules.reward import StepCost
from heural.sim.episode.warehouse import Decision, Warehouse

HEADER = dict(config={}, seed=0, policy="fifo", layout="open64", width=64, height=64, obstacles=[], docks=[],
              stations=None)


def recorded_digest(path, *overrides: str) -> tuple[int, str]:
    """(messages, sha256 of their decoded content) of fifo's episode with `overrides`, recorded to `path`."""
    with initialize_config_dir(config_dir=str(heural.config.CONF_DIR), version_base=None):
        cfg = compose(config_name="config", overrides=["policy=fifo", *overrides])
    built = build(cfg)
    setup = built.setup
    dataset = generate(built.config.dataset, setup.n_tasks, setup.layout, setup.fleet, setup.params.charging,
                       built.config.seed)
    policy = make_policy(built.config.policy, built.setup, built.config.dataset)
    policy.reset(built.config.seed)
    with EpisodeWriter(path) as writer:
        writer.episode(**HEADER)
        run_episode(setup, policy, dataset, Recorder(writer))
    digest, count = hashlib.sha256(), 0
    for m in read_messages(path):
        digest.update(json.dumps([m.topic, m.log_time, m.data], sort_keys=True).encode())
        count += 1
    return count, digest.hexdigest()


# Schema version 3 and the summary's dock_use changed these digests and no count: read as version 2 and without
# the summary's strandings and stranded_steps (0 in all three) and dock_use, the messages give the version-2
# digests to the bit (352f5326..., b759cb44..., b834cce2...).
@pytest.mark.parametrize("overrides, expected", [
    (("tasks=60", "charging=true"), (1533, "5658efbdb6ae55a74599fa749901d9b2623975cce073a8a2208076ae45f6e38b")),
    (("tasks=60", "charging=false"), (1512, "0ec56ce132f3d32a1f6b3f7ec0ba86f87ab32e196a0916f3b1616f84b7061082")),
    (("tasks=60", "charging=true", "planner=pibt"),
     (1423, "6f5cdbc1769d7d53551bcb849f0d45fb0c4e722e95485ee40712cb9c4eeee8f3")),
])
def test_a_recorded_episode_reads_back_as_the_recorder_of_one_call_per_event_wrote_it(tmp_path, overrides, expected):
    assert recorded_digest(tmp_path / "episode.mcap", *overrides) == expected


# ----------------------------------------------------------------- the event log
def decision(t, la, task, robot, probs=None):
    return Decision(t, tuple(la), 0, task, robot, StepCost(1.0, 2.5, 0.0, 2.875)), probs


class Leg:
    def __init__(self, robot, t0, cells):
        self.robot, self.t0, self.cells = robot, t0, np.asarray(cells)


def test_the_log_grows_by_doubling_and_drains_every_row_in_order():
    log = EventLog(rows=2, ints=3)
    for k in range(5):
        log.task(k, 10 + k, ASSIGNED, k % 3)
    log.plan(Leg(1, 7, [4, 5, 6, 6]), TO_ORIGIN)
    log.decision(*decision(8, [10, 11], 11, 2, probs=[0.25, 0.75]))
    log.decision(*decision(9, [12], 12, 0))
    assert (len(log.rows), len(log.ints)) == (8, 12)
    events = log.drain()
    assert events.rows["t"].tolist() == [0, 1, 2, 3, 4, 7, 8, 9]
    assert events.rows["kind"].tolist() == [ASSIGNED] * 5 + [PLAN, DECISION, DECISION]
    plan, with_probs, without = events.rows[5:]
    assert events.ints[plan["lo"]:plan["hi"]].tolist() == [4, 5, 6, 6] and plan["state"] == TO_ORIGIN
    assert events.ints[with_probs["lo"]:with_probs["hi"]].tolist() == [10, 11]
    assert events.floats[with_probs["plo"]:with_probs["phi"]].tolist() == [0.25, 0.75]
    assert without["phi"] < without["plo"] and events.ints[without["lo"]:without["hi"]].tolist() == [12]
    assert (with_probs["trto"], with_probs["ttgt"], with_probs["cost"]) == (1.0, 2.5, 2.875)
    assert len(log.drain().rows) == 0


def test_blocks_drained_one_after_the_other_join_with_their_offsets_moved():
    log, blocks = EventLog(), []
    log.plan(Leg(0, 1, [1, 2]), TO_ORIGIN)
    log.decision(*decision(1, [5, 6, 7], 6, 0, probs=[0.5, 0.5, 0.0]))
    blocks.append(log.drain().packed())
    log.task(2, 5, ASSIGNED, 1)
    blocks.append(log.drain().packed())
    log.plan(Leg(1, 3, [9, 8, 7]), TO_DEST)
    log.decision(*decision(3, [8], 8, 1, probs=[1.0]))
    blocks.append(log.drain().packed())
    events = joined(*map(list, zip(*blocks)))
    spans = [events.ints[r["lo"]:r["hi"]].tolist() for r in events.rows if r["kind"] in (PLAN, DECISION)]
    assert spans == [[1, 2], [5, 6, 7], [9, 8, 7], [8]]
    probs = [events.floats[r["plo"]:r["phi"]].tolist() for r in events.rows if r["kind"] == DECISION]
    assert probs == [[0.5, 0.5, 0.0], [1.0]]


# ----------------------------------------------------------------- the texts and the file
def test_the_texts_are_what_json_writes_for_the_same_messages():
    xy = np.array([[0, 0], [3, 1], [12, 7]])
    texts = MessageTexts(xy)
    log = EventLog()
    log.task(4, 2, ASSIGNED, 1)
    log.plan(Leg(1, 4, [0, 1, 1, 2]), TO_ORIGIN)
    log.decision(*decision(4, [2, 3], 2, 1, probs=[0.1, 0.9]))
    log.decision(Decision(4, (3,), 0, 3, 0, StepCost(float("inf"), 0.0, 25.0, 1e-7)), None)
    events = log.drain()
    rows = events.rows
    origin, dest = np.array([0, 0, 2, 1]), np.array([0, 0, 1, 2])
    dumps = json.JSONEncoder(separators=(",", ":")).encode
    assert texts.tasks_events(rows[:1], origin, dest) == [dumps(
        {"t": 4, "task": 2, "event": "assigned", "robot": 1, "origin": [12, 7], "dest": [3, 1]}).encode()]
    assert texts.plans(rows[1:2], events.ints) == [dumps(
        {"t": 4, "robot": 1, "leg": "to_origin", "path": [[0, 0], [3, 1], [3, 1], [12, 7]]}).encode()]
    assert texts.decisions(rows[2:], events.ints, events.floats) == [dumps(m).encode() for m in (
        {"t": 4, "la": [2, 3], "action": 0, "task": 2, "robot": 1, "trto": 1.0, "ttgt": 2.5, "penalty": 0.0,
         "cost": 2.875, "probs": [0.1, 0.9]},
        {"t": 4, "la": [3], "action": 0, "task": 3, "robot": 0, "trto": float("inf"), "ttgt": 0.0, "penalty": 25.0,
         "cost": 1e-7, "probs": None})]
    socs = np.array([[100.0, 61.23449], [0.0004, 99.9996]])
    robots = texts.robots(np.array([5, 6]), np.array([[0, 2], [1, 1]]), socs, np.array([[0, 1], [2, 4]]),
                          np.array([[-1, 3], [7, -1]]), np.array([1, 1]))
    assert robots == [dumps(m).encode() for m in (
        {"t": 5, "x": [0, 12], "y": [0, 7], "soc": [100.0, 61.234], "state": ["idle", "to_origin"],
         "task": [None, 3]},
        {"t": 6, "x": [3, 3], "y": [1, 1], "soc": [0.0, 100.0], "state": ["to_dest", "charging"], "task": [7, None]})]
    # No robot has a task yet (the first message of an episode whose first task comes later): every
    # entry is null, and the nulls after the first still come after a comma.
    idle = MessageTexts(xy).robots(np.array([0]), np.array([[0, 1, 2]]), np.full((1, 3), 100.0),
                                   np.zeros((1, 3), int), np.full((1, 3), -1), np.array([1]))
    assert idle == [dumps({"t": 0, "x": [0, 3, 12], "y": [0, 1, 7], "soc": [100.0] * 3, "state": ["idle"] * 3,
                           "task": [None] * 3}).encode()]


def test_the_file_is_byte_for_byte_what_mcaps_writer_writes():
    rng = np.random.default_rng(3)
    messages = [(int(c), int(t) * 10**9, bytes(rng.integers(32, 127, int(n), dtype=np.uint8)))
                for c, t, n in zip(rng.integers(1, 4, 300), np.sort(rng.integers(0, 50, 300)), rng.integers(1, 400, 300))]
    cuts = {40, 41, 200, 299}
    theirs, ours = io.BytesIO(), io.BytesIO()
    writer = Writer(theirs, chunk_size=sys.maxsize, compression=CompressionType.ZSTD, enable_data_crcs=True)
    writer.start(profile="", library="heural")
    mine = McapFile(ours, profile="", library="heural")
    for k in range(1, 4):
        assert writer.register_schema(name=f"s{k}", encoding="jsonschema", data=b"{}") == mine.schema(
            f"s{k}", "jsonschema", b"{}") == k
        assert writer.register_channel(topic=f"/c{k}", message_encoding="json", schema_id=k) == mine.channel(
            f"/c{k}", "json", k) == k
    start = 0
    for k, (channel, time, data) in enumerate(messages):
        writer.add_message(channel, log_time=time, data=data, publish_time=time)
        if k in cuts:
            writer.flush()
            batch = messages[start:k + 1]
            mine.add(np.array([m[0] for m in batch]), np.array([m[1] for m in batch]), [m[2] for m in batch])
            mine.cut()
            start = k + 1
    writer.finish()
    mine.finish()
    assert ours.getvalue() == theirs.getvalue()


def test_messages_added_at_once_are_cut_into_the_chunks_of_one_at_a_time(tmp_path):
    texts = [b'{"t":%d,"cost":%s}' % (t, b"1" * (t * 37 % 300)) for t in range(400)]
    paths = tmp_path / "one.mcap", tmp_path / "many.mcap"
    with EpisodeWriter(paths[0], chunk_size=2048) as one, EpisodeWriter(paths[1], chunk_size=2048) as many:
        for t, text in enumerate(texts):
            one._add("/summary", t, text)
        many.add_many(np.full(len(texts), 5), np.arange(len(texts)), texts)
    assert paths[0].read_bytes() == paths[1].read_bytes()


def test_an_unwatched_episode_and_a_fork_log_nothing(tmp_path):
    with initialize_config_dir(config_dir=str(heural.config.CONF_DIR), version_base=None):
        cfg = compose(config_name="config", overrides=["policy=fifo", "tasks=20"])
    setup = build(cfg).setup
    dataset = generate(build(cfg).config.dataset, 20, setup.layout, setup.fleet, True, 0)
    wh = Warehouse(setup)
    wh.reset(dataset)
    assert wh.log is wh.traffic.log is UNLOGGED
    with EpisodeWriter(tmp_path / "e.mcap") as writer:
        wh.reset(dataset, Recorder(writer))
        assert isinstance(wh.log, EventLog) and wh.traffic.log is wh.log
        assert wh.next_decision()
        fork = wh.fork()
        assert fork.log is fork.traffic.log is UNLOGGED
