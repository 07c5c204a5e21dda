"""Time the record checker against the jsonschema library on a /robots message of 400 robots.

Run from the repository's root: `.venv/bin/python tests/record/time_check.py` (jsonschema comes
with the test extra). It prints microseconds per message, the best of 5 rounds, for check.py as
the reader uses it (exact integers) and as JSON Schema reads integers, and for jsonschema's
2020-12 validator. Not collected by pytest: a timing is not a test.
"""

import timeit

import numpy as np
from jsonschema import Draft202012Validator

from heural.record.check import checker
from heural.record.schema import ROBOT_STATES, SCHEMA_VERSION, schemas

ROBOTS = 400


def message(n: int) -> dict:
    """A /robots message of `n` robots as the writer writes it: cells, SOC to 3 places, states, tasks."""
    rng = np.random.default_rng(0)
    task = rng.integers(-1, 1000, n)
    return {
        "t": 1234,
        "x": rng.integers(0, 161, n).tolist(),
        "y": rng.integers(0, 63, n).tolist(),
        "soc": np.round(rng.uniform(0, 100, n), 3).tolist(),
        "state": [ROBOT_STATES[i] for i in rng.integers(0, len(ROBOT_STATES), n)],
        "task": [None if i < 0 else int(i) for i in task],
    }


def per_message_us(check, value, rounds: int = 5) -> float:
    """Microseconds per call of `check(value)`, the best of `rounds`."""
    calls = max(1, int(0.2 / min(timeit.repeat(lambda: check(value), number=1, repeat=3))))
    return min(timeit.repeat(lambda: check(value), number=calls, repeat=rounds)) / calls * 1e6


def main() -> None:
    schema = schemas(SCHEMA_VERSION)["/robots"]
    value = message(ROBOTS)
    timed = {
        "check.py, exact integers (the reader)": checker(schema, exact_integers=True),
        "check.py, JSON Schema's integers": checker(schema),
        "jsonschema Draft202012Validator.is_valid": Draft202012Validator(schema).is_valid,
    }
    for name, check in timed.items():
        assert check(value) in (None, True), name
        print(f"{name:45s} {per_message_us(check, value):10.1f} us per {ROBOTS}-robot message")


if __name__ == "__main__":
    main()
