"""Every piece of episode state has one owner, which alone writes it; forks and saves cover all of it.

The owner of a field is the module of the part that declares it (heural.sim.episode.parts): other
modules ask the part by the rule (`fleet.set_off(j, leg, t)`) and never assign into its
arrays or numbers. The scan reads every module of the package for assignments (`=`, `+=`, ...)
to such a field of a part reached by the name it is held under (`wh.fleet.state[j] = ...`),
also through a local name for it (`f = self.fleet; f.state[j] = ...`). Writes inside a numba
kernel that was handed the array are not seen: those kernels live in the owner's module.
"""

import ast
import importlib
import inspect
import pkgutil
from pathlib import Path

import numpy as np
import pytest

import heural
import heural.sim
from heural.planning.settings import AStar, Pibt
from heural.sim.episode import parts
from heural.sim.rules.battery import Battery
from heural.sim.episode.fleet import Fleet
from heural.sim.rules.params import SimParams
from heural.sim.episode.parts import Part
from heural.sim.motion.queues import Queues

PACKAGE = Path(heural.__file__).resolve().parent


def part_classes() -> list[type]:
    """Every Part class defined in heural.sim's modules, in its subpackages too."""
    found = {}
    for info in pkgutil.walk_packages(heural.sim.__path__, "heural.sim."):
        module = importlib.import_module(info.name)
        for _, cls in inspect.getmembers(module, inspect.isclass):
            if issubclass(cls, Part) and cls is not Part and cls.__module__ == module.__name__:
                found[cls.__qualname__] = cls
    return list(found.values())


def owners() -> dict[str, set[str]]:
    """Field name -> the modules (as file paths under heural/) of the parts that declare it."""
    out: dict[str, set[str]] = {}
    for cls in part_classes():
        path = str(Path(inspect.getfile(cls)).resolve().relative_to(PACKAGE))
        rows = (name for names in cls.ROWS.values() for name in names)
        for name in (*cls.ARRAYS, *rows, *cls.FROZEN, *cls.NUMBERS):
            out.setdefault(name, set()).add(path)
    return out


def targets(node: ast.AST):
    """The expressions an assignment statement writes to."""
    if isinstance(node, ast.Assign):
        pending = list(node.targets)
    elif isinstance(node, (ast.AugAssign, ast.AnnAssign)):
        pending = [node.target]
    else:
        return
    while pending:
        target = pending.pop()
        if isinstance(target, (ast.Tuple, ast.List)):
            pending.extend(target.elts)
        elif isinstance(target, ast.Starred):
            pending.append(target.value)
        else:
            yield target


def part_names() -> set[str]:
    """The attribute names parts are held under (`fleet`, `ledger`, ...)."""
    return {name for cls in part_classes() for name in cls.PARTS}


def aliases(tree: ast.Module, held: set[str]) -> set[str]:
    """Local names bound to a part somewhere in the module (`f = self.fleet`, `f, m = self.fleet, self.metrics`)."""
    out = set(held)
    for node in ast.walk(tree):
        if not isinstance(node, ast.Assign):
            continue
        for target in node.targets:
            pairs = zip(target.elts, node.value.elts) if isinstance(target, ast.Tuple) and \
                isinstance(node.value, ast.Tuple) else [(target, node.value)]
            for name, value in pairs:
                if isinstance(name, ast.Name) and isinstance(value, ast.Attribute) and value.attr in held:
                    out.add(name.id)
    return out


def foreign_writes(source: str, path: str, owned: dict[str, set[str]]) -> list[str]:
    """`line: code` of every write in `source` (the module at `path`) to a field of a part, reached as
    `<...>.fleet.state[...]` or through a name for the part, that another module owns."""
    tree = ast.parse(source)
    held = part_names()
    names = aliases(tree, held)
    found = []
    for node in ast.walk(tree):
        for target in targets(node):
            field = target
            while isinstance(field, ast.Subscript):
                field = field.value
            if not isinstance(field, ast.Attribute) or field.attr not in owned or path in owned[field.attr]:
                continue
            base = field.value
            if (isinstance(base, ast.Attribute) and base.attr in held) or (isinstance(base, ast.Name) and base.id in names):
                found.append(f"{path}:{node.lineno}: {ast.unparse(node)}")
    return found


def test_no_module_writes_into_a_part_it_does_not_own():
    owned = owners()
    found = []
    for module in sorted(PACKAGE.rglob("*.py")):
        path = str(module.relative_to(PACKAGE))
        found += foreign_writes(module.read_text(), path, owned)
    assert found == []


def test_the_scan_finds_a_write_through_a_local_name_and_to_a_whole_field_and_only_into_parts():
    owned = owners()
    source = ("def f(self, j):\n    f, m = self.fleet, 0\n    f.state[j], x = 1, 2\n    self.metrics.counts += 1\n"
              "    self.table.cells[0] = m\n")
    assert foreign_writes(source, "sim/traffic.py", owned) == [
        "sim/traffic.py:3: f.state[j], x = (1, 2)", "sim/traffic.py:4: self.metrics.counts += 1"]
    # The owner writes its own fields, also on another object of its kind (a copy it builds).
    assert foreign_writes("def f(self, new):\n    self.counts += 1\n    new.counts = 0\n", "sim/metrics.py",
                          owned) == []


def test_every_part_declares_the_fields_the_fleet_and_queues_hold():
    # What a part holds as state and declares nowhere would be shared by a fork and lost by a save.
    fleet = Fleet(3, 4, np.zeros(3, dtype=np.int64), np.full(3, 100.0))
    queues = Queues(3, 5, 2)
    for part in (fleet, queues):
        arrays = {name for name, value in vars(part).items() if isinstance(value, np.ndarray)}
        rows = {name for names in part.ROWS.values() for name in names}
        assert arrays - {"rows"} == set(part.ARRAYS) | rows, type(part).__name__
        # A row is a view of its block: a write through the field is a write into what a fork copies.
        for block, names in part.ROWS.items():
            for name in names:
                assert np.shares_memory(getattr(part, name), getattr(part, block)), name


@pytest.mark.parametrize("kind", ["fork", "state_dict"])
def test_queues_forked_or_restored_keep_their_order_and_stay_apart(kind):
    queues = Queues(4, 6, 2)
    for j in (2, 0, 3):
        queues.queue_for(5, j)
    queues.join_dock(1, 3)
    queues.join_dock(1, 1)
    if kind == "fork":
        copy = parts.fork(queues)
    else:
        copy = Queues(4, 6, 2)
        parts.load_state_dict(copy, parts.state_dict(queues))
    assert copy.claim(5) == 0 and copy.leave_dock(1) == 1
    assert (copy.waiting_for(5), copy.first_at_dock(1)) == ([0, 3], 1)
    assert (queues.waiting_for(5), queues.first_at_dock(1)) == ([2, 0, 3], 3)


def test_a_robot_queues_once_and_for_one_goal_at_a_time():
    queues = Queues(3, 4, 1)
    queues.queue_for(2, 1)
    queues.queue_for(2, 1)
    assert queues.waiting_for(2) == [1]
    with pytest.raises(RuntimeError, match="robot 1 queues for cell 2"):
        queues.queue_for(3, 1)
    assert queues.claim(2) == -1 and queues.waiting_for(2) == [] and queues.first_for(2) == -1
    queues.queue_for(3, 1)
    assert queues.waiting_for(3) == [1]


def pairs(original: Part, copy: Part):
    """(original part, its fork's part) for the warehouse and every part under it."""
    yield original, copy
    for name in original.PARTS:
        yield from pairs(getattr(original, name), getattr(copy, name))


@pytest.mark.parametrize("planner", [AStar(), Pibt()])
def test_what_a_fork_shares_with_its_original_is_never_written(tiny_warehouse, planner):
    # Anything a fork shares is the run's or frozen; state left undeclared would be shared and
    # change under the fork. Robots cross and queue on the 8 x 5 floor, one goes to charge.
    tasks = [(0, 3, 0, 3, 4), (0, 3, 0, 5, 4), (2, 7, 4, 0, 0), (3, 1, 1, 6, 3), (5, 6, 3, 1, 1), (6, 2, 2, 7, 0)]
    wh = tiny_warehouse(SimParams(la=2, planner=planner, battery=Battery(discharge_per_move=2.0)), tasks,
                        [(2, 0, 40.0), (4, 0, 40.0), (7, 4, 40.0)])
    while wh.metrics.decisions < 2 and wh.next_decision():
        wh.decide(0)
    fork = wh.fork()
    shared = [(f"{type(a).__name__}.{name}", value, value.copy()) for a, b in pairs(wh, fork)
              for name, value in vars(a).items() if isinstance(value, np.ndarray) and vars(b)[name] is value]
    assert {"Tasks.fixed"} <= {name for name, *_ in shared}
    while wh.next_decision():
        wh.decide(0)
    assert wh.summary()["delivered"] == len(tasks) and wh.summary()["charging_visits"] >= 2
    for name, value, before in shared:
        np.testing.assert_array_equal(value, before, err_msg=name)
