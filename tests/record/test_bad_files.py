"""Files that are valid MCAP but not a valid recording: each is one ConfigError naming the file and the fault.

Each case takes the tiny episode of data/ (schema version 2, or 1 where it says so), changes
one thing, and writes it with the plain mcap Writer, so the reader sees exactly that fault.
"""

import json
from pathlib import Path

import pytest
from mcap.writer import Writer

from heural.errors import ConfigError
from heural.record import load_episode, read_messages

DATA = Path(__file__).parent / "data"


def messages(version: int = 2) -> list[tuple[str, int, dict]]:
    """The tiny episode's messages: (topic, step, data)."""
    return [(m.topic, m.log_time // 10**9, m.data) for m in read_messages(DATA / f"tiny_v{version}.mcap")]


def write(path: Path, items, encoding: str = "json") -> None:
    """An MCAP file of `items`, (topic, step, data): data a dict (written as JSON) or raw bytes."""
    with open(path, "wb") as file:
        writer = Writer(file)
        writer.start()
        schema = writer.register_schema("any", "jsonschema", b"{}")
        channels = {}
        for topic, t, data in items:
            if topic not in channels:
                channels[topic] = writer.register_channel(topic, encoding, schema)
            raw = data if isinstance(data, bytes) else json.dumps(data).encode()
            writer.add_message(channels[topic], log_time=t * 10**9, data=raw, publish_time=t * 10**9)
        writer.finish()


def edit(items, topic: str, k: int, change) -> list:
    """The items with change(data) applied to the k-th message on `topic` (a copy)."""
    out, seen = [], 0
    for item_topic, t, data in items:
        data = json.loads(json.dumps(data))
        if item_topic == topic:
            if seen == k:
                data = change(data)
            seen += 1
        out.append((item_topic, t, data))
    return out


def setting(key, value):
    def change(data):
        data[key] = value
        return data
    return change


def removing(key):
    def change(data):
        del data[key]
        return data
    return change


def at(key, index, value):
    def change(data):
        data[key][index] = value
        return data
    return change


def v1_ids(ids):
    def change(data):
        for robot, j in zip(data["robots"], ids):
            robot["id"] = j
        return data
    return change


CASES = {
    "newer version": (edit(messages(), "/episode", 0, setting("schema_version", 4)),
                      "/episode says schema_version 4; this reader reads versions 1, 2, 3"),
    "no version": (edit(messages(), "/episode", 0, removing("schema_version")),
                   "/episode says schema_version null; this reader reads versions 1, 2, 3"),
    "episode not first": ([m for m in messages() if m[0] == "/robots"][:1] + messages(),
                          "the first message is on /robots, not /episode"),
    "second episode": (messages()[:3] + messages()[:1] + messages()[3:], "a second /episode message, at step 0"),
    "second summary": (messages() + messages()[-1:], "a second /summary message, at step 39"),
    "missing field": (edit(messages(), "/episode", 0, removing("width")), '/episode message at step 0: has no field "width"'),
    "string for an int": (edit(messages(), "/robots", 5, at("x", 1, "7")),
                          '/robots message at step 5: x[1] is "7", not integer'),
    "bool for an int": (edit(messages(), "/robots", 5, at("y", 0, True)),
                        "/robots message at step 5: y[0] is true, not integer"),
    "unknown state": (edit(messages(), "/robots", 0, at("state", 2, "flying")),
                      '/robots message at step 0: state[2] is "flying", not one of '
                      "idle|to_origin|to_dest|to_dock|charging|aside"),
    "list for a number": (edit(messages(), "/robots", 3, setting("soc", 50.0)),
                          "/robots message at step 3: soc is 50.0, not array"),
    "version-1 robots in a version-2 file": (edit(messages(), "/robots", 0, lambda d: messages(1)[1][2]),
                                             '/robots message at step 0: has no field "x"'),
    "short column": (edit(messages(), "/robots", 7, at("task", slice(1, None), [])),
                     "/robots message at step 7: task holds 1 robots, not the 3 of step 0"),
    "no robots": (edit(messages(), "/robots", 0, lambda d: {**d, **{c: [] for c in ("x", "y", "soc", "state", "task")}}),
                  "/robots message at step 0: holds no robots"),
    "integer past 64 bits": (edit(messages(), "/robots", 2, at("x", 0, 2**70)),
                             "a /robots message holds a number too large for 64 bits"),
    "short cell": (edit(messages(), "/tasks", 4, setting("origin", [1])), "/tasks message at step 0: origin holds 1 item, not 2"),
    "cell of strings": (edit(messages(), "/plans", 0, at("path", 1, ["a", 0])),
                        '/plans message at step 0: path[1][0] is "a", not integer'),
    "array for an object": (edit(messages(), "/decisions", 0, lambda d: [d]), "/decisions message at step 0: is [{"),
    "text in the summary": (edit(messages(), "/summary", 0, setting("delivered", "5")),
                            '/summary message at step 39: delivered is "5", not number or null'),
    "not JSON": (edit(messages(), "/tasks", 0, lambda d: b'{"t": 0,'), "a /tasks message at step 0 is not JSON ("),
    "empty floor": (edit(messages(), "/episode", 0, setting("width", 0)), "/episode gives a floor of 0 x 5 cells"),
    "dock off the floor": (edit(messages(), "/episode", 0, setting("docks", [[8, 4]])),
                           "/episode docks: (8, 4) is outside the 8 x 5 floor"),
    "station off the floor": (edit(messages(), "/episode", 0, setting("stations", {"origins": [[0, -1]], "destinations": []})),
                              "/episode origins: (0, -1) is outside the 8 x 5 floor"),
    "foreign topic": (messages() + [("/camera", 3, {"image": []})],
                      "not a heural recording: it has a channel '/camera' of 'json' messages (ours: /episode, /robots, "
                      "/tasks, /plans, /decisions, /summary, json)"),
    "version 1, duplicate ids": (edit(messages(1), "/robots", 4, v1_ids([0, 2, 2])),
                                 "/robots message at step 4: robot ids [0, 2, 2] are not 0..2"),
    "version 1, wrong type": (edit(messages(1), "/robots", 4, lambda d: {**d, "robots": [{**d["robots"][0], "soc": None}]}),
                              "/robots message at step 4: robots[0].soc is null, not number"),
}


@pytest.mark.parametrize("case", list(CASES))
def test_a_bad_recording_is_one_config_error(tmp_path, case):
    items, message = CASES[case]
    path = tmp_path / "episode.mcap"
    write(path, items)
    with pytest.raises(ConfigError) as raised:
        load_episode(path)
    (line,) = str(raised.value).splitlines()
    assert line.startswith(f"{path}: {message}")


def test_the_unchanged_messages_read_as_the_fixture(tmp_path):
    path = tmp_path / "episode.mcap"
    write(path, messages())
    assert load_episode(path) == load_episode(DATA / "tiny_v2.mcap")


def test_messages_of_another_encoding_are_refused(tmp_path):
    path = tmp_path / "episode.mcap"
    write(path, messages(), encoding="cdr")
    with pytest.raises(ConfigError, match="not a heural recording: it has a channel '/episode' of 'cdr' messages"):
        list(read_messages(path))


@pytest.mark.parametrize("kind, reason", [("missing", "No such file or directory"), ("directory", "Is a directory")])
def test_a_path_that_cannot_be_read(tmp_path, kind, reason):
    path = tmp_path / "episode.mcap"
    if kind == "directory":
        path.mkdir()
    with pytest.raises(ConfigError) as raised:
        load_episode(path)
    assert str(raised.value) == f"{path}: cannot be read ({reason})"
