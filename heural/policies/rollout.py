"""`rollout`: a look-ahead planner that tries every LA task in a fork of the episode.

At each decision, for each distinct task in the LA (slots padded with copies of slot 0 are
that task, tried once), the episode is forked (`DecisionView.fork`), the task is taken, and
the `base` rule plays `horizon` more decisions, or to the end. The slot is scored by what
the fork cost from the fork point on (equation 1, summed over its decisions), plus a
terminal charge for every task still in the fork's LA: what equation 1 would charge it if
it were started now, alpha x its age (t - t_stamp) plus beta x p once past t_threshold.
Without that charge a fork would gain by leaving old tasks waiting past its horizon. The
cheapest slot is taken, ties to the lower one.

What a fork knows of the tasks to come is `information` (heural.sim.episode.warehouse.Warehouse.fork):
`full` every task, `arrived` those that have arrived (the buffer behind the LA included), and
`la_only` only the LA's, as the agent does: the buffer and the future are redrawn by
`ArrivalStream`, as far as the fork's horizon reaches and from what an online allocator knows
(never the episode's length), and each slot's score is the mean over `samples` draws, the
same draws for every slot, so that slots are compared on the same futures.
"""

import abc

import numpy as np

from heural.errors import ConfigError
from heural.policies.base import Choice, Policy, build_policy
from heural.policies.baselines import BASELINES
from heural.policies.settings import Teacher, rule_options
from heural.sim.world.datasets import draw_tasks
from heural.sim.world.settings import DatasetConfig
from heural.sim.episode.view import DecisionView


class ArrivalStream:
    """The la_only sampler: the tasks behind the LA and those to come, as many as a fork can reach.

    `sampler(t, arrivals, buffered)` is called with what an online allocator knows at step t:
    the arrival times of every task so far (`arrivals`, sorted) and how many of them wait in the
    buffer behind the LA. It returns `count` tasks (t_gen, origin, dest), `count` = the
    rollout's horizon + K: a fork takes at most 1 + horizon decisions from an LA of at least
    two tasks, so these keep its LA full to its last decision. The buffered ones come first,
    at their real arrival times; the rest arrive after t, one by one, at the rate of the latest
    `count` arrivals (count / the time since the earliest of them), exponential gaps: a
    stream that stops arriving is seen to slow down. Origins and destinations are drawn as
    `generate` draws them (`draw_tasks`, the run's dataset config: the training distribution).
    Nothing here reads how many tasks the episode has (docs/choices.md, "No knowledge of the
    episode's length").
    """

    def __init__(self, dataset: DatasetConfig, layout, count: int):
        self.kind, self.params = dataset.kind, dataset.params()
        self.layout, self.count = layout, count
        self.reset(None)

    def reset(self, seed: int | None) -> None:
        self.rng = np.random.default_rng(seed)

    def __call__(self, t: int, arrivals: np.ndarray, buffered: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        kept = min(buffered, self.count)
        latest = min(self.count, len(arrivals))
        rate = latest / max(t - int(arrivals[len(arrivals) - latest]), 1)
        gaps = self.rng.exponential(1 / rate, size=self.count - kept)
        future = t + 1 + np.floor(np.cumsum(gaps)).astype(np.int64)
        waiting = arrivals[len(arrivals) - buffered:][:kept]
        _, origin, dest, _ = draw_tasks(self.kind, self.params, self.count, self.layout, self.rng)
        return (np.concatenate([waiting.astype(np.int64), future]), origin.astype(np.int64),
                dest.astype(np.int64))


def _drawn_once(sampler):
    """`sampler`, drawn at its first call only: the forks of every slot at one decision get the same tasks."""
    drawn = []

    def draw(*known):
        if not drawn:
            drawn.append(sampler(*known))
        return drawn[0]

    return draw


def _make_base(name: str) -> Policy:
    """The rule a rollout plays, with its own defaults (Teacher.base names one): any of the baselines."""
    return build_policy(BASELINES[name], rule_options(name))


class SlotPlanner(Policy):
    """A planner that scores every LA slot (`scores`, a cost to go) and takes the cheapest, ties to the lower;
    a lone task is taken without scoring. The scores are also what DAgger's labels are made of."""

    @abc.abstractmethod
    def scores(self, view: DecisionView) -> np.ndarray:
        """float64 [K]: each slot's cost to go."""

    def choose(self, view: DecisionView) -> Choice:
        if view.la_size == 1:
            return Choice(0)
        return Choice(int(np.argmin(self.scores(view))))


class Rollout(SlotPlanner):
    """Forks the episode for each LA task, plays `base` for `horizon` decisions, takes the cheapest (module docstring).

    Its settings are `options` (`policy=rollout`'s, or DAgger's trainer.teacher); `base`, a Policy,
    is played in the forks instead of `options.base`: a learned agent, whose rollout teaches it
    (heural.agent.dagger).
    """

    name = "rollout"

    def __init__(self, options: Teacher, setup=None, dataset: DatasetConfig | None = None, base: Policy | None = None):
        self.base = base if base is not None else _make_base(options.base)
        information = options.information
        self.sampler = None
        if information == "la_only":
            if setup is None or dataset is None:
                raise ConfigError("policy rollout: information=la_only draws tasks from the run's dataset config "
                                  "and layout; build it with make_policy(options, setup=..., dataset=...)")
            self.sampler = ArrivalStream(dataset, setup.layout, options.horizon + setup.params.la)
        self.horizon, self.information, self.samples = options.horizon, information, options.samples
        # Tables set each information mode beside the others: `rollout` (arrived), `rollout_la_only`, ...
        self.name = "rollout" if information == "arrived" else f"rollout_{information}"

    def reset(self, seed: int | None) -> None:
        self.base.reset(seed)
        if self.sampler is not None:
            self.sampler.reset(seed)

    def scores(self, view: DecisionView) -> np.ndarray:
        """float64 [K]: each slot's rollout cost; a copy of slot 0 is scored as slot 0, without a fork of its own."""
        # One cached draw per sample: every slot's fork gets the same redrawn tasks.
        draws = [_drawn_once(self.sampler) for _ in range(self.samples)] if self.sampler else [None]
        real = [float(np.mean([self._play(view, slot, draw) for draw in draws])) for slot in range(view.la_size)]
        return np.array(real + real[:1] * (len(view.slots) - view.la_size))

    def _play(self, view: DecisionView, slot: int, sampler) -> float:
        """Equation 1's cost of a fork that takes `slot` and plays on, plus the terminal charge of its LA."""
        fork = view.fork(self.information, sampler)
        before = fork.cost_so_far()
        # The fork is in the state `view` describes, so its estimates serve the first decision too.
        fork.decide(slot, view)
        # With every task chosen, the rest of the fork's episode costs nothing more (play stops there).
        fork.play(self.base, self.horizon)
        return fork.cost_so_far() - before + fork.la_charge()
