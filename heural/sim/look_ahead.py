"""The look-ahead (LA) queue of SPEC section 4.

Arrived tasks wait in a FIFO buffer; the LA holds up to K of them in order of entry,
each with its `t_stamp` (the step it entered). The policy always sees K slots: when the
LA holds fewer than K real tasks and the buffer is empty, the free slots are copies of
the task that has been in the LA longest (the paper's rule). Choosing a copy chooses that
task, and all its copies go with it.
"""

from collections import deque


class LookAhead:
    """The FIFO buffer and the K-slot look-ahead fed from it."""

    def __init__(self, k: int):
        self.k = k
        self.buffer: deque[int] = deque()
        self.tasks: list[int] = []
        self.t_stamp: dict[int, int] = {}

    def arrive(self, task: int) -> None:
        self.buffer.append(task)

    def fill(self, now: int) -> list[int]:
        """Move tasks from the buffer into free LA places; returns the tasks that entered."""
        entered = []
        while len(self.tasks) < self.k and self.buffer:
            task = self.buffer.popleft()
            self.tasks.append(task)
            self.t_stamp[task] = now
            entered.append(task)
        return entered

    def slots(self) -> list[int]:
        """The K task ids the policy chooses from, padded with copies of the oldest LA task."""
        if not self.tasks:
            return []
        return self.tasks + [self.tasks[0]] * (self.k - len(self.tasks))

    def take(self, slot: int) -> tuple[int, int]:
        """Remove the task in `slot` (and so all its copies); returns (task, t_stamp)."""
        slots = self.slots()
        if not 0 <= slot < len(slots):
            raise IndexError(f"LA slot {slot} outside 0..{len(slots) - 1}")
        task = slots[slot]
        self.tasks.remove(task)
        return task, self.t_stamp.pop(task)

    def __len__(self) -> int:
        return len(self.tasks)

    @property
    def pending(self) -> int:
        """Tasks that arrived and were not yet chosen (LA and buffer)."""
        return len(self.tasks) + len(self.buffer)
