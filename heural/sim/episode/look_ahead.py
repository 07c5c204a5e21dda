"""The look-ahead (LA) queue (docs/model.md, The look-ahead).

Arrived tasks wait in a FIFO buffer; the LA holds up to K of them in order of entry, each
with its `t_stamp` (the step it entered). The policy always sees K slots: when the LA holds
fewer than K real tasks and the buffer is empty, the free slots are copies of the task that
has been in the LA longest (the paper's rule). Choosing a copy chooses that task, and all
its copies go with it.

Tasks arrive in id order (a dataset is sorted by t_gen) and leave the buffer in the same
order, so the buffer is always the id range [`head`, `tail`): the whole queue is two
integers, and the LA two arrays of K (`tasks`, `stamps`, the first `size` of them real), cheap
to copy and to save. The three numbers (`size`, `head`, `tail`) are one small array, `bounds`, so
that the compiled loop (heural.sim.episode.loop) moves them with this module's kernels.
"""

import numpy as np
from numba import njit

from heural.sim.episode import parts
from heural.sim.episode.parts import Part

NONE = -1
# Where `LookAhead.bounds` keeps its numbers, and the rows of `LookAhead.ints`.
SIZE, HEAD, TAIL = range(3)
TASKS, STAMPS = range(2)


class LookAhead(Part):
    """The K-slot look-ahead and the buffer [head, tail) feeding it."""

    # The LA's places are one block, its tasks and their stamps (heural.sim.episode.parts, ROWS).
    ARRAYS = ("ints", "bounds")
    ROWS = {"ints": ("tasks", "stamps")}

    def __init__(self, k: int, head: int = 0, tail: int = 0):
        self.k = k
        self.bounds = np.array([0, head, tail], dtype=np.int64)
        self.ints = np.full((2, k), NONE, dtype=np.int64)
        parts.set_rows(self)

    @property
    def size(self) -> int:
        """How many real tasks the LA holds."""
        return int(self.bounds[SIZE])

    @property
    def head(self) -> int:
        """The first task id in the buffer."""
        return int(self.bounds[HEAD])

    @property
    def tail(self) -> int:
        """One past the last task id that has arrived."""
        return int(self.bounds[TAIL])

    def arrive(self, n: int) -> range:
        """Tasks up to id `n` (exclusive) have arrived; returns the ids that just did."""
        return range(*arrive(self.bounds, n))

    def redrawn(self, tail: int) -> None:
        """The tasks behind the LA were redrawn (a fork that knows only the LA): those before `tail` have arrived."""
        self.bounds[TAIL] = tail

    def fill(self, now: int) -> range:
        """Move tasks from the buffer into free LA places; returns the tasks that entered."""
        return range(*fill(self.tasks, self.stamps, self.bounds, now))

    def entered(self) -> np.ndarray:
        """The LA's real tasks, in order of entry (a view: valid until the LA changes)."""
        return self.tasks[:self.size]

    def entry_stamps(self) -> np.ndarray:
        """t_stamp of each of `entered()` (a view, as that)."""
        return self.stamps[:self.size]

    def slots(self) -> np.ndarray:
        """int64 [K]: the task ids the policy chooses from, padded with copies of the oldest LA task
        (empty while the LA is)."""
        return padded(self.tasks, self.size) if self.size else self.tasks[:0]

    def slot_stamps(self) -> np.ndarray:
        """int64 [K]: t_stamp of each slot of `slots()`."""
        return padded(self.stamps, self.size) if self.size else self.stamps[:0]

    def check(self, slot: int) -> None:
        """Raise IndexError unless `slot` is one of the K slots of a decision (there are none while the LA is empty)."""
        if not 0 <= slot < (self.k if self.size else 0):
            raise IndexError(f"LA slot {slot} outside 0..{(self.k if self.size else 0) - 1}")

    def __len__(self) -> int:
        return self.size

    @property
    def pending(self) -> int:
        """Tasks that arrived and were not yet chosen (LA and buffer)."""
        return self.size + self.tail - self.head


@njit(cache=True)
def padded(row, size):
    """The K slots a policy sees of `row` (the LA's tasks or their stamps, `size` of them real): the real
    ones in order of entry, then copies of the first, the oldest."""
    out = np.empty(row.shape[0], dtype=np.int64)
    for i in range(row.shape[0]):
        out[i] = row[i] if i < size else row[0]
    return out


@njit(cache=True)
def arrive(bounds, n):
    """Tasks up to id `n` (exclusive) have arrived: (first, stop) of the ids that just did."""
    first = bounds[TAIL]
    bounds[TAIL] = max(first, n)
    return first, max(first, n)


@njit(cache=True)
def fill(tasks, stamps, bounds, now):
    """Move tasks from the buffer into free LA places, stamped `now`: (first, stop) of the ids that entered."""
    size, head = bounds[SIZE], bounds[HEAD]
    stop = min(bounds[TAIL], head + tasks.shape[0] - size)
    for task in range(head, stop):
        tasks[size], stamps[size] = task, now
        size += 1
    bounds[SIZE], bounds[HEAD] = size, stop
    return head, stop


@njit(cache=True)
def take(ints, bounds, slot):
    """The task in `slot` leaves (a copy of slot 0 is slot 0's task): those entered after it move up a
    place, so the LA stays in order of entry; returns (task, t_stamp) of the one that left."""
    tasks, stamps, size = ints[TASKS], ints[STAMPS], bounds[SIZE]
    i = slot if slot < size else 0
    taken = (tasks[i], stamps[i])
    for k in range(i, size - 1):
        tasks[k], stamps[k] = tasks[k + 1], stamps[k + 1]
    bounds[SIZE] = size - 1
    return taken
