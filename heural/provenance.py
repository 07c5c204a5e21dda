"""provenance.json: what a run folder's numbers were made with, so that `python -m heural.reproduce`
can rebuild them (docs/choices.md, "Resume and run folders").

The config is Hydra's `.hydra/config.yaml`; what it does not hold is the code and the threads:
the commit of the tree heural runs from (`git rev-parse HEAD`) and whether that tree differed
from it (`dirty`: a tracked file changed, or an untracked one in the code's folders, heural/ and
conf/, since a new module changes the code as much as an edit; untracked files elsewhere, the
run's own folder under results/ among them, are not code), and the torch and numba thread counts the run started with (training then sets torch
to 1 thread, heural.agent.training). Outside a git tree, or without git, the commit and
`dirty` are "unknown": a run never fails for want of them. A resumed run keeps the first
start's record and adds its own to `resumed`, since its later episodes ran on that code.
"""

import json
import platform
import subprocess
from pathlib import Path

import numba
import numpy as np
import torch

from heural.files import atomic_write_bytes

FILE = "provenance.json"
UNKNOWN = "unknown"
# The folder whose git tree is the code's: the package's own, wherever the run starts from.
CODE = Path(__file__).resolve().parent


def _git(*args: str) -> str | None:
    """git's output in the code's folder, or None outside a git tree or without git."""
    try:
        done = subprocess.run(["git", *args], cwd=CODE, capture_output=True, text=True, timeout=30)
    except (OSError, subprocess.SubprocessError):
        return None
    return done.stdout.strip() if done.returncode == 0 else None


def code_commit() -> tuple[str, bool | str]:
    """(the commit heural runs from, whether its tree is dirty); "unknown" for each that git cannot tell.

    The package must be tracked where it lies: an installed copy inside some git tree (a venv in
    the repository's folder) is not that tree's code.
    """
    commit = _git("rev-parse", "HEAD")
    if commit is None or _git("ls-files", "--error-unmatch", Path(__file__).name) is None:
        return UNKNOWN, UNKNOWN
    changed = _git("status", "--porcelain", "--untracked-files=no")
    new = _git("ls-files", "--others", "--exclude-standard", "--", str(CODE), str(CODE.parent / "conf"))
    if changed is None or new is None:
        return commit, UNKNOWN
    return commit, bool(changed or new)


def start_record() -> dict:
    """This process's code and threads, as one start of a run records them."""
    commit, dirty = code_commit()
    return {"commit": commit, "dirty": dirty, "torch_threads": torch.get_num_threads(),
            "numba_threads": numba.get_num_threads()}


def write_provenance(out_dir: Path, stream: str, resumed: bool) -> dict:
    """Write (or, for a resumed run, extend) out_dir/provenance.json; returns what it holds."""
    path = Path(out_dir) / FILE
    if resumed and path.is_file():
        record = json.loads(path.read_text())
        record.setdefault("resumed", []).append(start_record())
    else:
        record = {**start_record(), "test_stream": stream, "python": platform.python_version(),
                  "torch": torch.__version__, "numba": numba.__version__, "numpy": np.__version__}
    atomic_write_bytes(path, json.dumps(record, indent=2) + "\n")
    return record
