"""The look-ahead (LA) queue (docs/model.md, The look-ahead).

Arrived tasks wait in a FIFO buffer; the LA holds up to K of them in order of entry, each
with its `t_stamp` (the step it entered). The policy always sees K slots: when the LA holds
fewer than K real tasks and the buffer is empty, the free slots are copies of the task that
has been in the LA longest (the paper's rule). Choosing a copy chooses that task, and all
its copies go with it.

Tasks arrive in id order (a dataset is sorted by t_gen) and leave the buffer in the same
order, so the buffer is always the id range [`head`, `tail`): the whole queue is two
integers and two short lists, cheap to copy and to save.
"""

from dataclasses import dataclass, field


@dataclass
class LookAhead:
    """The K-slot look-ahead and the buffer [head, tail) feeding it."""

    k: int
    tasks: list[int] = field(default_factory=list)
    stamps: list[int] = field(default_factory=list)
    head: int = 0
    tail: int = 0

    def arrive(self, n: int) -> range:
        """Tasks up to id `n` (exclusive) have arrived; returns the ids that just did."""
        arrived = range(self.tail, n)
        self.tail = max(self.tail, n)
        return arrived

    def fill(self, now: int) -> range:
        """Move tasks from the buffer into free LA places; returns the tasks that entered."""
        entered = range(self.head, min(self.tail, self.head + self.k - len(self.tasks)))
        for task in entered:
            self.tasks.append(task)
            self.stamps.append(now)
        self.head = entered.stop
        return entered

    def slots(self) -> list[int]:
        """The K task ids the policy chooses from, padded with copies of the oldest LA task."""
        if not self.tasks:
            return []
        return self.tasks + [self.tasks[0]] * (self.k - len(self.tasks))

    def slot_stamps(self) -> list[int]:
        """t_stamp of each slot of `slots()`."""
        if not self.stamps:
            return []
        return self.stamps + [self.stamps[0]] * (self.k - len(self.stamps))

    def take(self, slot: int) -> tuple[int, int]:
        """Remove the task in `slot` (and so all its copies); returns (task, t_stamp)."""
        if not 0 <= slot < (self.k if self.tasks else 0):
            raise IndexError(f"LA slot {slot} outside 0..{(self.k if self.tasks else 0) - 1}")
        i = slot if slot < len(self.tasks) else 0
        return self.tasks.pop(i), self.stamps.pop(i)

    def __len__(self) -> int:
        return len(self.tasks)

    @property
    def pending(self) -> int:
        """Tasks that arrived and were not yet chosen (LA and buffer)."""
        return len(self.tasks) + self.tail - self.head

    def copy(self) -> "LookAhead":
        return LookAhead(self.k, list(self.tasks), list(self.stamps), self.head, self.tail)
