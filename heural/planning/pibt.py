"""PIBT: every robot's next step at once, by priority inheritance with backtracking.

Okumura, Machida, Défago, Tamura, "Priority Inheritance with Backtracking for Iterative
Multi-agent Path Finding", IJCAI 2019 and Artificial Intelligence 310 (2022), Algorithm 1
in its lifelong use. Robots are taken in priority order; each takes the free neighbour (or
its own cell) nearest its goal. If a robot stands there and has not moved yet, it inherits
the priority and must move first, anywhere but into the asker's cell; if it cannot, the
asker backtracks to its next candidate, and a robot left without one stays. No robot enters
a cell whose robot is moving into its own (no swap); the paper's "not the parent's cell" is
the special case of that rule.

Priorities are the paper's lifelong ones: the steps elapsed since the robot last stood on
its goal, ties broken by a fixed order drawn from the seed. A parked robot (its goal its own
cell) keeps priority 0 and moves only when pushed. A robot's candidates are ordered by
distance to its goal, then (for a pushed robot) farthest from its pusher's goal first, then
free before occupied (as in the paper's code), then by a hash of (seed, step, robot, cell)
in place of the paper's random shuffle: deterministic, with no generator state to save. The
pusher term is ours: a pushed robot that steps off its pusher's way is not pushed again the
next step. Measured, it raised throughput by 3-10 % on the Moving AI warehouse map at 1,600
robots (four seeds) and by 20-30 % on sorting64 at 200 robots with queued stations.

From LaCAM* (Okumura, IJCAI 2023), the swap where two robots meet head on before a dead end
(heural.planning.swap, which says how it departs from LaCAM*'s).

Left out: windowed PIBT with LNS repair and guidance graphs (WPPL, Jiang, Zhang, Veerapaneni,
Li, SoCS 2024), for later (docs/choices.md, "Large fleets: PIBT"). PIBT's reachability theorem
(every robot reaches its goal within diam(G) x N steps) holds on biconnected graphs with fewer
robots than cells, none of them fixed; the swap never fires there (there is no dead end), so it
holds for this solver too. Fixed robots are obstacles PIBT's distances do not know about, and
can break it.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np
from numba import njit

from heural.planning.astar import UNREACHABLE
from heural.planning.swap import NO_ROBOT, pull_partner, swap_partner


class GoalDistances(Protocol):
    """d(cell, goal) rows for a batch of goals (heural.sim.world.distances.DistanceTable is one)."""

    def rows_for(self, goals: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(rows, index) with rows[index[i]][a] = d(a, goals[i]), UNREACHABLE if none."""

# Four neighbours and the cell itself.
_CANDIDATES = 5
_SHARED_CELL, _UNREACHABLE_GOAL = 1, 2


class PIBT:
    """Step-wise PIBT over a grid's free cells (heural.planning.solver.Solver).

    `neighbors` is the grid's int32 [n_cells, 4] table (-1: no neighbour); `distances`
    gives d(cell, goal). With `swap` off there is no LaCAM* swap (the paper's PIBT).
    """

    def __init__(self, neighbors: np.ndarray, distances: GoalDistances, *, swap: bool):
        self.neighbors = neighbors
        self.distances = distances
        self.swap = swap
        self.degree = np.count_nonzero(neighbors >= 0, axis=1).astype(np.int32)
        self._occupied_now = np.full(neighbors.shape[0], NO_ROBOT, dtype=np.int32)
        self._occupied_next = np.full(neighbors.shape[0], NO_ROBOT, dtype=np.int32)
        self._load(0, 0, np.zeros(0, dtype=np.int32), np.zeros(0, dtype=np.int32))

    def reset(self, pos: np.ndarray, seed: int) -> None:
        """A new episode with len(pos) robots: priorities 0, the tie-break order drawn from `seed`."""
        n = len(pos)
        order = np.random.default_rng(seed).permutation(n).astype(np.int32)
        self._load(seed, 0, np.zeros(n, dtype=np.int32), order)

    def step(self, pos: np.ndarray, goal: np.ndarray, fixed: np.ndarray) -> np.ndarray:
        """Every robot's next cell (a new int32 [N]); see heural.planning.solver for the contract."""
        pos = np.asarray(pos, dtype=np.int32)
        goal = np.asarray(goal, dtype=np.int32)
        fixed = np.asarray(fixed, dtype=np.bool_)
        n = len(self.elapsed)
        if not (pos.shape == goal.shape == fixed.shape == (n,)):
            raise ValueError(f"pibt: pos, goal and fixed must all have shape ({n},) (the robots given to reset), "
                             f"got {pos.shape}, {goal.shape}, {fixed.shape}")
        outside = _outside(pos, goal, self.neighbors.shape[0])
        if outside:
            name = ("pos", "goal")[outside - 1]
            raise ValueError(f"pibt: {name} holds cells outside 0..{self.neighbors.shape[0] - 1}")
        rows, index = self.distances.rows_for(goal)
        nxt = np.empty(n, dtype=np.int32)
        kind, robot = _step(self.neighbors, self.degree, rows, index, pos, goal, fixed, self.order, self.seed, self.t,
                            self.swap, self._occupied_now, self._occupied_next, nxt, *self._scratch, self.elapsed,
                            self._by_tie)
        if kind == _SHARED_CELL:
            raise ValueError(f"pibt: robot {robot} stands on cell {pos[robot]}, which another robot holds")
        if kind == _UNREACHABLE_GOAL:
            raise ValueError(f"pibt: robot {robot} cannot reach its goal {goal[robot]} from cell {pos[robot]}")
        self.t += 1
        return nxt

    def fork(self) -> PIBT:
        twin = PIBT(self.neighbors, self.distances, swap=self.swap)
        twin.load_state_dict(self.state_dict())
        return twin

    def state_dict(self) -> dict:
        return {"seed": self.seed, "t": self.t, "elapsed": self.elapsed.copy(), "tie": self.tie.copy()}

    def load_state_dict(self, state: dict) -> None:
        self._load(state["seed"], state["t"], np.array(state["elapsed"], dtype=np.int32),
                   np.array(state["tie"], dtype=np.int32))

    def _load(self, seed: int, t: int, elapsed: np.ndarray, tie: np.ndarray) -> None:
        self.seed, self.t, self.elapsed, self.tie = int(seed), int(t), elapsed, tie
        n = len(elapsed)
        # The priority order (most steps since the goal first, then by `tie`, then by number), kept
        # up to date by each step (_advance) rather than sorted again; and the robots by `tie`.
        self.order = np.lexsort((tie, -elapsed)).astype(np.int32)
        self._by_tie = np.argsort(tie, kind="stable").astype(np.int32)
        # Per robot: its sorted candidates, how many, which it is trying, its swap partner; the
        # inheritance stack; the sort keys of one robot's candidates.
        self._scratch = (np.zeros((n, _CANDIDATES), dtype=np.int32), np.zeros(n, dtype=np.int32),
                         np.zeros(n, dtype=np.int32), np.zeros(n, dtype=np.int32), np.zeros(n, dtype=np.int32),
                         np.zeros(_CANDIDATES, dtype=np.uint64))


@njit(cache=True)
def _outside(pos, goal, n_cells):
    """1 if a cell of `pos` is not a cell of the map, else 2 if one of `goal` is not, else 0."""
    for c in pos:
        if c < 0 or c >= n_cells:
            return 1
    for c in goal:
        if c < 0 or c >= n_cells:
            return 2
    return 0


@njit(cache=True)
def _step(neighbors, degree, rows, index, pos, goal, fixed, order, seed, t, swap, occupied_now, occupied_next,
          nxt, cand, n_cand, tried, partner, stack, keys, elapsed, by_tie):
    """Fill `nxt` for every robot in priority `order` and advance the priorities (_advance); (0, -1),
    or (_SHARED_CELL | _UNREACHABLE_GOAL, robot) for bad input, which changes nothing.

    `occupied_now` and `occupied_next` (robot per cell, -1 none) are left all -1 on return. The
    per-robot helpers below are inlined into it: a compiled call per robot, passing twenty
    arrays, cost about as much as the work it did.
    """
    n = pos.shape[0]
    kind, bad = 0, -1
    for i in range(n):
        nxt[i] = NO_ROBOT
    for i in range(n):
        if occupied_now[pos[i]] != NO_ROBOT:
            kind, bad = _SHARED_CELL, i
            break
        occupied_now[pos[i]] = i
        if rows[index[i], pos[i]] == UNREACHABLE:
            kind, bad = _UNREACHABLE_GOAL, i
            break
    if bad < 0:
        for i in range(n):
            if fixed[i]:
                nxt[i] = pos[i]
                occupied_next[pos[i]] = i
        for r in range(n):
            i = order[r]
            if nxt[i] != NO_ROBOT:
                continue
            if goal[i] == pos[i] and occupied_next[pos[i]] == NO_ROBOT:
                # Parked and asked by nobody: its own cell comes first (distance 0), as _pibt would find.
                occupied_next[pos[i]] = i
                nxt[i] = pos[i]
            else:
                _pibt(i, neighbors, degree, rows, index, pos, goal, fixed, seed, t, swap, occupied_now,
                      occupied_next, nxt, cand, n_cand, tried, partner, stack, keys)
    for i in range(n):
        occupied_now[pos[i]] = NO_ROBOT
        if nxt[i] != NO_ROBOT:
            occupied_next[nxt[i]] = NO_ROBOT
    if bad < 0:
        _advance(nxt, goal, elapsed, order, by_tie)
    return kind, bad


@njit(cache=True, inline="always")
def _advance(nxt, goal, elapsed, order, by_tie):
    """The lifelong priorities one step on: a robot on its goal drops to 0 steps elapsed, the others
    gain one. Those that gain keep their order among themselves, and all come before those at 0,
    which go in `tie` order (`by_tie`): the order a sort by (-elapsed, tie, number) would give."""
    n = nxt.shape[0]
    k = 0
    for r in range(n):
        i = order[r]
        if nxt[i] != goal[i]:
            order[k] = i
            k += 1
    for q in range(n):
        i = by_tie[q]
        if nxt[i] == goal[i]:
            order[k] = i
            k += 1
    for i in range(n):
        elapsed[i] = 0 if nxt[i] == goal[i] else elapsed[i] + 1


@njit(cache=True, inline="always")
def _pibt(root, neighbors, degree, rows, index, pos, goal, fixed, seed, t, swap, occupied_now, occupied_next,
          nxt, cand, n_cand, tried, partner, stack, keys):
    """Algorithm 1's PIBT(root), its recursion on an explicit stack: root and every robot it pushes
    get their next cell.

    A robot on the stack has reserved its candidate `cand[i, tried[i]]` and waits for the
    robot standing there (the next one up the stack) to get out of the way.
    """
    top = 0
    stack[0] = root
    _candidates(root, NO_ROBOT, neighbors, degree, rows, index, pos, goal, fixed, seed, t, swap, occupied_now, nxt,
                cand, n_cand, tried, partner, keys)
    moved = -1  # what the robot just popped off the stack reports: -1 nothing, 0 it stays, 1 it moves
    while top >= 0:
        i = stack[top]
        if moved == 1:
            pull_partner(i, pos, occupied_next, nxt, tried, partner)
            top -= 1
            continue
        if moved == 0:
            tried[i] += 1
        moved = -1
        pushed = False
        while tried[i] < n_cand[i]:
            u = cand[i, tried[i]]
            j = occupied_now[u]
            if occupied_next[u] != NO_ROBOT or (j != NO_ROBOT and j != i and nxt[j] == pos[i]):
                tried[i] += 1
                continue
            occupied_next[u] = i
            nxt[i] = u
            if j != NO_ROBOT and j != i and nxt[j] == NO_ROBOT:
                # Priority inheritance: j must move out of u first.
                top += 1
                stack[top] = j
                _candidates(j, i, neighbors, degree, rows, index, pos, goal, fixed, seed, t, swap, occupied_now,
                            nxt, cand, n_cand, tried, partner, keys)
                pushed = True
            else:
                moved = 1
            break
        if pushed:
            continue
        if moved == 1:
            pull_partner(i, pos, occupied_next, nxt, tried, partner)
        else:
            occupied_next[pos[i]] = i
            nxt[i] = pos[i]
            moved = 0
        top -= 1


@njit(cache=True, inline="always")
def _mix(x):
    """SplitMix64's finaliser: a well-spread 64-bit hash of a 64-bit word."""
    x = (x ^ (x >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    x = (x ^ (x >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return x ^ (x >> np.uint64(31))


@njit(cache=True, inline="always")
def _candidates(i, pusher, neighbors, degree, rows, index, pos, goal, fixed, seed, t, swap, occupied_now, nxt, cand,
                n_cand, tried, partner, keys):
    """Robot i's neighbours and own cell in the order it tries them, and its swap partner.

    Best first: nearest i's goal; then, for a robot pushed by `pusher`, farthest from the
    pusher's goal (out of its way); then free before occupied; then the hash. A robot backing
    off for a swap takes them farthest from its goal first, then farthest from its partner's.
    """
    salt = _mix(_mix(np.uint64(seed) + np.uint64(t)) + np.uint64(i))
    row = index[i]
    pushed = pusher != NO_ROBOT
    n_cand[i] = _sort_candidates(i, pos[i], rows, row, False, index[pusher] if pushed else row, pushed, salt,
                                 neighbors, occupied_now, cand, keys)
    tried[i] = 0
    partner[i] = swap_partner(i, neighbors, degree, rows, index, pos, goal, fixed, occupied_now, nxt,
                               cand) if swap else NO_ROBOT
    if partner[i] != NO_ROBOT:
        _sort_candidates(i, pos[i], rows, row, True, index[partner[i]], True, salt, neighbors, occupied_now, cand, keys)


@njit(cache=True, inline="always")
def _sort_candidates(i, c, rows, row, away, other, avoid_other, salt, neighbors, occupied_now, cand, keys):
    """Fill cand[i] with cell c and its neighbours sorted by (distance on rows[row], farthest first if
    `away`; farthest on rows[other] first if `avoid_other`; free before occupied; hash); return how
    many. Rows are passed by number: a view of `rows` per robot costs more than the look-ups."""
    k = 0
    for m in range(_CANDIDATES):
        v = c if m == _CANDIDATES - 1 else neighbors[c, m]
        if v < 0:
            continue
        near = np.uint64(UNREACHABLE - rows[row, v]) if away else np.uint64(rows[row, v])
        clear = np.uint64(UNREACHABLE - rows[other, v]) if avoid_other else np.uint64(0)
        busy = np.uint64(1) if occupied_now[v] != NO_ROBOT else np.uint64(0)
        key = ((near << np.uint64(48)) | (clear << np.uint64(32)) | (busy << np.uint64(31))
               | (_mix(salt + np.uint64(v)) >> np.uint64(33)))
        # Insertion sort: at most five.
        s = k
        while s > 0 and keys[s - 1] > key:
            keys[s] = keys[s - 1]
            cand[i, s] = cand[i, s - 1]
            s -= 1
        keys[s] = key
        cand[i, s] = v
        k += 1
    return k
