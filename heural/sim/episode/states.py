"""What a robot is doing (`RobotState`), and the same codes as plain ints for the simulator's loops.

The fleet (heural.sim.episode.fleet) keeps each robot's state as one of these codes, which the
MCAP record names by their lower-case names; compiled code compares the plain ints. `violations`
checks the fleet's fields against their legal combinations, outside a call into the simulator:

    state       waiting  leg   intent                          task
    IDLE        no       no    none                            none
    TO_ORIGIN   no       yes   none, or (TO_ORIGIN, origin)    yes
    TO_ORIGIN   yes      no    (TO_ORIGIN, origin)             yes
    TO_DEST     as TO_ORIGIN, intent (TO_DEST, destination)
    TO_DOCK     no       yes   none, or (TO_DOCK, dock)        none
    TO_DOCK     yes      no    (TO_DOCK, dock)                 none
    CHARGING    no       no    none                            none
    ASIDE       no       yes   none (task none), or the leg it resumes afterwards
    STRANDED    no       no    as ASIDE
An intent on a leg says the leg was cut where the robot's charge runs out (or short of it,
heural.planning.reservation.last_stop): its goal is still ahead.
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
    # Ran flat where it stood (SOC 0): a fixed obstacle until its rescue (heural.sim.rules.battery).
    STRANDED = 6

    @property
    def label(self) -> str:
        return self.name.lower()


STATE_NAMES = tuple(s.label for s in RobotState)
# Plain ints for the simulator's hot loop: comparing a numpy integer with an enum member is slow.
IDLE, TO_ORIGIN, TO_DEST, TO_DOCK, CHARGING, ASIDE, STRANDED = (int(s) for s in RobotState)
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
            TO_ORIGIN: leg != waiting and (intent != NONE or not waiting) and task != NONE,
            TO_DEST: leg != waiting and (intent != NONE or not waiting) and task != NONE,
            TO_DOCK: leg != waiting and (intent != NONE or not waiting) and task == NONE,
            CHARGING: not waiting and not leg and intent == NONE and task == NONE,
            ASIDE: not waiting and leg and (task == NONE) == (intent in (NONE, TO_DOCK)),
            STRANDED: not waiting and not leg and (task == NONE) == (intent in (NONE, TO_DOCK)),
        }[st]
        # A waiting robot's intent, and that of a leg cut where its charge ran out, is its own state's leg.
        if ok and st in (TO_ORIGIN, TO_DEST, TO_DOCK) and intent != NONE and intent != st:
            ok = False
        if not ok:
            out.append(f"robot {j}: state {st.label}, waiting {waiting}, leg {leg}, "
                       f"intent {intent}, task {task}")
    return out
