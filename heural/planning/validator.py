"""An independent check of a recorded episode: it trusts nothing but the trace.

`validate_trace` looks only at where every robot stands at every step, and
`validate_episode` at what an MCAP recording says happened (docs/model.md, The MCAP record schema). Neither
shares code with the planner or the simulator, so a bug there cannot hide itself here.
"""

import numpy as np


class InvalidTrace(AssertionError):
    """A trace breaks a rule; the message lists the first violations."""


def validate_trace(positions: np.ndarray, passable: np.ndarray) -> list[str]:
    """Rule violations in `positions` (int [T, N, 2], (x, y) of robot n at step t) on the grid `passable`.

    Every cell must be in range and passable, every step a wait or a 4-neighbour move, no two
    robots on one cell at one step (vertex conflict) and no two robots swapping cells
    between two steps (edge conflict).
    """
    pos = np.asarray(positions, dtype=np.int64)
    height, width = passable.shape
    errors = []
    x, y = pos[..., 0], pos[..., 1]
    inside = (x >= 0) & (x < width) & (y >= 0) & (y < height)
    for t, n in np.argwhere(~inside)[:5]:
        errors.append(f"step {t}: robot {n} at ({x[t, n]}, {y[t, n]}) is outside the map")
    free = np.zeros_like(inside)
    free[inside] = passable[y[inside], x[inside]]
    for t, n in np.argwhere(inside & ~free)[:5]:
        errors.append(f"step {t}: robot {n} at ({x[t, n]}, {y[t, n]}) is on a blocked cell")
    step = np.abs(np.diff(pos, axis=0)).sum(axis=2)
    for t, n in np.argwhere(step > 1)[:5]:
        errors.append(f"step {t}->{t + 1}: robot {n} jumps from {pos[t, n].tolist()} to {pos[t + 1, n].tolist()}")
    key = y * width + x
    for t in range(pos.shape[0]):
        cells, counts = np.unique(key[t], return_counts=True)
        for c in cells[counts > 1][:5]:
            who = np.flatnonzero(key[t] == c).tolist()
            errors.append(f"step {t}: robots {who} share cell ({c % width}, {c // width})")
        if t + 1 < pos.shape[0]:
            moved = np.flatnonzero(key[t] != key[t + 1])
            after = {int(key[t + 1, a]): int(a) for a in moved}
            for a in moved:
                b = after.get(int(key[t, a]))
                if b is not None and b > a and key[t + 1, a] == key[t, b]:
                    errors.append(f"step {t}->{t + 1}: robots {a} and {b} swap cells")
        if len(errors) > 20:
            break
    return errors


def _flat_moves(frames) -> list[str]:
    """Moves made from an empty battery: SOC 0 at step t, another cell at step t + 1. The record rounds
    SOC to 0.001 %, so an empty battery reads exactly 0."""
    moved = (frames.x[1:] != frames.x[:-1]) | (frames.y[1:] != frames.y[:-1])
    flat = np.argwhere(moved & (frames.soc[:-1] == 0))
    errors = [f"step {frames.t[k]}->{frames.t[k + 1]}: robot {n} moves from ({frames.x[k, n]}, {frames.y[k, n]}) "
              f"to ({frames.x[k + 1, n]}, {frames.y[k + 1, n]}) with SOC 0" for k, n in flat[:5]]
    if len(flat) > 5:
        errors.append(f"{len(flat)} moves with SOC 0 in all")
    return errors


def validate_episode(record, passable: np.ndarray, n_tasks: int | None = None) -> list[str]:
    """Rule violations in a loaded recording (heural.record.EpisodeRecord, its robots as columns).

    Besides the trace rules: steps are consecutive from 0; SOC stays in [0, 100], and a robot whose
    SOC is 0 does not move at the next step (a flat battery moves nothing); every task
    is picked once on its origin and delivered once on its destination, by the robot it was
    assigned to, after it was picked; the summary counts every task delivered.
    """
    errors = []
    frames = record.robots
    if not len(frames):
        return ["no /robots frames"]
    if not np.array_equal(frames.t, np.arange(len(frames))):
        errors.append("/robots steps are not 0, 1, 2, ... without gaps")
    errors += validate_trace(frames.xy, passable)
    soc = frames.soc
    if soc.size and (soc.min() < 0 or soc.max() > 100):
        errors.append(f"SOC leaves [0, 100]: min {soc.min()}, max {soc.max()}")
    errors += _flat_moves(frames)
    row = {t: k for k, t in enumerate(frames.t.tolist())}

    def at(t, robot):
        """Where `robot` stands at step t, or None if the trace does not say."""
        k = row.get(t)
        if k is None or robot is None or not 0 <= robot < frames.n:
            return None
        return int(frames.x[k, robot]), int(frames.y[k, robot])

    assigned, picked, delivered = {}, {}, {}
    for ev in record.tasks:
        task, kind = ev["task"], ev["event"]
        if kind == "assigned":
            if task in assigned:
                errors.append(f"task {task} assigned twice")
            assigned[task] = ev["robot"]
        elif kind in ("picked", "delivered"):
            seen = picked if kind == "picked" else delivered
            if task in seen:
                errors.append(f"task {task} {kind} twice")
            seen[task] = ev["t"]
            where = ev["origin"] if kind == "picked" else ev["dest"]
            if at(ev["t"], ev["robot"]) != tuple(where):
                errors.append(f"task {task} {kind} at step {ev['t']} but robot {ev['robot']} "
                              f"stands on {at(ev['t'], ev['robot'])}, not {where}")
            if assigned.get(task) != ev["robot"]:
                errors.append(f"task {task} {kind} by robot {ev['robot']}, assigned to {assigned.get(task)}")
    for task, t in delivered.items():
        if task not in picked or picked[task] > t:
            errors.append(f"task {task} delivered at step {t} before it was picked")
    expected = n_tasks if n_tasks is not None else len(assigned)
    if len(delivered) != expected:
        errors.append(f"{len(delivered)} tasks delivered, {expected} expected")
    if record.summary is None:
        errors.append("no /summary")
    elif record.summary.get("delivered") != len(delivered):
        errors.append(f"summary says {record.summary.get('delivered')} delivered, the trace {len(delivered)}")
    return errors
