"""Forking, saving and restoring an episode: one mechanism over what each part declares it holds.

An episode is a tree of parts (the warehouse, its fleet, ledger, look-ahead, schedule,
metrics, motion, queues). Each part's class says, in class attributes, which of its
attributes are episode state and of what kind:

- `ARRAYS`: numpy arrays the part writes into: a fork copies them, a save keeps them as lists;
- `FROZEN`: numpy arrays a fork shares and a save keeps: the part never writes into them (it may
  replace them), or its `rebuild` replaces them by copies before anything does;
- `ROWS`: for some of its `ARRAYS`, 2-D blocks of one dtype, the names of their rows: each row is
  a field, an attribute viewing the block (`fleet.cell` is row `CELL` of `fleet.ints`). A compiled
  call takes the block, one argument for many fields (numba unboxes each argument of a call);
  the part sets the views (`set_rows`), and a fork or a restore sets them anew on its blocks;
- `NUMBERS`: ints and floats;
- `PARTS`: other parts, forked, saved and restored by these same rules. A part that several
  parts hold (the fleet, which the warehouse and its motion both hold) is forked once, and a
  fork's holders share the one copy, as the original's do; it is saved where it comes first;
- `HELD`: objects with their own `fork`, `state_dict` and `load_state_dict` (the step-wise
  solver, from heural.planning).

Every other attribute is the run's, read-only, and a fork shares it. What a part derives from
its state (the reservation table from the legs, the schedule's heap, a cell's owner) is
rebuilt by its `rebuild` hook after a fork or a restore, so it is never saved nor copied.
A fork and a save are thus a copy of arrays, and a new field is one name in one tuple.
"""

import numpy as np

from heural.errors import ConfigError


class Part:
    """An episode part: what it declares (module docstring) is all a fork, a save or a restore touches."""

    ARRAYS: tuple[str, ...] = ()
    ROWS: dict[str, tuple[str, ...]] = {}
    FROZEN: tuple[str, ...] = ()
    NUMBERS: tuple[str, ...] = ()
    PARTS: tuple[str, ...] = ()
    HELD: tuple[str, ...] = ()

    def rebuild(self) -> None:
        """Derive, from the state just forked or restored, what the part derives from it (nothing here)."""


def set_rows(part: Part) -> None:
    """Each row of `part`'s blocks is the attribute it names (`ROWS`), a view of the block."""
    for block, names in part.ROWS.items():
        for row, name in zip(getattr(part, block), names):
            setattr(part, name, row)


def fork(part: Part, forked: dict | None = None) -> Part:
    """An independent copy of `part` and the parts under it; `forked` maps each original met so far to its copy."""
    forked = {} if forked is None else forked
    new = object.__new__(type(part))
    state = new.__dict__
    state.update(part.__dict__)
    for name in part.ARRAYS:
        state[name] = state[name].copy()
    for name in part.PARTS:
        child = state[name]
        copy = forked.get(id(child))
        state[name] = fork(child, forked) if copy is None else copy
    for name in part.HELD:
        state[name] = state[name].fork()
    forked[id(part)] = new
    set_rows(new)
    new.rebuild()
    return new


def state_dict(part: Part, saved: set | None = None) -> dict:
    """`part` and the parts under it as plain lists and numbers (for torch.save(weights_only=True))."""
    saved = set() if saved is None else saved
    saved.add(id(part))
    state = {name: getattr(part, name).tolist() for name in (*part.ARRAYS, *part.FROZEN)}
    state.update({name: getattr(part, name) for name in part.NUMBERS})
    for name in part.PARTS:
        child = getattr(part, name)
        if id(child) not in saved:
            state[name] = state_dict(child, saved)
    for name in part.HELD:
        state[name] = {k: v.tolist() if isinstance(v, np.ndarray) else v
                       for k, v in getattr(part, name).state_dict().items()}
    return state


def load_state_dict(part: Part, state: dict, loaded: set | None = None) -> None:
    """Continue `part` (built over the same run) from `state_dict(part)`: its arrays take the saved
    values, dtypes and shapes, then every part rebuilds what it derives."""
    loaded = set() if loaded is None else loaded
    loaded.add(id(part))
    missing = [name for name in (*part.ARRAYS, *part.FROZEN, *part.NUMBERS) if name not in state]
    if missing:
        raise ConfigError(f"the saved episode has no {', '.join(missing)} for its {type(part).__name__}: it was "
                          "saved by another version of the simulator; start the run afresh")
    for name in (*part.ARRAYS, *part.FROZEN):
        setattr(part, name, np.array(state[name], dtype=getattr(part, name).dtype))
    for name in part.NUMBERS:
        setattr(part, name, state[name])
    for name in part.PARTS:
        child = getattr(part, name)
        if id(child) not in loaded:
            load_state_dict(child, state[name], loaded)
    for name in part.HELD:
        getattr(part, name).load_state_dict(state[name])
    set_rows(part)
    part.rebuild()
