"""LaCAM*'s swap for PIBT (heural.planning.pibt): two robots meeting head on before a dead end.

From LaCAM* (Okumura, "Improving LaCAM for Scalable Eventually Optimal Multi-Agent
Pathfinding", IJCAI 2023; its PIBT in Kei18/lacam3): the swap. When a robot must pass
another head on and the way ahead ends in a dead end before any junction, pushing cannot
help; the robot then backs off (candidates farthest from its goal first) and pulls the other
into the cell it leaves, until a junction lets them pass. Without it, PIBT parks two robots
nose to nose for ever at a dead-end station (sorting64's truck bays) or in a dead-end
aisle. Three departures from LaCAM*, for the lifelong setting: the swap is needed only when
the way ahead really ends (LaCAM* also swaps when the pusher's goal lies in the corridor,
which pays when robots stop on their goals for good; here it cost 10 % of the throughput on
the warehouse map); a parked robot ahead counts as wanting out, since it may go anywhere;
and a robot backing off prefers, among cells equally far from its goal, the one farthest
from its partner's goal, so that it leaves the partner's way instead of leading it on.

Checked for every robot PIBT moves, so the common case is decided first and cheaply: a swap
needs a corridor beyond the robot's best cell, and where that cell opens on a junction nothing
more is read.
"""

from numba import njit

# No robot there (a cell's occupant, a robot's partner).
NO_ROBOT = -1


@njit(cache=True)
def pull_partner(i, pos, occupied_next, nxt, tried, partner):
    """LaCAM*'s swap: robot i backed off (its first, reversed, candidate), so it pulls its partner
    into the cell it leaves, if the partner has not moved and nobody else takes that cell."""
    j = partner[i]
    if j != NO_ROBOT and tried[i] == 0 and nxt[j] == NO_ROBOT and occupied_next[pos[i]] == NO_ROBOT:
        occupied_next[pos[i]] = j
        nxt[j] = pos[i]


@njit(cache=True)
def swap_partner(i, neighbors, degree, rows, index, pos, goal, fixed, occupied_now, nxt, cand):
    """The robot that robot i should back off for and pull (LaCAM*'s is_swap_required_and_possible), or -1.

    Either the robot on i's best cell, if the two must swap and can; or (the "clear" case,
    as in push and swap) a neighbour that would have to swap with i one step on.
    """
    best = cand[i, 0]
    if best == pos[i] or _ways_on(pos[i], best, neighbors, degree, goal, fixed, occupied_now)[0] >= 2:
        # Both cases below need a corridor beyond `best` (_swap_required).
        return NO_ROBOT
    j = occupied_now[best]
    if (j != NO_ROBOT and j != i and nxt[j] == NO_ROBOT
            and _swap_required(i, j, pos[i], pos[j], goal[j] == pos[j], neighbors, degree, rows, index, goal, fixed,
                               occupied_now)
            and _swap_possible(pos[j], pos[i], neighbors, degree, goal, fixed, occupied_now)):
        return j
    if best != pos[i]:
        for m in range(4):
            u = neighbors[pos[i], m]
            if u < 0:
                continue
            k = occupied_now[u]
            if (k != NO_ROBOT and nxt[k] == NO_ROBOT and best != pos[k]
                    and _swap_required(k, i, pos[i], best, False, neighbors, degree, rows, index, goal, fixed,
                                       occupied_now)
                    and _swap_possible(best, pos[i], neighbors, degree, goal, fixed, occupied_now)):
                return k
    return NO_ROBOT


@njit(cache=True)
def _ways_on(v_from, v, neighbors, degree, goal, fixed, occupied_now):
    """(how many, the last) of the cells one can go on to from v, arriving from v_from: not back,
    and not a dead end whose robot is home nor a fixed robot's cell (walls to the swap)."""
    ways, ahead = 0, -1
    for m in range(4):
        u = neighbors[v, m]
        if u < 0 or u == v_from:
            continue
        k = occupied_now[u]
        if k != NO_ROBOT and (fixed[k] or (degree[u] == 1 and goal[k] == u)):
            continue
        ways += 1
        ahead = u
    return ways, ahead


@njit(cache=True)
def _swap_required(pusher, puller, v_pusher, v_puller, parked, neighbors, degree, rows, index, goal, fixed,
                   occupied_now):
    """Whether pushing cannot work: walking on in the pusher's direction meets a dead end before
    any junction, and the puller wants to come back out past the pusher or is `parked` (may go
    anywhere)."""
    d_pusher = index[pusher]
    d_puller = index[puller]
    while rows[d_pusher, v_puller] < rows[d_pusher, v_pusher]:
        ways, ahead = _ways_on(v_pusher, v_puller, neighbors, degree, goal, fixed, occupied_now)
        if ways >= 2:
            return False
        if ways == 0:
            return parked or rows[d_puller, v_pusher] < rows[d_puller, v_puller]
        v_pusher, v_puller = v_puller, ahead
    return False


@njit(cache=True)
def _swap_possible(v_pusher_origin, v_puller_origin, neighbors, degree, goal, fixed, occupied_now):
    """Whether backing off from `v_puller_origin`, away from `v_pusher_origin`, reaches a junction."""
    v_pusher, v_puller = v_pusher_origin, v_puller_origin
    for _ in range(neighbors.shape[0]):
        if v_puller == v_pusher_origin:
            return False
        ways, ahead = _ways_on(v_pusher, v_puller, neighbors, degree, goal, fixed, occupied_now)
        if ways >= 2:
            return True
        if ways == 0:
            return False
        v_pusher, v_puller = v_puller, ahead
    return False
