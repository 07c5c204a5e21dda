"""Task-selection policies behind one interface (`Policy`), by the names the `policy` config group uses.

The rules' options are plain dataclasses (heural.policies.settings), which the config check
imports before anything heavy is loaded; so this package loads its policies, and the simulator
under them, only when one of its names is first used (`make_policy`, `Policy`, ...), as
`heural.make_env` does.
"""

import importlib

# Each name this package gives, by the module that defines it.
_EXPORTS = {"POLICIES": "registry", "RULES": "registry", "make_policy": "registry", "Choice": "base", "Policy": "base"}


def __getattr__(name: str):
    if name not in _EXPORTS:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(importlib.import_module(f"{__name__}.{_EXPORTS[name]}"), name)


__all__ = sorted(_EXPORTS)
