"""When each robot next needs the simulator's attention: the end of a leg or a charge, or a retry.

A robot has at most one pending event: scheduling a new one replaces the old. Events are
handled in order of time, then robot id. `due` is the whole state, and the next event is
found by a scan of it (a fleet is tens of robots, and the scan runs compiled), so a fork or a
restore has nothing to rebuild and compiled code schedules by writing one number (`at`).
"""

import numpy as np
from numba import njit

from heural.sim.episode.parts import Part

NONE = -1


class Schedule(Part):
    """Each robot's next event time (`due`, NONE for none)."""

    ARRAYS = ("due",)

    def __init__(self, n: int):
        self.due = np.full(n, NONE, dtype=np.int64)

    def at(self, t: int, j: int) -> None:
        """Robot j's next event is at step t (replacing any other)."""
        at(self.due, t, j)

    def pop(self, now: int) -> int:
        """The robot whose event is next, if it is due by `now`; NONE otherwise."""
        return int(pop(self.due, now))

    def next_time(self) -> int:
        """The step of the next pending event, NONE if there is none."""
        return int(next_time(self.due))


@njit(cache=True)
def at(due, t, j):
    """Robot j's next event is at step t, replacing any other."""
    due[j] = t


@njit(cache=True)
def pop(due, now):
    """The robot with the earliest event (then the lowest id), if due by `now`: its event is taken off."""
    j = first(due)
    if j == NONE or due[j] > now:
        return NONE
    due[j] = NONE
    return j


@njit(cache=True)
def first(due):
    """The robot with the earliest pending event, the lowest id on a tie; NONE if none is pending."""
    best = NONE
    for j in range(due.shape[0]):
        if due[j] != NONE and (best == NONE or due[j] < due[best]):
            best = j
    return best


@njit(cache=True)
def next_time(due):
    """The step of the next pending event, NONE if there is none."""
    j = first(due)
    return NONE if j == NONE else due[j]
