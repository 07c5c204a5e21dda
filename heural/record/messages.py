"""The JSON text of an episode's messages, built in bulk from the event log's rows and the robots' columns.

`EpisodeWriter`'s per-message methods encode a dict with json; the recorder has thousands of
messages of a few fixed shapes, so it writes each shape's text from its columns: a look-up
of each value's text in a table (`IntTexts`, `SocTexts`, each text made once), one f-string
per event message, one join for a batch of /robots. The text is the one json writes for the
same message (the keys in the same order, no spaces, floats as repr, -1 robots and tasks as
null), so a file reads back the same either way (tests/record/test_recorder.py).
"""

import json

import numpy as np

from heural.record.schema import ROBOT_STATES
from heural.sim.episode.events import TASK_EVENTS
from heural.sim.episode.fleet import STATE_NAMES

_encode = json.JSONEncoder(separators=(",", ":")).encode
_STATE_TEXT = np.array([json.dumps(name) for name in ROBOT_STATES], object)
_STATE_COMMA = np.array(["," + json.dumps(name) for name in ROBOT_STATES], object)
_EVENT_TEXT = [json.dumps(name) for name in TASK_EVENTS]
_LEG_TEXT = [json.dumps(name) for name in STATE_NAMES]


def _float_texts(values) -> list[str]:
    """json's text of each float: its repr, or json's word for a value that is not finite."""
    return [repr(v) if v - v == 0 else _encode(v) for v in values]


class IntTexts:
    """The text of every integer from -1 (json's null, for no robot or task) up to the largest seen so
    far, and the same after a comma."""

    def __init__(self):
        self.table, self.comma = np.array(["null"], object), np.array([",null"], object)

    def _cover(self, values: np.ndarray) -> None:
        top = int(values.max(initial=-1))
        if top + 1 >= len(self.table):
            texts = ["null", *map(str, range(max(2 * len(self.table), top + 2) - 1))]
            self.table, self.comma = np.array(texts, object), np.array(["," + t for t in texts], object)

    def of(self, values: np.ndarray) -> np.ndarray:
        """The text of every entry of `values` (ints >= -1)."""
        self._cover(values)
        return self.table[values + 1]

    def rows(self, values: np.ndarray) -> np.ndarray:
        """The texts of [T, N] `values` as list items: each row's first entry alone, the others after a comma."""
        self._cover(values)
        return _items(self.table, self.comma, values + 1)


def _items(table: np.ndarray, comma: np.ndarray, at: np.ndarray) -> np.ndarray:
    """Texts `table[at]` of [T, N] entries, the first of each row as is and the others after a comma (`comma[at]`)."""
    texts = np.empty(at.shape, object)
    texts[:, :1], texts[:, 1:] = table[at[:, :1]], comma[at[:, 1:]]
    return texts


class SocTexts:
    """The text of each SOC to 0.001 %, kept by its count of thousandths, made the first time it is seen.

    `np.round(soc, 3)` is the float rint(soc x 1000) / 1000, so the count of thousandths
    indexes a table of texts, and a batch of columns costs a few array operations.
    """

    def __init__(self):
        self.low, self.table, self.comma, self.made = 0, np.empty(0, object), np.empty(0, object), np.empty(0, bool)

    def _cover(self, low: int, high: int) -> None:
        """Grow the tables to hold the thousandths low..high."""
        low, high = min(low, self.low), max(high, self.low + len(self.table) - 1)
        if low == self.low and high < self.low + len(self.table):
            return
        at = slice(self.low - low, self.low - low + len(self.table))
        table, comma, made = np.empty(high - low + 1, object), np.empty(high - low + 1, object), np.zeros(high - low + 1, bool)
        table[at], comma[at], made[at] = self.table, self.comma, self.made
        self.low, self.table, self.comma, self.made = low, table, comma, made

    def rows(self, socs: np.ndarray) -> np.ndarray:
        """The texts of [T, N] `socs` (in %) rounded to 0.001 as list items (IntTexts.rows); one that rounds
        to -0.0 is 0.0."""
        counts = np.rint(socs * 1000).astype(np.int64)
        self._cover(int(counts.min()), int(counts.max()))
        at = counts - self.low
        if not self.made[at].all():
            new = np.unique(at[~self.made[at]])
            texts = _float_texts(((new + self.low) / 1000).tolist())
            self.table[new], self.comma[new], self.made[new] = texts, ["," + t for t in texts], True
        return _items(self.table, self.comma, at)


def _spans(lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, list, list]:
    """Ranges lo[k]:hi[k] of a buffer gathered one after the other (empty where hi < lo): the
    gather's index, and each range's start and end in it."""
    lengths = np.maximum(hi - lo, 0)
    ends = np.cumsum(lengths)
    starts = ends - lengths
    index = np.repeat(lo - starts, lengths) + np.arange(int(ends[-1]) if len(ends) else 0)
    return index, starts.tolist(), ends.tolist()


class MessageTexts:
    """Builds the recorder's messages on one floor: cells as (x, y), task ids or null, SOC to 0.001 %."""

    def __init__(self, xy: np.ndarray):
        self.xy = xy
        self.ints = IntTexts()
        self.socs = SocTexts()
        # From the columns: xy.tolist() would make a list per cell for the garbage collector to track.
        self.cells = np.array([f"[{x},{y}]" for x, y in zip(xy[:, 0].tolist(), xy[:, 1].tolist())], object)

    def robots(self, steps: np.ndarray, cells: np.ndarray, socs: np.ndarray, state: np.ndarray, task: np.ndarray,
               repeats: np.ndarray) -> list[bytes]:
        """/robots at each of `steps`: row k of the [T, N] columns `cells` and `socs` (in %); the state codes
        and task ids change only at events, so `state` and `task` [B, N] hold each of B blocks of steps,
        block b covering `repeats[b]` steps.

        The texts are laid out as one table of pieces, a message a row, and joined at once: a
        list per step would be a container the garbage collector tracks, and thousands of
        them alive at a time make it sweep the whole heap often.
        """
        n = cells.shape[1]
        xy = self.xy[cells]
        # Each block's end: its state and task columns, joined the same way.
        ends = np.empty((len(state), 2 * n + 3), object)
        ends[:, 0], ends[:, n + 1], ends[:, 2 * n + 2] = '],"state":[', '],"task":[', "]}\n"
        ends[:, 1:n + 1] = _items(_STATE_TEXT, _STATE_COMMA, state)
        ends[:, n + 2:2 * n + 2] = self.ints.rows(task)
        ends = np.array("".join(ends.ravel().tolist()).split("\n")[:-1], object)
        pieces = np.empty((len(steps), 3 * n + 7), object)
        pieces[:, 0], pieces[:, 1], pieces[:, 2] = '{"t":', self.ints.of(steps), ',"x":['
        pieces[:, 3:n + 3] = self.ints.rows(xy[..., 0])
        pieces[:, n + 3] = '],"y":['
        pieces[:, n + 4:2 * n + 4] = self.ints.rows(xy[..., 1])
        pieces[:, 2 * n + 4] = '],"soc":['
        pieces[:, 2 * n + 5:3 * n + 5] = self.socs.rows(socs)
        pieces[:, 3 * n + 5], pieces[:, 3 * n + 6] = np.repeat(ends, repeats), "\n"
        return "".join(pieces.ravel().tolist()).encode().split(b"\n")[:-1]

    def tasks_events(self, rows: np.ndarray, origin: np.ndarray, dest: np.ndarray) -> list[bytes]:
        """/tasks of the event log's task rows; `origin`, `dest` each task's cells."""
        tasks = rows["task"]
        o, d = self.cells[origin[tasks]].tolist(), self.cells[dest[tasks]].tolist()
        robots = self.ints.of(rows["robot"]).tolist()
        return [f'{{"t":{t},"task":{k},"event":{_EVENT_TEXT[e]},"robot":{r},"origin":{a},"dest":{b}}}'.encode()
                for t, k, e, r, a, b in zip(rows["t"].tolist(), tasks.tolist(), rows["kind"].tolist(), robots, o, d)]

    def plans(self, rows: np.ndarray, ints: np.ndarray) -> list[bytes]:
        """/plans of the event log's plan rows; each leg's cells are `ints[lo:hi]`."""
        index, starts, ends = _spans(rows["lo"], rows["hi"])
        cells, join = self.cells[ints[index]].tolist(), ",".join
        return [f'{{"t":{t},"robot":{r},"leg":{_LEG_TEXT[s]},"path":[{join(cells[a:b])}]}}'.encode()
                for t, r, s, a, b in zip(rows["t"].tolist(), rows["robot"].tolist(), rows["state"].tolist(), starts, ends)]

    def decisions(self, rows: np.ndarray, ints: np.ndarray, floats: np.ndarray) -> list[bytes]:
        """/decisions of the event log's decision rows: the LA is `ints[lo:hi]`, the probabilities
        `floats[plo:phi]` (null when phi < plo)."""
        index, la_starts, la_ends = _spans(rows["lo"], rows["hi"])
        la = self.ints.of(ints[index]).tolist()
        index, p_starts, p_ends = _spans(rows["plo"], rows["phi"])
        probs, join = _float_texts(floats[index].tolist()), ",".join
        probs = ["null" if phi < plo else f"[{join(probs[a:b])}]"
                 for plo, phi, a, b in zip(rows["plo"].tolist(), rows["phi"].tolist(), p_starts, p_ends)]
        figures = (_float_texts(rows[f].tolist()) for f in ("trto", "ttgt", "penalty", "cost"))
        return [f'{{"t":{t},"la":[{join(la[a:b])}],"action":{s},"task":{k},"robot":{r},"trto":{c0},'
                f'"ttgt":{c1},"penalty":{c2},"cost":{c3},"probs":{p}}}'.encode()
                for t, s, k, r, a, b, c0, c1, c2, c3, p in zip(
                    *(rows[f].tolist() for f in ("t", "action", "task", "robot")), la_starts, la_ends, *figures, probs)]
