"""When each robot next needs the simulator's attention: the end of a leg or a charge, or a retry.

A robot has at most one pending event: scheduling a new one replaces the old (the heap keeps
stale entries, told apart by a version, and skips them). Events are handled in order of
time, then robot id. `due` is the whole state; the heap is rebuilt from it on a fork or a
restore (`rebuild`), which keeps that order.
"""

import heapq

import numpy as np

from heural.sim.episode.parts import Part

NONE = -1


class Schedule(Part):
    """Each robot's next event time (`due`, NONE for none) and a heap over them."""

    ARRAYS = ("due",)

    def __init__(self, n: int):
        self.due = np.full(n, NONE, dtype=np.int64)
        self.rebuild()

    def rebuild(self) -> None:
        """The heap of the events `due` holds, every version afresh."""
        self._version = [0] * len(self.due)
        self._heap = [(t, j, 0) for j, t in enumerate(self.due.tolist()) if t != NONE]
        heapq.heapify(self._heap)

    def at(self, t: int, j: int) -> None:
        """Robot j's next event is at step t (replacing any other)."""
        self._version[j] += 1
        self.due[j] = t
        heapq.heappush(self._heap, (t, j, self._version[j]))

    def pop(self, now: int) -> int:
        """The robot whose event is next, if it is due by `now`; NONE otherwise."""
        heap = self._heap
        while heap and heap[0][0] <= now:
            _, j, version = heapq.heappop(heap)
            if version == self._version[j]:
                self.due[j] = NONE
                return j
        return NONE

    def next_time(self) -> int:
        """The step of the next pending event, NONE if there is none."""
        heap = self._heap
        while heap and heap[0][2] != self._version[heap[0][1]]:
            heapq.heappop(heap)
        return heap[0][0] if heap else NONE
