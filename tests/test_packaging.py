"""heural as an installed package: the packages and configs a wheel holds, the declared minimums, a fresh install.

The slow test does what a user does: a fresh virtual environment (no system site-packages),
torch first from the same pin as the Makefile, `pip install .` (not editable) from a copy of
the repository, then `python -m heural.run` from an empty folder.
"""

import importlib.metadata
import os
import shutil
import subprocess
import sys
import tomllib
from fnmatch import fnmatch
from pathlib import Path

import pytest
from packaging.requirements import Requirement

from tests.commandline import subprocess_env

ROOT = Path(__file__).resolve().parents[1]
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())
# A run of a few seconds from any folder (fifo: the default policy, ppo, trains).
SMALL_RUN = ["policy=fifo", "tasks=20", "fleet=2", "eval.lists=1", "eval.baselines=[]", "eval.record=1",
            "eval.test_seed=7357", "hydra.run.dir=run"]


def test_every_package_of_heural_is_in_the_wheel():
    """pyproject.toml lists the packages by hand (conf/ is mapped to heural.conf, and the plugins' folder
    hydra_plugins is Hydra's namespace package, without an __init__.py): none may be missing."""
    found = {".".join(p.parent.relative_to(ROOT).parts) for folder in ("heural", "hydra_plugins")
             for p in (ROOT / folder).rglob("__init__.py")}
    setuptools = PYPROJECT["tool"]["setuptools"]
    assert not (ROOT / "hydra_plugins" / "__init__.py").exists()
    assert sorted(setuptools["packages"]) == sorted(found | {"heural.conf", "hydra_plugins"})
    assert setuptools["package-dir"] == {"heural.conf": "conf"}
    assert (ROOT / "conf" / "__init__.py").is_file()


@pytest.mark.parametrize("requirement", [*PYPROJECT["project"]["dependencies"],
                                         *(line for lines in PYPROJECT["project"]["optional-dependencies"].values()
                                           for line in lines)])
def test_the_installed_version_satisfies_the_declared_one(requirement):
    required = Requirement(requirement)
    installed = importlib.metadata.version(required.name)
    assert required.specifier.contains(installed, prereleases=True), f"{required.name} {installed} is not {required.specifier}"


def search_path(python, cwd, *args) -> list[tuple[str, str]]:
    """(provider, path) of each row of `python -m heural.run --info searchpath ARGS`, run in `cwd`."""
    done = subprocess.run([python, "-m", "heural.run", "--info", "searchpath", *args], cwd=cwd, env=subprocess_env(),
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    rows = [line.split("|")[1:3] for line in done.stdout.splitlines() if line.startswith("| ")]
    return [(provider.strip(), path.strip()) for provider, path in rows[1:]]


def test_the_run_finds_its_configs_by_package_and_a_users_folder_beside_them(tmp_path):
    (tmp_path / "mine").mkdir()
    assert search_path(sys.executable, tmp_path, "--config-dir", "mine") == [
        ("hydra", "pkg://hydra.conf"), ("main", "pkg://heural.conf"), ("command-line", f"file://{tmp_path / 'mine'}"),
        ("schema", "structured://")]


def copy_of_the_repository(to: Path) -> Path:
    """The repository's own files, without the environment, outputs and build leftovers."""
    ignored = shutil.ignore_patterns(".git", ".venv", "runs", "build", "dist", "*.egg-info", "__pycache__",
                                     ".pytest_cache", "*.rrd")
    return Path(shutil.copytree(ROOT, to, ignore=ignored))


@pytest.mark.slow
def test_pip_install_dot_runs_from_any_folder(tmp_path):
    source = copy_of_the_repository(tmp_path / "heural")
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", venv], check=True, timeout=300)
    python = venv / "bin" / "python"

    def pip(*args):
        done = subprocess.run([python, "-m", "pip", "install", "--quiet", *args], cwd=source, capture_output=True,
                              text=True, timeout=1800)
        assert done.returncode == 0, done.stderr[-2000:]

    pip("torch==2.13.0")
    before = set(os.listdir(source))
    pip(".")
    ignored = [line.rstrip("/") for line in (source / ".gitignore").read_text().splitlines() if line[:1] not in "#!"]
    left = set(os.listdir(source)) - before
    assert left and all(any(fnmatch(name, pattern) for pattern in ignored) for name in left), left
    empty = tmp_path / "elsewhere"
    empty.mkdir()
    run = subprocess.run([python, "-m", "heural.run", *SMALL_RUN], cwd=empty, env=subprocess_env(),
                         capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr[-2000:]
    assert (empty / "run" / "eval.parquet").is_file() and (empty / "run" / "episode.rrd").is_file()
    assert ("main", "pkg://heural.conf") in search_path(python, empty)
    where = subprocess.run([python, "-c", "import heural.conf; print(heural.conf.__file__)"], cwd=empty,
                           capture_output=True, text=True, timeout=60)
    assert Path(where.stdout.strip()).is_relative_to(venv), where.stdout
