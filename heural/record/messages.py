"""The JSON text of an episode's messages, built in bulk from the event log's rows and the robots' columns.

`EpisodeWriter`'s per-message methods encode a dict with json; the recorder has thousands of
messages of a few fixed shapes, so it writes each shape's text from its columns: a look-up
of each value's text (`Texts`, made once per distinct value), one f-string per message. The
text is the one json writes for the same message (the keys in the same order, no spaces,
floats as repr, -1 robots and tasks as null), so a file reads back the same either way.
"""

import json

import numpy as np

from heural.record.schema import ROBOT_STATES
from heural.sim.events import TASK_EVENTS
from heural.sim.fleet import STATE_NAMES

_encode = json.JSONEncoder(separators=(",", ":")).encode
_STATE_TEXT = np.array([json.dumps(name) for name in ROBOT_STATES], object)
_EVENT_TEXT = [json.dumps(name) for name in TASK_EVENTS]
_LEG_TEXT = [json.dumps(name) for name in STATE_NAMES]


def _float_texts(values) -> list[str]:
    """json's text of each float: its repr, or json's word for a value that is not finite."""
    return [repr(v) if v - v == 0 else _encode(v) for v in values]


def _float_text(value: float) -> str:
    return _float_texts([value])[0]


class Texts(dict):
    """The JSON text of each value seen so far: a column's values repeat from step to step."""

    def __init__(self, encode):
        super().__init__()
        self._encode = encode

    def __missing__(self, value) -> str:
        text = self[value] = self._encode(value)
        return text

    def of(self, values: np.ndarray) -> list:
        """The text of every entry of `values`, as nested lists of its shape."""
        distinct, where = np.unique(values, return_inverse=True)
        table = np.array([self[v] for v in distinct.tolist()], object)
        return table[where.reshape(values.shape)].tolist()


def _task_text(task: int) -> str:
    return "null" if task < 0 else str(task)


class MessageTexts:
    """Builds the recorder's messages on one floor: cells as (x, y), task ids or null, SOC to 0.001 %."""

    def __init__(self, xy: np.ndarray):
        self.xy = xy
        self.numbers = Texts(_encode)
        self.socs = Texts(_float_text)
        self.tasks = Texts(_task_text)
        self.cells = np.array([f"[{x},{y}]" for x, y in xy.tolist()], object)

    def robots(self, steps: np.ndarray, cells: np.ndarray, socs: np.ndarray, state: np.ndarray,
               task: np.ndarray) -> list[bytes]:
        """/robots at each of `steps`: row k of the [T, N] columns (cells, SOC in %, state codes, task ids)."""
        join = ",".join
        xy = self.xy[cells]
        # + 0.0: a SOC that rounds to -0.0 is written 0.0.
        columns = (self.numbers.of(xy[..., 0]), self.numbers.of(xy[..., 1]), self.socs.of(np.round(socs, 3) + 0.0),
                   _STATE_TEXT[state].tolist(), self.tasks.of(task))
        return [f'{{"t":{t},"x":[{join(x)}],"y":[{join(y)}],"soc":[{join(s)}],"state":[{join(q)}],'
                f'"task":[{join(k)}]}}'.encode() for t, x, y, s, q, k in zip(steps.tolist(), *columns)]

    def tasks_events(self, rows: np.ndarray, origin: np.ndarray, dest: np.ndarray) -> list[bytes]:
        """/tasks of the event log's task rows; `origin`, `dest` each task's cells."""
        tasks = rows["task"]
        o, d = self.cells[origin[tasks]].tolist(), self.cells[dest[tasks]].tolist()
        robots = [_task_text(r) for r in rows["robot"].tolist()]
        return [f'{{"t":{t},"task":{k},"event":{_EVENT_TEXT[e]},"robot":{r},"origin":{a},"dest":{b}}}'.encode()
                for t, k, e, r, a, b in zip(rows["t"].tolist(), tasks.tolist(), rows["kind"].tolist(), robots, o, d)]

    def plans(self, rows: np.ndarray, ints: np.ndarray) -> list[bytes]:
        """/plans of the event log's plan rows; each leg's cells are `ints[lo:hi]`."""
        cells, join = self.cells[ints].tolist(), ",".join
        return [f'{{"t":{t},"robot":{r},"leg":{_LEG_TEXT[s]},"path":[{join(cells[lo:hi])}]}}'.encode()
                for t, r, s, lo, hi in zip(*(rows[f].tolist() for f in ("t", "robot", "state", "lo", "hi")))]

    def decisions(self, rows: np.ndarray, ints: np.ndarray, floats: np.ndarray) -> list[bytes]:
        """/decisions of the event log's decision rows: the LA is `ints[lo:hi]`, the probabilities
        `floats[plo:phi]` (null when phi < plo)."""
        la, probs, join = [str(i) for i in ints.tolist()], _float_texts(floats.tolist()), ",".join
        figures = zip(*(_float_texts(rows[f].tolist()) for f in ("trto", "ttgt", "penalty", "cost")))
        return [f'{{"t":{t},"la":[{join(la[lo:hi])}],"action":{a},"task":{k},"robot":{r},"trto":{c[0]},'
                f'"ttgt":{c[1]},"penalty":{c[2]},"cost":{c[3]},'
                f'"probs":{"null" if phi < plo else "[" + join(probs[plo:phi]) + "]"}}}'.encode()
                for t, a, k, r, lo, hi, plo, phi, c in zip(
                    *(rows[f].tolist() for f in ("t", "action", "task", "robot", "lo", "hi", "plo", "phi")), figures)]
