"""The realized figures of an episode that the paper does not report (docs/model.md, The episode loop)."""

import numpy as np
from numba import njit

from heural.sim.episode.parts import Part
from heural.sim.rules import battery as _battery

# The realized counts, one int64 each in `EpisodeMetrics.counts`, where the compiled loop adds to them.
COUNTS = ("moves", "wait_steps", "charging_visits", "empty_moves", "busy_steps", "delivered", "makespan", "strandings",
          "stranded_steps", "charging_steps", "decisions")
(MOVES, WAIT_STEPS, CHARGING_VISITS, EMPTY_MOVES, BUSY_STEPS, DELIVERED, MAKESPAN, STRANDINGS, STRANDED_STEPS,
 CHARGING_STEPS, DECISIONS) = range(len(COUNTS))
# Equation 1's sums over the decisions, one float64 each in `EpisodeMetrics.figures`.
FIGURES = ("trto", "ttgt", "penalty", "cost")

_after_moves = njit(cache=True)(_battery.after_moves)
_moves_left = njit(cache=True)(_battery.moves_left)


class EpisodeMetrics(Part):
    """Accumulates equation 1's figures per decision and the realized figures per event.

    The latency of the i-th delivery is `latencies[i]`, for i below `delivered`: room for every
    task of the episode (`n_tasks`) is made at the start, so a delivery writes one number. The
    realized counts (`COUNTS`) and equation 1's sums (`FIGURES`), each readable by its name, are
    two arrays, which the compiled loop (heural.sim.episode.loop) adds to through this module's kernels.
    """

    ARRAYS = ("counts", "latencies", "figures")

    def __init__(self, n_robots: int, n_tasks: int, n_docks: int):
        self.n_robots, self.n_docks = n_robots, n_docks
        self.counts = np.zeros(len(COUNTS), dtype=np.int64)
        self.figures = np.zeros(len(FIGURES), dtype=np.float64)
        self.latencies = np.zeros(n_tasks, dtype=np.int64)

    def make_room(self, n_tasks: int) -> None:
        """Room for the latencies of `n_tasks` tasks: an la_only fork's own tasks may outnumber the episode's."""
        done = self.latencies[:self.delivered]
        self.latencies = np.concatenate([done, np.zeros(n_tasks - done.size, dtype=np.int64)])

    def counted(self, moves: int, steps: int) -> None:
        """A robot made `moves` moves in `steps` steps: the rest of the steps it waited."""
        counted(self.counts, moves, steps)

    def waited(self, steps: int) -> None:
        """A robot waited `steps` steps for its turn before it set off."""
        waited(self.counts, steps)

    def pushed(self, moves: int, empty: int) -> None:
        """Parked robots were pushed `moves` moves, `empty` of them past what their SOC allowed."""
        self.counts[MOVES] += moves
        self.counts[EMPTY_MOVES] += empty

    def summary(self) -> dict:
        """Episode cost (x 10^3, as the paper's tables), its components, and the realized figures."""
        lat = self.latencies[:self.delivered].astype(np.float64)
        span = max(self.makespan, 1)
        counts = dict(zip(COUNTS, self.counts.tolist()))
        return {
            "cost": self.cost / 1e3,
            "trto": self.trto / 1e3,
            "ttgt": self.ttgt / 1e3,
            "penalty": self.penalty / 1e3,
            "decisions": self.decisions,
            "delivered": counts["delivered"],
            "makespan": counts["makespan"],
            "latency_mean": float(lat.mean()) if lat.size else 0.0,
            "latency_p95": float(np.percentile(lat, 95)) if lat.size else 0.0,
            "moves": counts["moves"],
            "wait_steps": counts["wait_steps"],
            "charging_visits": counts["charging_visits"],
            "empty_moves": counts["empty_moves"],
            "strandings": counts["strandings"],
            "stranded_steps": counts["stranded_steps"],
            "utilization": counts["busy_steps"] / (self.n_robots * span),
            # The share of the docks' steps up to the makespan spent charging a robot.
            "dock_use": counts["charging_steps"] / (self.n_docks * span) if self.n_docks else 0.0,
        }


def _count(k: int) -> property:
    return property(lambda self: int(self.counts[k]), doc=f"The episode's {COUNTS[k].replace('_', ' ')} so far.")


def _figure(k: int) -> property:
    return property(lambda self: float(self.figures[k]),
                    doc=f"Equation 1's {FIGURES[k]} summed over the decisions so far.")


for _k, _name in enumerate(COUNTS):
    setattr(EpisodeMetrics, _name, _count(_k))
for _k, _name in enumerate(FIGURES):
    setattr(EpisodeMetrics, _name, _figure(_k))


@njit(cache=True)
def decided(counts, figures, trto, ttgt, penalty, total):
    """One decision of equation 1's figures: TRTO, TTGT, the penalty and the step cost `total`."""
    counts[DECISIONS] += 1
    figures[0] += trto
    figures[1] += ttgt
    figures[2] += penalty
    figures[3] += total


@njit(cache=True)
def counted(counts, moves, steps):
    """A robot made `moves` moves in `steps` steps: the rest of the steps it waited."""
    counts[MOVES] += moves
    counts[WAIT_STEPS] += steps - moves


@njit(cache=True)
def waited(counts, steps):
    """A robot waited `steps` steps for its turn before it set off."""
    counts[WAIT_STEPS] += steps


@njit(cache=True)
def moved(counts, moves, steps, soc, charging, rate):
    """A robot made `moves` moves in `steps` steps from `soc` (a leg): count them as moves and waits;
    returns its SOC after them. Moves past what its SOC allowed are `empty_moves`."""
    counted(counts, moves, steps)
    if not charging:
        return soc
    counts[EMPTY_MOVES] += max(0, moves - _moves_left(soc, rate))
    return _after_moves(soc, moves, rate)


@njit(cache=True)
def stranded(counts, steps):
    """A robot ran flat and stands stranded for `steps` steps, its rescue (the last rescue of an episode
    may end after its makespan: its steps count whole, as the technician's time they are)."""
    counts[STRANDINGS] += 1
    counts[STRANDED_STEPS] += steps


@njit(cache=True)
def charge_visit(counts, steps):
    """A robot began a charge of `steps` steps on a dock."""
    counts[CHARGING_VISITS] += 1
    counts[CHARGING_STEPS] += steps


@njit(cache=True)
def finish_charges(counts, charging, charge_end, t):
    """The episode ended at step t: the steps of the charges under way (`charging`: robot j is on a dock)
    past t do not count in the docks' use."""
    for j in range(charging.shape[0]):
        if charging[j] and charge_end[j] > t:
            counts[CHARGING_STEPS] -= charge_end[j] - t


@njit(cache=True)
def deliver(counts, latencies, t, t_gen, started):
    """A task generated at `t_gen`, started at `started`, was delivered at step t."""
    latencies[counts[DELIVERED]] = t - t_gen
    counts[DELIVERED] += 1
    counts[BUSY_STEPS] += t - started
    counts[MAKESPAN] = t
