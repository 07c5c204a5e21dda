"""What a robot is doing (`RobotState`), and the same codes as plain ints for the simulator's loops.

The fleet (heural.sim.episode.fleet) keeps each robot's state as one of these codes, which the
MCAP record names by their lower-case names; compiled code compares the plain ints.
"""

from enum import IntEnum


class RobotState(IntEnum):
    """What a robot is doing; the lower-case names are the MCAP record's `state` values."""

    IDLE = 0
    TO_ORIGIN = 1
    TO_DEST = 2
    TO_DOCK = 3
    CHARGING = 4
    ASIDE = 5

    @property
    def label(self) -> str:
        return self.name.lower()


STATE_NAMES = tuple(s.label for s in RobotState)
# Plain ints for the simulator's hot loop: comparing a numpy integer with an enum member is slow.
IDLE, TO_ORIGIN, TO_DEST, TO_DOCK, CHARGING, ASIDE = (int(s) for s in RobotState)
TASK_LEGS = (TO_ORIGIN, TO_DEST)
