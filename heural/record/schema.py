"""The topics of an episode's MCAP file and their JSON schemas (SPEC section 7).

The schemas travel inside every file (schema encoding `jsonschema`), so a recording explains
itself to any MCAP tool; `SCHEMA_VERSION` goes up whenever a field changes meaning.
"""

SCHEMA_VERSION = 1

EPISODE = "/episode"
ROBOTS = "/robots"
TASKS = "/tasks"
PLANS = "/plans"
DECISIONS = "/decisions"
SUMMARY = "/summary"
TOPICS = (EPISODE, ROBOTS, TASKS, PLANS, DECISIONS, SUMMARY)

ROBOT_STATES = ("idle", "to_origin", "to_dest", "to_dock", "charging", "aside")
TASK_EVENTS = ("arrived", "la_enter", "assigned", "picked", "delivered")
LEGS = ("to_origin", "to_dest", "to_dock", "aside")

_INT = {"type": "integer"}
_NUMBER = {"type": "number"}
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


SCHEMAS = {
    EPISODE: _object(
        schema_version={"const": SCHEMA_VERSION},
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
    ROBOTS: _object(
        t=_INT,
        robots={
            "type": "array",
            "items": _object(
                id=_INT,
                x=_INT,
                y=_INT,
                soc=_NUMBER,
                state={"enum": list(ROBOT_STATES)},
                task=_ID_OR_NULL,
            ),
        },
    ),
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
        la={"type": "array", "items": _INT},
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
