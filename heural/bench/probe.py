"""`python probe.py OUT ARGS...`: run `python -m heural.run ARGS` and write to OUT what the run's log cannot say.

The bench (heural.bench.compare) runs this file from a scratch folder, with the tree under test
first on the path, so the heural it imports is that tree's, whichever revision it is. It
therefore touches only names every revision since the agent landed has: `Policy` (whose
subclasses' `choose` it times), `run_episode` (the start of each episode played through the
common loop) and `Warehouse.fork` (in heural.sim.episode.warehouse, or heural.sim.warehouse before
sim/ had subpackages). Written to OUT as JSON:

- `episodes`: per episode, its policy, the decisions it took through `choose`, and the seconds
  spent in `choose` alone, outside the simulator (calls made inside another `choose`, as a
  rollout's forks make, count in the outer one; a rule the compiled loop plays, which is never
  asked, has none);
- `fork_s`: the seconds of every `Warehouse.fork`.
"""

import atexit
import json
import runpy
import sys
import time


def _instrument(episodes: list[dict], forks: list[float]) -> None:
    import heural.policies.base as base
    import heural.policies.episode as episode
    try:
        import heural.sim.episode.warehouse as warehouse
    except ImportError:  # a revision before sim/ was laid out in subpackages
        import heural.sim.warehouse as warehouse

    depth = [0]

    def timed(choose):
        def choose_timed(self, view):
            if depth[0]:
                return choose(self, view)
            depth[0] += 1
            started = time.perf_counter()
            try:
                return choose(self, view)
            finally:
                seconds = time.perf_counter() - started
                depth[0] -= 1
                if episodes:
                    current = episodes[-1]
                    current["decisions"] += 1
                    current["choose_s"] += seconds
        return choose_timed

    def wrap(cls) -> None:
        if "choose" in cls.__dict__:
            cls.choose = timed(cls.__dict__["choose"])

    def subclasses(cls):
        for sub in cls.__subclasses__():
            yield sub
            yield from subclasses(sub)

    for cls in list(subclasses(base.Policy)):
        wrap(cls)
    base.Policy.__init_subclass__ = classmethod(lambda cls, **kwargs: wrap(cls))

    run_episode = episode.run_episode

    def run_episode_counted(*args, **kwargs):
        policy = kwargs["policy"] if "policy" in kwargs else args[1]
        episodes.append({"policy": type(policy).__name__, "decisions": 0, "choose_s": 0.0})
        return run_episode(*args, **kwargs)

    episode.run_episode = run_episode_counted

    fork = warehouse.Warehouse.fork

    def fork_timed(self, *args, **kwargs):
        started = time.perf_counter()
        try:
            return fork(self, *args, **kwargs)
        finally:
            forks.append(time.perf_counter() - started)

    warehouse.Warehouse.fork = fork_timed


def main() -> None:
    out, args = sys.argv[1], sys.argv[2:]
    episodes: list[dict] = []
    forks: list[float] = []
    _instrument(episodes, forks)

    def write() -> None:
        with open(out, "w") as f:
            json.dump({"episodes": episodes, "fork_s": forks}, f)

    atexit.register(write)
    sys.argv = ["heural.run", *args]
    runpy.run_module("heural.run", run_name="__main__", alter_sys=True)


if __name__ == "__main__":
    main()
