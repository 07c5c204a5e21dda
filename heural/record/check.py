"""Hold a decoded JSON message to its topic's schema (the subset of JSON Schema that schema.py uses).

`checker(schema)` turns a schema into a function that returns None for a value that
conforms and otherwise the first problem, as (where, what): `("x[3]", 'is "a", not integer')`.
The schema is compiled once into closures, and an array of plain values (the columns of
`/robots`) is checked by the set of its element types, so a message of 400 robots costs
microseconds. A keyword outside the subset is refused when compiling, so the schema a file
carries and the rule the reader applies cannot drift apart.

Each keyword means what it means to JSON Schema (2020-12, the dialect of a schema that names
none), and tests/record/test_against_jsonschema.py holds the checks to the jsonschema library's
on real and mutated messages. JSON has one kind of number, so 2.0 is the integer 2 and meets
`{"const": 2}`; `exact_integers=True` asks instead for integers written without a fraction,
as the reader does: its consumers index arrays with the ids and cells, and the writer never
writes 2.0.
"""

import json
from collections.abc import Callable
from itertools import chain

Problem = tuple[str, str]
Check = Callable[[object], Problem | None]

# JSON types as the Python types json.loads gives; exact types, so that true is no integer.
_TYPES = {
    "integer": (int,),
    "number": (int, float),
    "string": (str,),
    "boolean": (bool,),
    "null": (type(None),),
    "array": (list,),
    "object": (dict,),
}
_KEYWORDS = {"type", "const", "enum", "items", "minItems", "maxItems", "properties", "required",
             "additionalProperties", "oneOf", "description"}


def _names(type_: str | list[str]) -> list[str]:
    return [type_] if isinstance(type_, str) else type_


def _types(type_: str | list[str]) -> frozenset[type]:
    """The Python types of a schema's "type" (a name or a list of names)."""
    return frozenset(t for name in _names(type_) for t in _TYPES[name])


def _whole_floats(type_: str | list[str], exact_integers: bool) -> bool:
    """Whether a float meets this "type" only when it has no fraction: an integer, not a number."""
    names = _names(type_)
    return not exact_integers and "integer" in names and "number" not in names


def _show(value) -> str:
    """A value as JSON, cut to a length that fits in one line."""
    text = json.dumps(value)
    return text if len(text) <= 40 else f"{text[:37]}..."


def _inside(step: str, problem: Problem) -> Problem:
    """The problem of a part of a value, seen from the value: step is "[3]" or a key."""
    where, what = problem
    if not where or where.startswith("["):
        return step + where, what
    return f"{step}.{where}", what


def checker(schema: dict, exact_integers: bool = False) -> Check:
    """Compile `schema` into a check: None if a value conforms, else its first problem.
    `exact_integers`: an integer must be a Python int, not a float such as 2.0."""
    unknown = set(schema) - _KEYWORDS
    if unknown:
        raise ValueError(f"schema keywords {sorted(unknown)} are not supported")
    checks = []
    if "type" in schema:
        types, label = _types(schema["type"]), " or ".join(_names(schema["type"]))
        if _whole_floats(schema["type"], exact_integers):
            checks.append(lambda v: None if type(v) in types or (type(v) is float and v.is_integer())
                          else ("", f"is {_show(v)}, not {label}"))
        else:
            checks.append(lambda v: None if type(v) in types else ("", f"is {_show(v)}, not {label}"))
    if "const" in schema:
        checks.append(_const(schema["const"]))
    if "enum" in schema:
        checks.append(_enum(schema["enum"]))
    if "minItems" in schema or "maxItems" in schema:
        checks.append(_length(schema.get("minItems", 0), schema.get("maxItems")))
    if "items" in schema:
        checks.append(_items(schema["items"], exact_integers))
    if "properties" in schema or "required" in schema or "additionalProperties" in schema:
        checks.append(_fields(schema, exact_integers))
    if "oneOf" in schema:
        choices = [checker(choice, exact_integers) for choice in schema["oneOf"]]
        checks.append(lambda v: None if sum(c(v) is None for c in choices) == 1
                      else ("", f"is {_show(v)}, which matches not exactly one of its {len(choices)} forms"))

    def check(value):
        for part in checks:
            problem = part(value)
            if problem is not None:
                return problem
        return None

    return check


def _const(const) -> Check:
    """Equal to `const` as JSON sees it: 2.0 equals 2, true equals no number."""
    if type(const) not in (int, float, str, bool, type(None)):
        raise ValueError("only consts of plain values are supported")
    same = (int, float) if type(const) in (int, float) else (type(const),)
    return lambda v: None if type(v) in same and v == const else ("", f"is {_show(v)}, not {_show(const)}")


def _enum(values: list) -> Check:
    if not all(isinstance(v, str) for v in values):
        raise ValueError("only enums of strings are supported")
    allowed = frozenset(values)
    return lambda v: None if type(v) is str and v in allowed else ("", f"is {_show(v)}, not one of {'|'.join(values)}")


def _length(low: int, high: int | None) -> Check:
    """An array's length in [low, high] (high None: no upper bound); other values pass."""
    wanted = str(low) if low == high else f"{low}..{'' if high is None else high}"

    def check(value):
        if type(value) is list and not (low <= len(value) and (high is None or len(value) <= high)):
            return "", f"holds {len(value)} item{'' if len(value) == 1 else 's'}, not {wanted}"
        return None

    return check


def _items(schema: dict, exact_integers: bool) -> Check:
    """Each item of an array (other values pass). Arrays of plain values, or of arrays of them
    (the cells of a path), are checked at once by `_all`; scanned item by item only to name a problem."""
    item = checker(schema, exact_integers)
    conforms = _all(schema, exact_integers) or (lambda values: False)

    def check(values):
        if type(values) is not list or conforms(values):
            return None
        for i, value in enumerate(values):
            problem = item(value)
            if problem is not None:
                return _inside(f"[{i}]", problem)
        return None

    return check


def _all(schema: dict, exact_integers: bool) -> Callable[[list], bool] | None:
    """A test that every value of a list conforms to `schema`, run by sets of types, values and
    lengths rather than value by value; None where the schema is not that simple."""
    keys = set(schema)
    if keys == {"type"} and not {"array", "object"} & set(_names(schema["type"])):
        types = _types(schema["type"])
        if not _whole_floats(schema["type"], exact_integers):
            return lambda values: types.issuperset(map(type, values))

        def whole(values):
            seen = set(map(type, values))
            if types.issuperset(seen):
                return True
            return types.issuperset(seen - {float}) and all(v.is_integer() for v in values if type(v) is float)

        return whole
    if keys == {"enum"}:
        allowed = frozenset(schema["enum"])

        def in_enum(values):
            try:
                return allowed.issuperset(values)
            except TypeError:  # a value that is a list or an object
                return False

        return in_enum
    if not (schema.get("type") == "array" and "items" in schema and keys <= {"type", "items", "minItems", "maxItems"}):
        return None
    inner = _all(schema["items"], exact_integers)
    if inner is None:
        return None
    low, high = schema.get("minItems", 0), schema.get("maxItems")

    def arrays(values):
        if not {list}.issuperset(map(type, values)):
            return False
        lengths_ok = all(low <= n and (high is None or n <= high) for n in set(map(len, values)))
        return lengths_ok and inner(list(chain.from_iterable(values)))

    return arrays


def _fields(schema: dict, exact_integers: bool) -> Check:
    """The properties of an object: the required ones present, each one (and any other) conforming."""
    required = schema.get("required", [])
    properties = {key: checker(sub, exact_integers) for key, sub in schema.get("properties", {}).items()}
    extra = schema.get("additionalProperties", True)
    extra = checker(extra, exact_integers) if isinstance(extra, dict) else extra

    def check(value):
        if type(value) is not dict:
            return None
        for key in required:
            if key not in value:
                return "", f"has no field {_show(key)}"
        for key, field in value.items():
            part = properties.get(key, extra)
            if part is False:
                return "", f"has a field {_show(key)} it may not have"
            if part is not True:
                problem = part(field)
                if problem is not None:
                    return _inside(key, problem)
        return None

    return check
