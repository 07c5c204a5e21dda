"""The record checker agrees with the jsonschema library on every topic's schema of every version.

heural.record.check is a hand-written subset of JSON Schema, kept because it is fast enough to
hold every message of a large episode to its schema. Here it is held to jsonschema (2020-12,
the dialect of a schema that names none) on real messages, recorded in the test (A* and PIBT,
charging on and off, on a floor with stations and one without) or read from the version-1 and
version-2 files of data/, and on seeded mutations of them: a key dropped or added, a value of
another type, a number far out of range or with a fraction, an unknown enum name, an array
longer, shorter or with an item of the wrong type, one to three of these at any depth. Both
must accept or both reject each message, and the place check.py names must be one where
jsonschema finds an error. The reader's exact integers are held to jsonschema with "integer"
redefined as a Python int.
"""

import copy
import re
from pathlib import Path

import numpy as np
import pytest
from hydra import compose, initialize_config_dir
from jsonschema import Draft202012Validator, validators

import heural.config
from heural.build import build
from heural.evaluate import episode_header
from heural.policies import make_policy
from heural.policies.episode import run_episode
from heural.record import EpisodeWriter, Recorder, read_messages
from heural.record.check import checker
from heural.record.schema import LEGS, ROBOT_STATES, TASK_EVENTS, VERSIONS, schemas
from heural.sim.world.datasets import generate

DATA = Path(__file__).parent / "data"
EXACT = validators.extend(
    Draft202012Validator,
    type_checker=Draft202012Validator.TYPE_CHECKER.redefine("integer", lambda _, value: type(value) is int),
)
NAMES = [*ROBOT_STATES, *TASK_EVENTS, *LEGS, "", "nope"]
POOL = [0, -1, 7, 2**63, 2.0, -0.0, 0.5, 1e308, float("nan"), True, False, None, "", "idle", "nope",
        [], [0], [0, 1], [0, 1, 2], [0.5, 1], [1.0, 2.0], [[0, 1]], [[0, "1"]], [None], ["idle"], {}, {"t": 0}]
EPISODES = [  # (layout, planner, charging): both planners, charging on and off, stations or none
    ("sorting64", "astar", True),
    ("open64", "astar", False),
    ("open64", "pibt", True),
    ("sorting64", "pibt", False),
]


def record(path: Path, layout: str, planner: str, charging: bool) -> None:
    """Record a short fifo episode of 4 robots and 12 tasks."""
    with initialize_config_dir(config_dir=str(heural.config.CONF_DIR), version_base=None):
        cfg = compose(config_name="config", overrides=[
            "policy=fifo", f"layout={layout}", f"planner={planner}", f"charging={str(charging).lower()}",
            "fleet=4", "tasks=12", "seed=3"])
    built = build(cfg)
    setup = built.setup
    policy = make_policy(built.config.policy)
    policy.reset(3)
    dataset = generate(built.config.dataset, setup.n_tasks, setup.layout, setup.fleet, setup.params.charging, 3)
    with EpisodeWriter(path) as writer:
        writer.episode(**episode_header(built, built.config.policy.name))
        run_episode(setup, policy, dataset, Recorder(writer))


@pytest.fixture(scope="module")
def messages(tmp_path_factory) -> list[tuple[int, str, object]]:
    """(schema version, topic, data) of every message of the recorded episodes and of data/'s files,
    but /robots only every 8th step: the steps between are alike."""
    folder = tmp_path_factory.mktemp("episodes")
    files = [(1, DATA / "tiny_v1.mcap"), (2, DATA / "tiny_v2.mcap")]
    for i, episode in enumerate(EPISODES):
        files.append((3, folder / f"{i}.mcap"))
        record(files[-1][1], *episode)
    return [(version, m.topic, m.data) for version, path in files for m in read_messages(path)
            if m.topic != "/robots" or m.data["t"] % 8 == 0]


def paths(value, at=()) -> list[tuple]:
    """The place of every part of `value`, itself first: keys and indices from the top."""
    out = [at]
    if isinstance(value, dict):
        for key, part in value.items():
            out += paths(part, (*at, key))
    elif isinstance(value, list):
        for i, part in enumerate(value):
            out += paths(part, (*at, i))
    return out


def part_of(value, at: tuple):
    for step in at:
        value = value[step]
    return value


def other_value(old, rng):
    """A value in place of `old`: of another type, a number out of range, an unknown name."""
    if type(old) in (int, float) and rng.random() < 0.5:
        return [old + 0.0, old + 0.5, -old - 1, old * 2**40, 2**64][rng.integers(5)]
    if type(old) is str and rng.random() < 0.5:
        return NAMES[rng.integers(len(NAMES))]
    return copy.deepcopy(POOL[rng.integers(len(POOL))])


def mutate(value, rng):
    """`value` with one seeded change at a random place in it."""
    value = copy.deepcopy(value)
    places = paths(value)
    at = places[rng.integers(len(places))]
    node = part_of(value, at)
    move = rng.integers(3)
    if isinstance(node, dict) and move == 0 and node:
        del node[list(node)[rng.integers(len(node))]]
    elif isinstance(node, dict) and move == 1:
        node[["extra", "t", "x", "robot", "probs"][rng.integers(5)]] = other_value(None, rng)
    elif isinstance(node, list) and move == 0 and node:
        del node[rng.integers(len(node))]
    elif isinstance(node, list) and move == 1:
        node.insert(rng.integers(len(node) + 1), copy.deepcopy(node[0]) if node and rng.random() < 0.5
                    else other_value(None, rng))
    elif at:
        part_of(value, at[:-1])[at[-1]] = other_value(node, rng)
    else:
        value = other_value(node, rng)
    return value


def where(problem: tuple[str, str]) -> tuple:
    """check.py's place ("robots[3].soc") as the keys and indices jsonschema names it by."""
    return tuple(int(i) if i else key for i, key in re.findall(r"\[(\d+)\]|\.?([^.\[]+)", problem[0]))


def disagreement(check, validator, topic: str, value) -> str | None:
    """None if both accept `value`, or both reject it and check.py's place is one of jsonschema's."""
    problem, errors = check(value), list(validator.iter_errors(value))
    if (problem is None) != (not errors):
        return f"{topic}: check.py says {problem}, jsonschema {[e.message for e in errors[:3]]} of {value!r:.300}"
    if problem is not None and where(problem) not in {tuple(e.absolute_path) for e in errors}:
        return f"{topic}: check.py names {problem}, jsonschema {[(list(e.absolute_path), e.message) for e in errors]}"
    return None


@pytest.mark.parametrize("version", VERSIONS)
def test_every_schema_is_valid_json_schema(version):
    for topic_schema in schemas(version).values():
        Draft202012Validator.check_schema(topic_schema)


def test_check_agrees_with_jsonschema_on_real_and_mutated_messages(messages):
    """Each message against both readings of "integer": JSON Schema's, and the reader's exact one."""
    pairs = {(version, topic): [(checker(topic_schema, exact), validator(topic_schema))
                                for exact, validator in ((False, Draft202012Validator), (True, EXACT))]
             for version in VERSIONS for topic, topic_schema in schemas(version).items()}
    by_key = {}
    for version, topic, data in messages:
        by_key.setdefault((version, topic), []).append(data)
    assert set(by_key) == set(pairs)  # every topic of every version is seen

    def compare(key, value):
        return [p for pair in pairs[key] if (p := disagreement(*pair, key[1], value))]

    problems = [p for key, values in by_key.items() for v in values for p in compare(key, v)]
    rng, rejected, accepted = np.random.default_rng(11), 0, 0
    for key, values in sorted(by_key.items()):
        for _ in range(400):
            value = values[rng.integers(len(values))]
            for _ in range(rng.integers(1, 4)):
                value = mutate(value, rng)
            problems += compare(key, value)
            if pairs[key][0][0](value) is None:
                accepted += 1
            else:
                rejected += 1
    assert problems == []
    # The mutants are neither all harmless nor all fatal, so both answers are put to the test.
    assert rejected > 2000 and accepted > 500, (rejected, accepted)


def test_a_float_without_a_fraction_is_where_the_two_readings_part(messages):
    """2.0 is an integer to JSON Schema but not to the reader: the same mutant, two answers."""
    version, _, robots = next(m for m in messages if m[1] == "/robots" and m[0] == 2)
    robots = {**robots, "x": [float(x) for x in robots["x"]]}
    schema = schemas(version)["/robots"]
    assert checker(schema)(robots) is None and Draft202012Validator(schema).is_valid(robots)
    assert checker(schema, exact_integers=True)(robots) == ("x[0]", f"is {robots['x'][0]}, not integer")
    assert not EXACT(schema).is_valid(robots)
