"""The schema checker: each keyword of the subset, the first problem named by where it is, and the
whole-array shortcut agreeing with the item-by-item check."""

import numpy as np
import pytest

from heural.record.check import checker
from heural.record.schema import VERSIONS, schemas

CELLS = {"type": "array", "items": {"type": "array", "items": {"type": "integer"}, "minItems": 2, "maxItems": 2}}


@pytest.mark.parametrize("schema, value, problem", [
    ({"type": "integer"}, 3, None),
    ({"type": "integer"}, True, ("", "is true, not integer")),
    ({"type": "integer"}, 3.0, None),
    ({"type": "integer"}, 3.5, ("", "is 3.5, not integer")),
    ({"type": "number"}, 3, None),
    ({"type": "number"}, False, ("", "is false, not number")),
    ({"type": ["integer", "null"]}, None, None),
    ({"type": ["integer", "null"]}, "1", ("", 'is "1", not integer or null')),
    ({"const": 2}, 2, None),
    ({"const": 2}, 2.0, None),
    ({"const": 2}, True, ("", "is true, not 2")),
    ({"const": 2}, "2", ("", 'is "2", not 2')),
    ({"enum": ["a", "b"]}, "b", None),
    ({"enum": ["a", "b"]}, ["a"], ("", 'is ["a"], not one of a|b')),
    ({"type": "array", "minItems": 2, "maxItems": 2}, [1], ("", "holds 1 item, not 2")),
    ({"type": "array", "minItems": 1}, [], ("", "holds 0 items, not 1..")),
    ({"type": ["array", "null"], "items": {"type": "number"}}, None, None),
    ({"type": "array", "items": {"type": "number"}}, [1, 2.5, "x"], ("[2]", 'is "x", not number')),
    ({"type": "array", "items": {"type": "integer"}}, [1, 2.0, -0.0], None),
    ({"type": "array", "items": {"type": "integer"}}, [1, 2.0, 2.5], ("[2]", "is 2.5, not integer")),
    ({"type": "array", "items": {"enum": ["a"]}}, ["a", {"b": 1}], ("[1]", 'is {"b": 1}, not one of a')),
    (CELLS, [[0, 1], [2, 3]], None),
    (CELLS, [[0, 1], [2]], ("[1]", "holds 1 item, not 2")),
    (CELLS, [[0, 1], 5], ("[1]", "is 5, not array")),
    (CELLS, [[0, 1], [2, None]], ("[1][1]", "is null, not integer")),
    ({"type": "object", "properties": {"a": {"type": "integer"}}, "required": ["a"]}, {"b": 1}, ("", 'has no field "a"')),
    ({"type": "object", "properties": {"a": CELLS}}, {"a": [[1, "2"]]}, ("a[0][1]", 'is "2", not integer')),
    ({"type": "object", "properties": {"a": {"type": "object", "properties": {"b": {"type": "string"}}}}},
     {"a": {"b": 1}}, ("a.b", "is 1, not string")),
    ({"type": "object", "additionalProperties": {"type": "null"}}, {"x": None, "y": 0}, ("y", "is 0, not null")),
    ({"type": "object", "additionalProperties": False}, {"x": None}, ("", 'has a field "x" it may not have')),
    ({"oneOf": [{"type": "null"}, {"type": "integer"}]}, 1, None),
    ({"oneOf": [{"type": "null"}, {"type": "integer"}]}, "s", ("", 'is "s", which matches not exactly one of its 2 forms')),
    ({"type": "string", "description": "ignored"}, "s", None),
])
def test_the_first_problem_is_named_by_where_it_is(schema, value, problem):
    assert checker(schema)(value) == problem


@pytest.mark.parametrize("schema, value, problem", [
    ({"type": "integer"}, 3.0, ("", "is 3.0, not integer")),
    ({"type": ["integer", "null"]}, 3.0, ("", "is 3.0, not integer or null")),
    ({"type": "number"}, 3.0, None),
    ({"type": "array", "items": {"type": "integer"}}, [1, 2.0], ("[1]", "is 2.0, not integer")),
    ({"type": "object", "properties": {"a": CELLS}}, {"a": [[1, 2.0]]}, ("a[0][1]", "is 2.0, not integer")),
    ({"oneOf": [{"type": "null"}, {"type": "integer"}]}, 1.0, ("", "is 1.0, which matches not exactly one of its 2 forms")),
    ({"const": 2}, 2.0, None),
])
def test_exact_integers_refuse_a_float_even_without_a_fraction(schema, value, problem):
    assert checker(schema, exact_integers=True)(value) == problem


def test_a_keyword_outside_the_subset_is_refused():
    with pytest.raises(ValueError, match=r"schema keywords \['minimum'\] are not supported"):
        checker({"type": "integer", "minimum": 0})
    with pytest.raises(ValueError, match="only enums of strings"):
        checker({"enum": [1, 2]})
    with pytest.raises(ValueError, match="only consts of plain values"):
        checker({"const": [1, 2]})


@pytest.mark.parametrize("version", VERSIONS)
def test_every_schema_of_every_version_compiles(version):
    assert all(callable(checker(topic_schema)) for topic_schema in schemas(version).values())


def test_the_whole_array_shortcut_agrees_with_the_items_one_by_one():
    rng = np.random.default_rng(0)
    pool = [0, 1, -7, 2.5, 2.0, True, None, "a", [1, 2], [1], [1, "2"], [1, 2.0], [], {"a": 1}]
    arrays = {"integers": {"type": "array", "items": {"type": "integer"}},
              "numbers or null": {"type": "array", "items": {"type": ["number", "null"]}},
              "names": {"type": "array", "items": {"enum": ["a", "b"]}},
              "cells": CELLS}
    for schema, exact in [(s, e) for s in arrays.values() for e in (False, True)]:
        check, item = checker(schema, exact), checker(schema["items"], exact)
        for _ in range(300):
            values = [pool[i] for i in rng.integers(len(pool), size=rng.integers(0, 4))]
            bad = [i for i, v in enumerate(values) if item(v) is not None]
            problem = check(values)
            assert (problem is None) == (not bad)
            if bad:
                assert problem[0].startswith(f"[{bad[0]}]")
