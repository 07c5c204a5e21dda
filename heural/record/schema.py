"""The topics of an episode's MCAP file and their JSON schemas (docs/model.md, The MCAP record schema).

The schemas travel inside every file (schema encoding `jsonschema`), so a recording explains
itself to any MCAP tool, and the reader holds every message to the schema of its file's
version. `SCHEMA_VERSION` goes up whenever a field changes meaning; `schemas(version)` keeps
every older version, so that old files stay readable:

- version 1: `/robots` is `{"t", "robots": [{"id", "x", "y", "soc", "state", "task"}, ...]}`;
- version 2: `/robots` is columns, index = robot id:
  `{"t", "x": [...], "y": [...], "soc": [...], "state": [...], "task": [...]}`, all of one length;
- version 3: as version 2, and a robot's `state` may be `stranded` (it ran flat where it stands,
  until its rescue: docs/model.md, The battery and the docks).
"""

from heural.sim.episode.fleet import STATE_NAMES

SCHEMA_VERSION = 3
VERSIONS = (1, 2, 3)

EPISODE = "/episode"
ROBOTS = "/robots"
TASKS = "/tasks"
PLANS = "/plans"
DECISIONS = "/decisions"
SUMMARY = "/summary"
TOPICS = (EPISODE, ROBOTS, TASKS, PLANS, DECISIONS, SUMMARY)

# The simulator's RobotState names, in code order: /robots' `state` column holds the codes'
# names, and RobotFrames.state the codes.
ROBOT_STATES = STATE_NAMES
TASK_EVENTS = ("arrived", "la_enter", "assigned", "picked", "delivered")
LEGS = ("to_origin", "to_dest", "to_dock", "aside")

_INT = {"type": "integer"}
_NUMBER = {"type": "number"}
# The states a file of each version may name: `stranded` came with version 3.
_STATES = {1: {"enum": list(ROBOT_STATES[:-1])}, 2: {"enum": list(ROBOT_STATES[:-1])}, 3: {"enum": list(ROBOT_STATES)}}
_ID_OR_NULL = {"type": ["integer", "null"]}
_CELL = {"type": "array", "items": _INT, "minItems": 2, "maxItems": 2}
_CELLS = {"type": "array", "items": _CELL}


def _object(**properties) -> dict:
    """A JSON object schema whose listed properties are all required."""
    return {
        "type": "object",
        "properties": properties,
        "required": list(properties),
    }


def _array(items: dict) -> dict:
    return {"type": "array", "items": items}


def _columns(version: int) -> dict:
    return {
        **_object(
            t=_INT,
            x=_array(_INT),
            y=_array(_INT),
            soc=_array(_NUMBER),
            state=_array(_STATES[version]),
            task=_array(_ID_OR_NULL),
        ),
        "description": "Every robot at step t, one column per field, index = robot id; all columns "
        "have the fleet's length. soc in %, task null when the robot has none.",
    }


_ROBOTS = {
    1: _object(
        t=_INT,
        robots=_array(_object(id=_INT, x=_INT, y=_INT, soc=_NUMBER, state=_STATES[1], task=_ID_OR_NULL)),
    ),
    2: _columns(2),
    3: _columns(3),
}


def schemas(version: int) -> dict[str, dict]:
    """The JSON schema of every topic in a file of schema `version` (one of VERSIONS)."""
    return {
        EPISODE: _object(
            schema_version={"const": version},
            config={"type": "object"},
            seed=_INT,
            policy={"type": "string"},
            layout={"type": "string"},
            width=_INT,
            height=_INT,
            obstacles=_CELLS,
            docks=_CELLS,
            stations={
                "oneOf": [
                    {"type": "null"},
                    _object(origins=_CELLS, destinations=_CELLS),
                ]
            },
        ),
        ROBOTS: _ROBOTS[version],
        TASKS: _object(
            t=_INT,
            task=_INT,
            event={"enum": list(TASK_EVENTS)},
            robot=_ID_OR_NULL,
            origin=_CELL,
            dest=_CELL,
        ),
        PLANS: _object(t=_INT, robot=_INT, leg={"enum": list(LEGS)}, path=_CELLS),
        DECISIONS: _object(
            t=_INT,
            la=_array(_INT),
            action=_INT,
            task=_INT,
            robot=_INT,
            trto=_NUMBER,
            ttgt=_NUMBER,
            penalty=_NUMBER,
            cost=_NUMBER,
            probs={"type": ["array", "null"], "items": _NUMBER},
        ),
        SUMMARY: {
            "type": "object",
            "properties": {"t": _INT},
            "required": ["t"],
            "additionalProperties": {"type": ["number", "null"]},
        },
    }


SCHEMAS = schemas(SCHEMA_VERSION)
