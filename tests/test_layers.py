"""The package's layers: imports run one way, every folder says what it is for, modules stay small.

The arrows are the ones docs/choices.md draws: the path planning knows nothing of tasks or
batteries, the simulator nothing of policies or learning, the rules nothing of the agent
(which the policy registry names by an entry-point string), and the generic RL code nothing
of warehouses. A new import against an arrow fails here, not in a review.
"""

import ast
import re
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


def imported_layers(path: Path) -> set[str]:
    """The heural layers `path` imports (heural.X.y -> X)."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names = [node.module]
        elif isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        else:
            continue
        found |= {name.split(".")[1] for name in names if name.startswith("heural.")}
    return found


@pytest.mark.parametrize("path", [p for p in modules() if layer(p) in ALLOWED],
                         ids=lambda p: str(p.relative_to(PACKAGE)))
def test_imports_run_one_way(path):
    own = layer(path)
    against = imported_layers(path) - ALLOWED[own] - {own}
    assert not against, (f"{path.relative_to(PACKAGE)} imports {sorted(against)}; "
                         f"layer {own} may import {sorted(ALLOWED[own])}")


def test_the_arrows_hold_no_cycle():
    # A layer allowed to import another is never imported back by it.
    for a, below in ALLOWED.items():
        for b in below:
            assert a not in ALLOWED.get(b, set()), (a, b)


def test_every_folder_says_what_it_is_for():
    for init in PACKAGE.rglob("__init__.py"):
        assert ast.get_docstring(ast.parse(init.read_text())), f"{init.relative_to(PACKAGE)} has no docstring"


def test_no_module_outgrows_one_job():
    long = {str(p.relative_to(PACKAGE)): n for p in modules() if (n := len(p.read_text().splitlines())) > MAX_LINES}
    assert not long, f"modules over {MAX_LINES} lines: {long}"


# The simulator and the path planning take typed options (heural.sim.settings, heural.planning.settings):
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
# objects and the entry point. Below them, only typed objects.
COMPOSED_CONFIG = {"cli.py", "config.py", "build.py", "run.py", "sweep.py"}


@pytest.mark.parametrize("path", [p for p in modules() if p.name not in COMPOSED_CONFIG or p.parent != PACKAGE],
                         ids=lambda p: str(p.relative_to(PACKAGE)))
def test_no_module_below_the_run_takes_the_composed_config(path):
    source = path.read_text()
    assert not re.search(r"\bDictConfig\b|\bplain\(", source), path.relative_to(PACKAGE)
