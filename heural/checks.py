"""Range checks of config values: each bad value is one ConfigError line naming the key and the allowed range.

The dataclasses of the config schema (heural.schema) call these beside their fields
(`__post_init__`); OmegaConf checks the types first, and a value of the wrong type is
reported by the same check (heural.compose.schema_error), so a key has one message.
`same_config` is the check of a resume: a stopped run continues only under the config it began with.
"""

import math

from heural.errors import ConfigError


def integer(value, key: str, low: int, high: float = math.inf) -> int:
    """`value` if it is an integer (not a bool) in [low, high]."""
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
        allowed = f">= {low}" if high == math.inf else f"{low}..{high}"
        raise ConfigError(f"{key}={shown(value)}: allowed an integer {allowed}")
    return value


def number(value, key: str, ok, allowed: str) -> float:
    """`value` as a float if it is a finite number for which `ok(value)` holds; `allowed` says which."""
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value) or not ok(value):
        raise ConfigError(f"{key}={shown(value)}: allowed a number {allowed}")
    return float(value)


def boolean(value, key: str) -> bool:
    if not isinstance(value, bool):
        raise ConfigError(f"{key}={shown(value)}: allowed true or false")
    return value


def one_of(value, key: str, options) -> str:
    """`value` if it is one of `options` (strings)."""
    if value not in options:
        raise ConfigError(f"{key}={shown(value)} is unknown; allowed {', '.join(options)}")
    return value


def shown(value) -> str:
    """A value as the user typed it: strings quoted, and a whole float without its `.0` (OmegaConf
    turns `lr=0` into 0.0 for a float key)."""
    if isinstance(value, float) and value.is_integer() and abs(value) < 1e16:
        return str(int(value))
    return repr(value)


def flat_keys(cfg: dict, prefix: str = "") -> dict:
    """A config's values by their dotted keys (trainer.teacher.horizon)."""
    out = {}
    for key, value in cfg.items():
        if isinstance(value, dict):
            out.update(flat_keys(value, f"{prefix}{key}."))
        else:
            out[f"{prefix}{key}"] = value
    return out


def same_config(saved: dict, current: dict, may_change: tuple[str, ...], made: str) -> None:
    """Refuse to continue what was made under the composed config `saved` under `current`, when they differ in a
    key that starts with none of `may_change` (besides `resume` itself): one line, `made` ("resume=true: PATH was
    trained with") and the first keys that differ, with both values."""
    a, b = flat_keys(saved), flat_keys(current)
    kept = ("resume", *may_change)
    differ = sorted(k for k in a.keys() | b.keys() if a.get(k) != b.get(k) and not k.startswith(kept))
    if differ:
        shown_keys = ", ".join(f"{k}: {a.get(k)!r} then, {b.get(k)!r} now" for k in differ[:4])
        allowed = f"only {', '.join(may_change)}* may change" if may_change else "nothing but resume may change"
        raise ConfigError(f"{made} another config ({shown_keys}{', ...' if len(differ) > 4 else ''}); {allowed}")
