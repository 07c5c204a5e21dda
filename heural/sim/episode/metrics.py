"""The realized figures of an episode that the paper does not report (docs/model.md, The episode loop)."""

from dataclasses import dataclass, field

import numpy as np

from heural.sim.episode.parts import Part


@dataclass
class EpisodeMetrics(Part):
    """Accumulates equation 1's figures per decision and the realized figures per event.

    The latency of the i-th delivery is `latencies[i]`, for i below `delivered`: room for every
    task of the episode (`n_tasks`) is made at the start, so a delivery writes one number.
    """

    NUMBERS = ("decisions", "trto", "ttgt", "penalty", "cost", "moves", "wait_steps", "charging_visits",
               "empty_moves", "busy_steps", "delivered", "makespan")
    ARRAYS = ("latencies",)

    n_robots: int
    n_tasks: int
    decisions: int = 0
    trto: float = 0.0
    ttgt: float = 0.0
    penalty: float = 0.0
    cost: float = 0.0
    moves: int = 0
    wait_steps: int = 0
    charging_visits: int = 0
    empty_moves: int = 0
    busy_steps: int = 0
    delivered: int = 0
    makespan: int = 0
    latencies: np.ndarray = field(init=False)

    def __post_init__(self):
        self.latencies = np.zeros(self.n_tasks, dtype=np.int64)

    def make_room(self, n_tasks: int) -> None:
        """Room for the latencies of `n_tasks` tasks: an la_only fork's own tasks may outnumber the episode's."""
        done = self.latencies[:self.delivered]
        self.latencies = np.concatenate([done, np.zeros(n_tasks - done.size, dtype=np.int64)])

    def decided(self, cost, total: float) -> None:
        """One decision of equation 1's components `cost` (a StepCost) and step cost `total`."""
        self.decisions += 1
        self.trto += cost.trto
        self.ttgt += cost.ttgt
        self.penalty += cost.penalty
        self.cost += total

    def moved(self, moves: int, steps: int, soc: float, battery, charging: bool) -> float:
        """A robot made `moves` moves in `steps` steps from `soc` (a leg, or a push): count them as
        moves and waits; returns its SOC after them. Moves past what its SOC allowed are `empty_moves`."""
        self.counted(moves, steps)
        if not charging:
            return soc
        self.empty_moves += max(0, moves - battery.moves_left(soc))
        return battery.after_moves(soc, moves)

    def counted(self, moves: int, steps: int) -> None:
        """A robot made `moves` moves in `steps` steps: the rest of the steps it waited."""
        self.moves += moves
        self.wait_steps += steps - moves

    def waited(self, steps: int) -> None:
        """A robot waited `steps` steps for its turn before it set off."""
        self.wait_steps += steps

    def pushed(self, moves: int, empty: int) -> None:
        """Parked robots were pushed `moves` moves, `empty` of them past what their SOC allowed."""
        self.moves += moves
        self.empty_moves += empty

    def charge_visit(self) -> None:
        """A robot began a charge on a dock."""
        self.charging_visits += 1

    def deliver(self, t: int, t_gen: int, started: int) -> None:
        """A task generated at `t_gen`, started at `started`, was delivered at step t."""
        self.latencies[self.delivered] = t - t_gen
        self.delivered += 1
        self.busy_steps += t - started
        self.makespan = t

    def summary(self) -> dict:
        """Episode cost (x 10^3, as the paper's tables), its components, and the realized figures."""
        lat = self.latencies[:self.delivered].astype(np.float64)
        span = max(self.makespan, 1)
        return {
            "cost": self.cost / 1e3,
            "trto": self.trto / 1e3,
            "ttgt": self.ttgt / 1e3,
            "penalty": self.penalty / 1e3,
            "decisions": self.decisions,
            "delivered": self.delivered,
            "makespan": self.makespan,
            "latency_mean": float(lat.mean()) if lat.size else 0.0,
            "latency_p95": float(np.percentile(lat, 95)) if lat.size else 0.0,
            "moves": self.moves,
            "wait_steps": self.wait_steps,
            "charging_visits": self.charging_visits,
            "empty_moves": self.empty_moves,
            "utilization": self.busy_steps / (self.n_robots * span),
        }
