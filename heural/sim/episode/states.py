"""What a robot is doing (`RobotState`), and the same codes as plain ints for the simulator's loops.

The fleet (heural.sim.episode.fleet) keeps each robot's state as one of these codes, which the
MCAP record names by their lower-case names; compiled code compares the plain ints. `violations`
checks the fleet's fields against the legal combinations its docstring tables.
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
NONE = -1


def violations(fleet) -> list[str]:
    """The robots whose fields break the fleet's table of legal combinations (heural.sim.episode.fleet), one line each."""
    out = []
    for j in range(fleet.n):
        st, waiting, leg = RobotState(fleet.state[j]), bool(fleet.waiting[j]), bool(fleet.leg_len[j])
        intent, task = int(fleet.intent_state[j]), int(fleet.task[j])
        ok = {
            IDLE: not waiting and not leg and intent == NONE and task == NONE,
            TO_ORIGIN: leg != waiting and (intent == NONE) != waiting and task != NONE,
            TO_DEST: leg != waiting and (intent == NONE) != waiting and task != NONE,
            TO_DOCK: leg != waiting and (intent == NONE) != waiting and task == NONE,
            CHARGING: not waiting and not leg and intent == NONE and task == NONE,
            ASIDE: not waiting and leg and (task == NONE) == (intent in (NONE, TO_DOCK)),
        }[st]
        if ok and waiting and intent != st:
            ok = False
        if not ok:
            out.append(f"robot {j}: state {st.label}, waiting {waiting}, leg {leg}, "
                       f"intent {intent}, task {task}")
    return out
