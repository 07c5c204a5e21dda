"""requirements.lock against pyproject.toml and against the environment the suite runs in.

pyproject.toml keeps ranges, for people who install heural as a library; requirements.lock
pins the whole environment to exact versions with hashes, and `make` installs nothing else.
These tests fail when the two disagree (a dependency added, dropped or narrowed without
`make lock`), when the lock would fetch a CUDA build of torch, and when the venv has drifted
from the lock.
"""

import importlib.metadata
import re
import tomllib
from pathlib import Path

import pytest
from packaging.requirements import Requirement
from packaging.utils import canonicalize_name
from packaging.version import Version

ROOT = Path(__file__).resolve().parents[1]
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())
LOCK = ROOT / "requirements.lock"
# pip-compile's note on an entry that pyproject.toml itself asks for.
FROM_PYPROJECT = "heural (pyproject.toml)"


def parse_lock(text: str) -> dict[str, dict]:
    """{name: {"version", "hashes", "via"}} of a pip-compile file (`name==version \\ --hash=... # via ...`)."""
    entries, current = {}, None
    for line in text.splitlines():
        if pin := re.match(r"^([A-Za-z0-9][A-Za-z0-9._-]*)==(\S+)", line):
            current = entries[canonicalize_name(pin[1])] = {"version": pin[2], "hashes": [], "via": []}
        elif current is not None and (digest := re.search(r"--hash=(sha256:[0-9a-f]{64})", line)):
            current["hashes"].append(digest[1])
        elif current is not None and (via := re.match(r"^\s+#\s*(via\b)?\s*(\S.*)?$", line)):
            if via[2]:
                current["via"].append(via[2].strip())
        elif line and not line.startswith((" ", "#")):
            raise AssertionError(f"requirements.lock: a line that is neither a pin nor a note: {line!r}")
    return entries


LOCKED = parse_lock(LOCK.read_text())


# The extras `make lock` locks into the project's venv (its --extra options): the test suite's, and the
# optional logger=mlflow and replay check, so that their tests run too.
LOCKED_EXTRAS = ("test", "tracking", "browser")


def declared() -> list[Requirement]:
    """Everything pyproject.toml asks for: the dependencies, the locked extras, and the build's own requirements."""
    extras = PYPROJECT["project"]["optional-dependencies"]
    lines = [*PYPROJECT["project"]["dependencies"], *(line for name in LOCKED_EXTRAS for line in extras[name]),
             *PYPROJECT["build-system"]["requires"]]
    return [r for r in map(Requirement, lines) if r.marker is None or r.marker.evaluate()]


def test_the_lock_parser_reads_pins_hashes_and_notes():
    text = ("torch==2.13.0+cpu \\\n    --hash=sha256:" + "a" * 64 + "\n    # via heural (pyproject.toml)\n"
            "sympy==1.14.0 \\\n    --hash=sha256:" + "b" * 64 + "\n    # via\n    #   torch\n    #   x\n")
    assert parse_lock(text) == {
        "torch": {"version": "2.13.0+cpu", "hashes": ["sha256:" + "a" * 64], "via": [FROM_PYPROJECT]},
        "sympy": {"version": "1.14.0", "hashes": ["sha256:" + "b" * 64], "via": ["torch", "x"]}}
    with pytest.raises(AssertionError, match="neither a pin"):
        parse_lock("torch>=2\n")


def test_every_locked_package_is_pinned_with_a_hash():
    assert LOCKED
    unhashed = [name for name, entry in LOCKED.items() if not entry["hashes"]]
    assert not unhashed, f"requirements.lock: no hash for {unhashed}: refresh it with make lock"


@pytest.mark.parametrize("requirement", declared(), ids=str)
def test_the_lock_satisfies_pyproject(requirement):
    name = canonicalize_name(requirement.name)
    assert name in LOCKED, f"{requirement} is in pyproject.toml but not in requirements.lock: run make lock"
    version = LOCKED[name]["version"]
    assert requirement.specifier.contains(version, prereleases=True), (
        f"requirements.lock pins {name}=={version}, outside pyproject.toml's {requirement}: run make lock")


def test_the_lock_holds_nothing_pyproject_no_longer_asks_for():
    asked = {canonicalize_name(r.name) for r in declared()}
    stale = [name for name, entry in LOCKED.items() if entry["via"] == [FROM_PYPROJECT] and name not in asked]
    assert not stale, f"requirements.lock keeps {stale}, which pyproject.toml no longer names: run make lock"


def test_torch_is_the_cpu_build_and_nothing_of_cuda_is_locked():
    torch = Version(LOCKED["torch"]["version"])
    assert (torch.public, torch.local) == ("2.13.0", "cpu")
    cuda = [name for name in LOCKED if name.startswith(("nvidia-", "cuda-")) or name == "triton"]
    assert not cuda, f"requirements.lock holds CUDA packages {cuda}: lock with pip, which sees the CPU build"


def test_the_environment_is_the_lock():
    """The suite runs on exactly the locked versions (make installs them into a fresh venv)."""
    drifted = {}
    for name, entry in LOCKED.items():
        try:
            installed = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            installed = None
        if installed is None or Version(installed) != Version(entry["version"]):
            drifted[name] = (installed, entry["version"])
    assert not drifted, f"installed vs locked: {drifted}; make test installs the lock into a fresh .venv"


def test_make_lock_locks_every_extra_the_venv_installs():
    makefile = (ROOT / "Makefile").read_text()
    assert re.findall(r"--extra (\S+)", makefile) == list(LOCKED_EXTRAS)
    assert set(LOCKED_EXTRAS) == set(PYPROJECT["project"]["optional-dependencies"])
