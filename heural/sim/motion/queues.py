"""The goal and dock queues that A* and PIBT share (docs/model.md, The planners; The battery and the docks).

- **Goal queues.** A goal cell is a place to stop that only one robot can have: robots that
  find it taken queue for it, and a robot may head there only when nobody queues before it,
  so that none is starved by robots that happen to try at a better moment. When the cell is
  given up, the first robot queued for it is woken.
- **Dock queues.** Robots go to a dock in the order they booked it: only the head of a
  dock's queue heads there. By the `queue` dock rule the others wait where they stand until
  it has charged; by the `reserve` rule (heural.sim.rules.battery, DOCK_RULES) the robot next
  after the head heads at once for the dock's approach, a free cell beside the dock, and waits
  there, so that it steps on as soon as the head has charged and left (`dock_goal`). Only that
  one robot a dock heads for its approach, so robots in line never push each other off it.

Each queue is a linked list through per-robot arrays: a robot queues for one goal and one dock
at a time, so `goal_next[j]` / `dock_next[j]` is the robot after it. Each cell keeps the first
robot queued for it (one int32 a cell: the one array as large as the floor, which every fork
copies), each dock its first and last. Asking who is first and leaving are O(1); joining a
goal's queue walks it, a goal's queue being a few robots long. There is no container per
queue, so a compiled core can keep them as they are.

`Queuing` is what the two motions (heural.sim.motion.traffic, heural.sim.motion.stepwise) share over the
queues: waking a robot, joining and leaving a dock's queue.
"""

import numpy as np
from numba import njit

from heural.sim.episode import schedule
from heural.sim.episode.parts import Part

NONE = -1


class Queues(Part):
    """The goal queue of every cell and the queue of every dock, as linked lists (module docstring)."""

    ARRAYS = ("goal_first", "goal_next", "goal_of", "dock_first", "dock_last", "dock_next")

    def __init__(self, n_robots: int, n_cells: int, n_docks: int):
        self.goal_first = np.full(n_cells, NONE, dtype=np.int32)
        for name, size in (("goal_next", n_robots), ("goal_of", n_robots), ("dock_first", n_docks),
                           ("dock_last", n_docks), ("dock_next", n_robots)):
            setattr(self, name, np.full(size, NONE, dtype=np.int64))

    # ----------------------------------------------------------------- goal queues
    def first_for(self, cell: int) -> int:
        """The first robot queued for `cell`, or NONE."""
        return int(self.goal_first[cell])

    def queue_for(self, cell: int, j: int) -> None:
        """Robot j queues for `cell`, at the end, unless it already does."""
        queued = queue_for(self.goal_first, self.goal_next, self.goal_of, cell, j)
        if queued != NONE:
            raise RuntimeError(f"robot {j} queues for cell {queued} and cannot queue for cell {cell} as well")

    def claim(self, cell: int) -> int:
        """The first robot queued for `cell` heads there: it leaves the queue; returns the next one, or NONE."""
        return int(claim(self.goal_first, self.goal_next, self.goal_of, cell))

    def waiting_for(self, cell: int) -> list[int]:
        """The robots queued for `cell`, first first (what a test or a debugger reads)."""
        out, j = [], int(self.goal_first[cell])
        while j != NONE:
            out.append(j)
            j = int(self.goal_next[j])
        return out

    # ----------------------------------------------------------------- dock queues
    def first_at_dock(self, k: int) -> int:
        """The head of dock k's queue (the robot charging there, or the next to head there), or NONE."""
        return int(self.dock_first[k])

    def join_dock(self, k: int, j: int) -> None:
        """Robot j, having booked dock k, queues for it at the end."""
        join_dock(self.dock_first, self.dock_last, self.dock_next, k, j)

    def leave_dock(self, k: int) -> int:
        """The head of dock k's queue has charged and leaves it; returns the next robot in it, or NONE."""
        return int(leave_dock(self.dock_first, self.dock_last, self.dock_next, k))


def approaches(setup) -> np.ndarray:
    """Each dock's approach cell by the `reserve` dock rule (none by `queue`, or without charging), which
    the motions keep as the run's (read-only, shared by forks, derived again on a restore): the
    dock's free neighbour with the most free neighbours of its own (then the lowest cell), so that a
    robot waiting there leaves the most room to pass it; a dock's neighbour that is a dock is left out."""
    p, layout = setup.params, setup.layout
    if not (p.charging and p.battery.reserves):
        return np.empty(0, dtype=np.int64)
    neighbors, docks = layout.grid.neighbors, np.asarray(layout.docks, dtype=np.int64)
    degree = (neighbors >= 0).sum(axis=1)
    out = np.empty(len(docks), dtype=np.int64)
    for k, dock in enumerate(docks.tolist()):
        near = [int(c) for c in neighbors[dock] if c >= 0 and c not in docks]
        if not near:
            raise ValueError(f"dock {k} has no free neighbour that is not a dock: the reserve rule has no approach")
        out[k] = min(near, key=lambda c: (-degree[c], c))
    return out


class Queuing(Part):
    """The queue rules both motions share, over their `queues`, `fleet` and `schedule`."""

    def wake(self, j: int, t: int) -> None:
        """Let waiting robot j try its leg again at step t (NONE: nobody; a robot on its way aside tries on arrival)."""
        wake(self.fleet.waiting, self.schedule.due, j, t)

    def join_dock(self, k: int, j: int) -> None:
        """Robot j queues for dock k (it heads there when it is the queue's head)."""
        self.queues.join_dock(k, j)

    def leave_dock(self, k: int) -> int:
        """The head of dock k's queue has charged and leaves it; returns the next robot in it, or NONE."""
        return self.queues.leave_dock(k)


@njit(cache=True)
def queue_for(goal_first, goal_next, goal_of, cell, j):
    """Robot j queues for `cell` at the end, unless it already does; returns NONE, or the other cell
    it queues for (and then it does not queue)."""
    queued = goal_of[j]
    if queued == cell:
        return NONE
    if queued != NONE:
        return queued
    last = goal_first[cell]
    if last == NONE:
        goal_first[cell] = j
    else:
        while goal_next[last] != NONE:
            last = goal_next[last]
        goal_next[last] = j
    goal_of[j] = cell
    return NONE


@njit(cache=True)
def claim(goal_first, goal_next, goal_of, cell):
    """The first robot queued for `cell` heads there and leaves the queue; returns the next one, or NONE."""
    j = goal_first[cell]
    if j == NONE:
        return NONE
    nxt = goal_next[j]
    goal_first[cell], goal_next[j], goal_of[j] = nxt, NONE, NONE
    return nxt


@njit(cache=True)
def join_dock(dock_first, dock_last, dock_next, k, j):
    """Robot j, having booked dock k, queues for it at the end."""
    last = dock_last[k]
    if last == NONE:
        dock_first[k] = j
    else:
        dock_next[last] = j
    dock_last[k] = j


@njit(cache=True)
def leave_dock(dock_first, dock_last, dock_next, k):
    """The head of dock k's queue has charged and leaves it; returns the next robot in it, or NONE."""
    j = dock_first[k]
    nxt = dock_next[j]
    dock_first[k], dock_next[j] = nxt, NONE
    if nxt == NONE:
        dock_last[k] = NONE
    return nxt


@njit(cache=True)
def dock_goal(dock_first, dock_next, approach, waiting, due, k, j, cell, dock, t):
    """Where robot j, booked on dock k (on cell `dock`), heads at step t, or NONE: it waits where it stands.

    The head of the dock's queue heads for the dock, and the robot next after it is woken to head
    for the dock's approach (`reserve` only: `approach` is empty by the `queue` rule); the next
    robot heads for the approach unless it stands there already."""
    head = dock_first[k]
    if head == j:
        if approach.shape[0]:
            wake(waiting, due, dock_next[j], t)
        return dock
    if approach.shape[0] and dock_next[head] == j and cell != approach[k]:
        return approach[k]
    return NONE


@njit(cache=True)
def wake(waiting, due, j, t):
    """Waiting robot j tries its leg again at step t (NONE: nobody; a robot not waiting tries on arrival)."""
    if j != NONE and waiting[j]:
        schedule.at(due, t, j)
