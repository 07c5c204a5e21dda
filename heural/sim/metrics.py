"""The realized figures of an episode that the paper does not report (docs/model.md, The episode loop)."""

import dataclasses
from dataclasses import dataclass, field

import numpy as np


@dataclass
class EpisodeMetrics:
    """Accumulates equation 1's figures per decision and the realized figures per event."""

    n_robots: int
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
    latencies: list[int] = field(default_factory=list)
    makespan: int = 0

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
        self.moves += moves
        self.wait_steps += steps - moves
        if not charging:
            return soc
        self.empty_moves += max(0, moves - battery.moves_left(soc))
        return battery.after_moves(soc, moves)

    def deliver(self, t: int, t_gen: int, started: int) -> None:
        """A task generated at `t_gen`, started at `started`, was delivered at step t."""
        self.latencies.append(t - t_gen)
        self.busy_steps += t - started
        self.makespan = t

    def copy(self) -> "EpisodeMetrics":
        return dataclasses.replace(self, latencies=list(self.latencies))

    def state_dict(self) -> dict:
        return dataclasses.asdict(self)

    def load_state_dict(self, state: dict) -> None:
        for name, value in state.items():
            setattr(self, name, list(value) if name == "latencies" else value)

    def summary(self) -> dict:
        """Episode cost (x 10^3, as the paper's tables), its components, and the realized figures."""
        lat = np.asarray(self.latencies, dtype=np.float64)
        span = max(self.makespan, 1)
        return {
            "cost": self.cost / 1e3,
            "trto": self.trto / 1e3,
            "ttgt": self.ttgt / 1e3,
            "penalty": self.penalty / 1e3,
            "decisions": self.decisions,
            "delivered": len(self.latencies),
            "makespan": self.makespan,
            "latency_mean": float(lat.mean()) if lat.size else 0.0,
            "latency_p95": float(np.percentile(lat, 95)) if lat.size else 0.0,
            "moves": self.moves,
            "wait_steps": self.wait_steps,
            "charging_visits": self.charging_visits,
            "empty_moves": self.empty_moves,
            "utilization": self.busy_steps / (self.n_robots * span),
        }
