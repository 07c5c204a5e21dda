"""An evaluation's finished episodes, kept as each one ends, so that a killed evaluation loses none of them.

heural.evaluate appends each episode's row of eval.parquet to `eval.partial.jsonl` in the run
folder as the episode ends: one JSON object a line, after a first line that holds the run's
composed config. Once eval.parquet, written atomically at the end, holds every row, the file is
deleted. A folder a killed evaluation left is continued with `resume=true` (heural.job's
check_run_folder): the episodes whose rows are there are not played again. That gives the rows a
run never killed would have, because every episode starts from `policy.reset(seed)` on its own
list and depends on no other episode; only the wall-clock columns differ. A resume must have
the config the rows were made with (but for `resume` itself), since the rows say what was
evaluated only as far as eval.parquet's columns do.

A line is written whole, or, when the process is killed while writing it, left torn at the
end of the file; a torn last line is dropped and its episode played again. Lines are flushed,
not fsynced: a killed process loses nothing, and a crash of the machine at most the last rows,
whose episodes are then played again.
"""

import json
from pathlib import Path

import numpy as np

from heural.checks import same_config
from heural.errors import ConfigError
from heural.files import atomic_write_bytes

FILE = "eval.partial.jsonl"


def key(row: dict) -> tuple[str, str, int]:
    """An episode's place in the evaluation: (policy, test set, list)."""
    return row["policy"], row["test_set"], int(row["list"])


def _plain(value):
    """json's fallback: numpy's scalars as Python's (json writes floats exactly, by their repr)."""
    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(f"a row's value of type {type(value).__name__} has no JSON form")


class FinishedEpisodes:
    """`with FinishedEpisodes(out_dir, composed, resume) as finished:` the rows of the episodes finished so
    far by `key`: with `resume`, those a stopped evaluation of the same config left in the folder; then each
    that `add` is given as its episode ends. `done()` removes the file once eval.parquet holds the rows."""

    def __init__(self, out_dir: Path, config: dict, resume: bool):
        self.path = Path(out_dir) / FILE
        self.config = config
        self.rows: dict[tuple[str, str, int], dict] = {}
        lines = self._read() if resume and self.path.is_file() else []
        # Written again without a torn last line, so that the next row begins a line of its own.
        header = json.dumps({"config": config}, default=_plain)
        atomic_write_bytes(self.path, "".join(f"{line}\n" for line in (header, *lines)))
        self._file = None

    def _read(self) -> list[str]:
        """The whole rows of the file, checked to come from this config, into self.rows."""
        *whole, _torn = self.path.read_text().split("\n")
        try:
            saved = json.loads(whole[0])["config"]
            rows = [json.loads(line) for line in whole[1:]]
            for row in rows:
                self.rows[key(row)] = row
        except (ValueError, IndexError, KeyError, TypeError):
            raise ConfigError(f"resume=true: {self.path} is not a stopped evaluation's rows; move it aside to run "
                              "the evaluation from its start") from None
        same_config(saved, self.config, (), f"resume=true: {self.path} was evaluated with")
        return whole[1:]

    def __enter__(self) -> "FinishedEpisodes":
        self._file = open(self.path, "a", encoding="utf-8")
        return self

    def add(self, row: dict) -> None:
        """Keep a finished episode's row: in self.rows, and as a line of the file, flushed."""
        self._file.write(json.dumps(row, default=_plain) + "\n")
        self._file.flush()
        self.rows[key(row)] = row

    def done(self) -> None:
        """The rows are in eval.parquet: the file goes."""
        self._file.close()
        self.path.unlink()

    def __exit__(self, *exc) -> None:
        if not self._file.closed:
            self._file.close()
