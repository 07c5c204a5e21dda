"""The package's layers: imports run one way, every folder says what it is for, modules stay small.

The arrows are the ones docs/choices.md draws: the path planning knows nothing of tasks or
batteries, the simulator nothing of policies or learning, the rules nothing of the agent
(which the policy registry names by an entry-point string), and the generic RL code nothing
of warehouses. A new import against an arrow fails here, not in a review. Within a layer too,
no module imports itself round a cycle: every import counts, also one inside a function or
under `if TYPE_CHECKING:`, since each is a dependency a reader must follow both ways.
"""

import ast
import re
import textwrap
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "heural"
# What each layer may import from heural, beyond itself.
ALLOWED = {
    "errors": set(),
    "checks": {"errors"},
    "files": set(),
    "planning": {"errors", "checks"},
    "sim": {"planning", "errors", "checks", "files"},
    "record": {"sim", "errors", "files"},
    "policies": {"sim", "planning", "errors", "checks"},
    "rl": {"errors", "checks"},
    "agent": {"sim", "planning", "policies", "rl", "record", "errors", "checks", "files", "progress"},
}
# Lines a module may hold before it should be split.
MAX_LINES = 350


def modules():
    return sorted(p for p in PACKAGE.rglob("*.py"))


def layer(path: Path) -> str:
    parts = path.relative_to(PACKAGE).parts
    return parts[0] if len(parts) > 1 else path.stem


def imported_names(path: Path) -> set[str]:
    """The dotted names `path` imports absolutely: `import a.b` gives a.b; `from a import b` gives a and a.b."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            found |= {node.module, *(f"{node.module}.{alias.name}" for alias in node.names)}
        elif isinstance(node, ast.Import):
            found |= {alias.name for alias in node.names}
    return found


def imported_layers(path: Path) -> set[str]:
    """The heural layers `path` imports (heural.X.y -> X)."""
    return {name.split(".")[1] for name in imported_names(path) if name.startswith("heural.")}


@pytest.mark.parametrize("path", [p for p in modules() if layer(p) in ALLOWED],
                         ids=lambda p: str(p.relative_to(PACKAGE)))
def test_imports_run_one_way(path):
    own = layer(path)
    against = imported_layers(path) - ALLOWED[own] - {own}
    assert not against, (f"{path.relative_to(PACKAGE)} imports {sorted(against)}; "
                         f"layer {own} may import {sorted(ALLOWED[own])}")


# Inside the simulator: what each of its folders (or top-level modules) may import from the others.
SIM_ALLOWED = {
    "world": set(),
    "rules": set(),
    "episode": {"world", "rules"},
    "motion": {"episode", "rules", "world"},
    "setup": {"motion", "episode", "rules", "world"},
    "env": {"setup", "episode", "rules", "world"},
}


def sim_part(path: Path) -> str:
    """heural/sim/episode/fleet.py -> episode; heural/sim/setup.py -> setup."""
    parts = path.relative_to(PACKAGE / "sim").parts
    return parts[0] if len(parts) > 1 else path.stem


def imported_sim_parts(path: Path) -> set[str]:
    """The simulator's folders and top-level modules `path` imports (heural.sim.X.y -> X)."""
    return {name.split(".")[2] for name in imported_names(path) if name.startswith("heural.sim.")} & set(SIM_ALLOWED)


@pytest.mark.parametrize("path", [p for p in modules() if layer(p) == "sim" and p.parent != PACKAGE / "sim"
                                  or p.parent == PACKAGE / "sim" and p.stem in SIM_ALLOWED],
                         ids=lambda p: str(p.relative_to(PACKAGE)))
def test_the_simulators_folders_import_one_way(path):
    own = sim_part(path)
    against = imported_sim_parts(path) - SIM_ALLOWED[own] - {own}
    assert not against, (f"{path.relative_to(PACKAGE)} imports sim's {sorted(against)}; "
                         f"sim's {own} may import {sorted(SIM_ALLOWED[own])}")


def test_every_simulator_module_is_in_a_folder_the_arrows_name():
    loose = [p.name for p in (PACKAGE / "sim").glob("*.py") if p.stem not in (*SIM_ALLOWED, "__init__")]
    folders = {p.name for p in (PACKAGE / "sim").iterdir() if p.is_dir() and (p / "__init__.py").exists()}
    assert not loose and folders <= set(SIM_ALLOWED), (loose, folders - set(SIM_ALLOWED))


def test_the_arrows_hold_no_cycle():
    # A layer allowed to import another is never imported back by it.
    for arrows in (ALLOWED, SIM_ALLOWED):
        for a, below in arrows.items():
            for b in below:
                assert a not in arrows.get(b, set()), (a, b)


def module_name(path: Path, root: Path) -> str:
    """heural/sim/setup.py -> heural.sim.setup; a package's __init__.py is the package."""
    parts = path.relative_to(root.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imported_modules(path: Path, root: Path, known: set[str]) -> set[str]:
    """The package's modules that `path` imports anywhere in it: `from a import b` is module a.b when
    b is one, else a; a relative import is resolved from the module's package."""
    me = module_name(path, root)
    package = me if path.name == "__init__.py" else me.rpartition(".")[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found |= {alias.name for alias in node.names}
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                above = package.split(".")[:len(package.split(".")) - node.level + 1]
                base = ".".join([*above, base] if base else above)
            found |= {f"{base}.{alias.name}" if f"{base}.{alias.name}" in known else base for alias in node.names}
    return {name for name in found if name in known and name != me}


def import_graph(root: Path) -> dict[str, set[str]]:
    """Every module of the package at `root` and the modules of it that it imports."""
    paths = sorted(root.rglob("*.py"))
    known = {module_name(p, root) for p in paths}
    return {module_name(p, root): imported_modules(p, root, known) for p in paths}


def cycles(graph: dict[str, set[str]]) -> list[tuple[list[str], list[str]]]:
    """(one cycle, as the modules round it; the whole group) for each group of modules that import
    each other (a strongly connected component of more than one module, by Tarjan's algorithm)."""
    order, low, stack, groups = {}, {}, [], []

    def visit(v):
        order[v] = low[v] = len(order)
        stack.append(v)
        for w in sorted(graph[v]):
            if w not in order:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], order[w])
        if low[v] == order[v]:
            group = {stack.pop()}
            while v not in group:
                group.add(stack.pop())
            if len(group) > 1:
                groups.append(group)

    for v in sorted(graph):
        if v not in order:
            visit(v)
    return [(_round(min(group), group, graph), sorted(group)) for group in groups]


def _round(start: str, group: set[str], graph: dict[str, set[str]]) -> list[str]:
    """The shortest way from `start` back to itself inside `group`, start to start."""
    came, frontier = {start: None}, [start]
    while frontier:
        step = []
        for v in frontier:
            for w in sorted(graph[v] & group):
                if w == start:
                    path = [v]
                    while path[-1] != start:
                        path.append(came[path[-1]])
                    return [*reversed(path), start]
                if w not in came:
                    came[w] = v
                    step.append(w)
        frontier = step
    raise AssertionError(f"{sorted(group)} holds no cycle through {start}")


def test_no_module_imports_itself_round_a_cycle():
    found = [f"{' -> '.join(cycle)} (the group: {', '.join(group)})" for cycle, group in cycles(import_graph(PACKAGE))]
    assert not found, f"import cycles: {found}"


def test_the_cycle_finder_counts_every_import(tmp_path):
    """A cycle is found through an import under TYPE_CHECKING, one inside a function, a module
    imported from its package by name and a relative import; a one-way chain is none."""
    files = {
        "__init__.py": "",
        "low.py": "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from pkg.high import High\n",
        "high.py": "import pkg.low\n",
        "sub/__init__.py": "",
        "sub/a.py": "def f():\n    from pkg.sub import b\n",
        "sub/b.py": "from . import c\n",
        "sub/c.py": "from .a import f\n",
        "top.py": "import pkg.high\nfrom pkg.sub import a\n",
    }
    for name, text in files.items():
        (tmp_path / "pkg" / name).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / "pkg" / name).write_text(textwrap.dedent(text))
    graph = import_graph(tmp_path / "pkg")
    assert graph["pkg.sub.a"] == {"pkg.sub.b"} and graph["pkg.sub.b"] == {"pkg.sub.c"}
    assert graph["pkg.top"] == {"pkg.high", "pkg.sub.a"}
    assert sorted(cycles(graph)) == [(["pkg.high", "pkg.low", "pkg.high"], ["pkg.high", "pkg.low"]),
                                     (["pkg.sub.a", "pkg.sub.b", "pkg.sub.c", "pkg.sub.a"],
                                      ["pkg.sub.a", "pkg.sub.b", "pkg.sub.c"])]


def test_every_folder_says_what_it_is_for():
    for init in PACKAGE.rglob("__init__.py"):
        assert ast.get_docstring(ast.parse(init.read_text())), f"{init.relative_to(PACKAGE)} has no docstring"


def test_no_module_outgrows_one_job():
    long = {str(p.relative_to(PACKAGE)): n for p in modules() if (n := len(p.read_text().splitlines())) > MAX_LINES}
    assert not long, f"modules over {MAX_LINES} lines: {long}"


# The simulator and the path planning take typed options (heural.sim.world.settings, heural.planning.settings):
# the config library stays above them, in heural.config and heural.build.
CONFIG_LIBRARIES = ("omegaconf", "hydra")


@pytest.mark.parametrize("path", [p for p in modules() if layer(p) in ("sim", "planning")],
                         ids=lambda p: str(p.relative_to(PACKAGE)))
def test_the_simulator_and_the_planning_import_no_config_library(path):
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module:
            found.add(node.module.split(".")[0])
        elif isinstance(node, ast.Import):
            found |= {alias.name.split(".")[0] for alias in node.names}
    assert not found & set(CONFIG_LIBRARIES), f"{path.relative_to(PACKAGE)} imports {sorted(found & set(CONFIG_LIBRARIES))}"


# The modules that hold the composed config itself: the command line, the check, the step to typed
# objects, composing through Hydra (compose, sweepers, output_folder) and the entry point with its job. Below
# them, only typed objects.
COMPOSED_CONFIG = {"cli.py", "compose.py", "sweepers.py", "output_folder.py", "config.py", "build.py", "run.py", "job.py",
                   "sweep.py"}


@pytest.mark.parametrize("path", [p for p in modules() if p.name not in COMPOSED_CONFIG or p.parent != PACKAGE],
                         ids=lambda p: str(p.relative_to(PACKAGE)))
def test_no_module_below_the_run_takes_the_composed_config(path):
    source = path.read_text()
    assert not re.search(r"\bDictConfig\b|\bplain\(", source), path.relative_to(PACKAGE)
