"""The warehouse floor as arrays, and the Moving AI `.map` reader (docs/model.md, The world).

Everything downstream (distances, planning, the env) works on free-cell indices, so the grid
numbers its free cells once, row-major (y, then x), and keeps the 4-neighbour table as an
int32 array that numba kernels can walk without touching Python objects.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from heural.errors import ConfigError

# Moving AI terrain: '.', 'G', 'S' are passable ground; '@', 'O' out of bounds, 'T' trees, 'W' water.
PASSABLE_CHARS = frozenset(".GS")
BLOCKED_CHARS = frozenset("@OTW")

# Neighbour order is part of the interface: (x+1, y), (x-1, y), (x, y+1), (x, y-1).
MOVES = np.array([[1, 0], [-1, 0], [0, 1], [0, -1]], dtype=np.int32)


@dataclass(frozen=True, eq=False)
class Grid:
    """A 4-connected grid; cell (x, y) has x the column and y the row, origin top-left."""

    width: int
    height: int
    passable: np.ndarray
    cell_of: np.ndarray
    xy: np.ndarray
    neighbors: np.ndarray

    @property
    def n_free(self) -> int:
        return int(self.xy.shape[0])

    def index(self, x, y) -> int:
        """Free-cell index of (x, y), or -1 if it is blocked or outside the map."""
        x, y = int(x), int(y)
        if 0 <= x < self.width and 0 <= y < self.height:
            return int(self.cell_of[y, x])
        return -1

    @classmethod
    def from_passable(cls, passable: np.ndarray) -> Grid:
        """Number the free cells of a bool [H, W] array and build the neighbour table."""
        passable = np.array(passable, dtype=bool)
        if passable.ndim != 2 or passable.size == 0:
            raise ConfigError(f"grid: passable must be a non-empty 2-D array, got shape {passable.shape}")
        height, width = passable.shape
        ys, xs = np.nonzero(passable)
        cell_of = np.full((height, width), -1, dtype=np.int32)
        cell_of[ys, xs] = np.arange(ys.size, dtype=np.int32)
        xy = np.stack([xs, ys], axis=1).astype(np.int32)

        padded = np.full((height + 2, width + 2), -1, dtype=np.int32)
        padded[1:-1, 1:-1] = cell_of
        neighbors = np.stack([padded[ys + 1 + dy, xs + 1 + dx] for dx, dy in MOVES], axis=1)
        for array in (passable, cell_of, xy, neighbors):
            array.flags.writeable = False
        return cls(width, height, passable, cell_of, xy, neighbors)


def load_map(path) -> Grid:
    """Read a Moving AI `.map` file; any malformation is a ConfigError naming file and line."""
    path = Path(path)
    try:
        lines = path.read_text(encoding="ascii").splitlines()
    except FileNotFoundError:
        raise ConfigError(f"map {path}: file not found") from None
    except (OSError, UnicodeDecodeError) as err:
        raise ConfigError(f"map {path}: cannot read a text .map file ({err})") from None

    def header_words(line_no: int) -> list[str]:
        if line_no > len(lines):
            raise ConfigError(f"map {path}:{line_no}: file ends inside the 4-line header (type, height, width, map)")
        return lines[line_no - 1].split()

    if header_words(1)[:1] != ["type"] or len(header_words(1)) != 2:
        raise ConfigError(f"map {path}:1: expected 'type octile', got {lines[0]!r}")
    sizes = {}
    for line_no in (2, 3):
        words = header_words(line_no)
        if len(words) != 2 or words[0] not in ("height", "width") or words[0] in sizes:
            raise ConfigError(f"map {path}:{line_no}: expected 'height <H>' and 'width <W>' on lines 2-3, got {lines[line_no - 1]!r}")
        if not words[1].isdigit() or int(words[1]) < 1:
            raise ConfigError(f"map {path}:{line_no}: {words[0]} must be an integer >= 1, got {words[1]!r}")
        sizes[words[0]] = int(words[1])
    if header_words(4) != ["map"]:
        raise ConfigError(f"map {path}:4: expected 'map', got {lines[3]!r}")
    height, width = sizes["height"], sizes["width"]

    rows = lines[4:]
    while rows and not rows[-1].strip():
        rows.pop()
    if len(rows) != height:
        raise ConfigError(f"map {path}:{5 + min(len(rows), height)}: expected {height} map rows (height {height}), found {len(rows)}")
    passable = np.zeros((height, width), dtype=bool)
    for y, row in enumerate(rows):
        line_no = 5 + y
        if len(row) != width:
            raise ConfigError(f"map {path}:{line_no}: row has {len(row)} cells, expected width {width}")
        unknown = set(row) - PASSABLE_CHARS - BLOCKED_CHARS
        if unknown:
            column = min(row.index(char) for char in unknown)
            raise ConfigError(
                f"map {path}:{line_no}: unknown cell {row[column]!r} at column {column}, allowed '.GS' (free) or '@OTW' (blocked)"
            )
        passable[y] = [char in PASSABLE_CHARS for char in row]
    if not passable.any():
        raise ConfigError(f"map {path}:5: the map has no free cell ('.', 'G' or 'S')")
    return Grid.from_passable(passable)
