"""The episode as data: a fork continues exactly as the original would, and leaves it alone;
`state_dict` survives torch.save and continues the same; the fleet's fields stay legal."""

import io

import numpy as np
import pytest
import torch

from heural.build import build, list_seed
from heural.config import load_option
from heural.evaluate import episode_header
from heural.policies import make_policy
from heural.policies.baselines import Random
from heural.policies.episode import run_episode
from heural.record import EpisodeWriter, Recorder, read_messages
from heural.sim.world.datasets import generate
from heural.sim.episode.observer import Observer
from heural.sim.episode.warehouse import Warehouse
from heural.policies.settings import rule_options


@pytest.fixture(scope="module")
def default(request):
    """The default setup (open64, 10 robots, LA 5, 505 tasks, charging) and its first similar test list."""
    from hydra import compose, initialize_config_dir

    from heural.config import CONF_DIR, load_option

    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
        cfg = compose("config", overrides=[])
    built = build(cfg)
    setup = built.setup
    dataset = generate(load_option("dataset", "gauss"), 505, setup.layout, 10, True, list_seed(7357, "gauss", 0))
    return built, setup, dataset


def play(wh: Warehouse, policy, until: int | None = None) -> None:
    """Decide with `policy` until `until` decisions are taken (or the episode ends)."""
    while (until is None or wh.metrics.decisions < until) and wh.next_decision():
        view = wh.view()
        choice = policy.choose(view)
        wh.decide(choice.slot, view, choice.probs)


def aging():
    return make_policy(load_option("policy", "bruteforce_aging"))


def record(path, built, setup, dataset, fork_at: int | None = None) -> dict:
    """The episode of bruteforce_aging recorded to `path`; with `fork_at`, the original is dropped at
    that decision and its fork plays on, watched by the same recorder."""
    with EpisodeWriter(path) as writer:
        writer.episode(**episode_header(built, "bruteforce_aging"))
        wh = Warehouse(setup)
        recorder = Recorder(writer)
        wh.reset(dataset, recorder)
        if fork_at is not None:
            play(wh, aging(), fork_at)
            assert wh.next_decision()
            wh = wh.fork()
            wh.watch(recorder)
        play(wh, aging())
    return wh.summary()


@pytest.mark.parametrize("k", [50, 200, 400])
def test_a_fork_continues_to_the_same_costs_and_the_same_trace_to_the_bit(default, tmp_path, k):
    cfg, setup, dataset = default
    whole = record(tmp_path / "whole.mcap", cfg, setup, dataset)
    forked = record(tmp_path / "forked.mcap", cfg, setup, dataset, fork_at=k)
    assert forked == whole
    a = [(m.topic, m.log_time, m.data) for m in read_messages(tmp_path / "whole.mcap")]
    b = [(m.topic, m.log_time, m.data) for m in read_messages(tmp_path / "forked.mcap")]
    assert a == b


def test_what_a_fork_does_leaves_the_original_untouched(default):
    _, setup, dataset = default
    expected = run_episode(setup, aging(), dataset)
    wh = Warehouse(setup)
    wh.reset(dataset)
    play(wh, aging(), 120)
    assert wh.next_decision()
    for policy in ("random", "fifo"):
        fork = wh.fork()
        play(fork, Random(1) if policy == "random" else make_policy(rule_options(policy)))
        assert fork.summary()["delivered"] == 505
    play(wh, aging())
    summary = wh.summary()
    assert {k: summary[k] for k in ("cost", "makespan", "moves")} == \
        {k: expected[k] for k in ("cost", "makespan", "moves")}


def test_state_dict_goes_through_torch_save_and_continues_the_same(default):
    _, setup, dataset = default
    expected = run_episode(setup, aging(), dataset)
    wh = Warehouse(setup)
    wh.reset(dataset)
    play(wh, aging(), 250)
    buffer = io.BytesIO()
    torch.save(wh.state_dict(), buffer)
    buffer.seek(0)
    restored = Warehouse(setup)
    restored.load_state_dict(torch.load(buffer, weights_only=True))
    play(restored, aging())
    assert restored.summary() == {k: v for k, v in expected.items() if k not in ("seconds", "s_per_task",
                                                                                  "decisions_per_s")}


def test_an_arrived_fork_ends_with_the_tasks_that_have_arrived(default):
    _, setup, dataset = default
    wh = Warehouse(setup)
    wh.reset(dataset)
    # Gauss arrivals around step 600: at the 20th decision most tasks have not arrived yet.
    play(wh, aging(), 20)
    assert wh.next_decision()
    fork = wh.fork("arrived")
    assert fork.n_tasks == wh.la.tail < 505
    play(fork, aging())
    assert fork.summary()["delivered"] == fork.n_tasks


def test_an_la_only_fork_keeps_the_la_and_redraws_the_rest(default):
    _, setup, dataset = default
    wh = Warehouse(setup)
    wh.reset(dataset)
    play(wh, aging(), 100)
    assert wh.next_decision()
    rng = np.random.default_rng(0)
    free = np.flatnonzero(setup.layout.component)
    told = []

    def sampler(t, arrivals, buffered):
        told.append((t, arrivals.copy(), buffered))
        return np.sort(rng.integers(0, 1200, 30)), rng.choice(free, 30), rng.choice(free, 30)

    fork = wh.fork("la_only", sampler)
    head, tail = wh.la.head, wh.la.tail
    # The sampler is told the step, the arrivals so far and the buffer's length, and the fork has its 30 tasks.
    [(t, arrivals, buffered)] = told
    assert (t, buffered) == (wh.t, tail - head) and buffered > 0
    np.testing.assert_array_equal(arrivals, wh.tasks.t_gen[:tail])
    assert fork.n_tasks == head + 30 and fork.la.slots().tolist() == wh.la.slots().tolist()
    np.testing.assert_array_equal(fork.tasks.origin[:head], wh.tasks.origin[:head])
    assert not np.array_equal(fork.tasks.origin[head:], wh.tasks.origin[head:head + 30])
    assert (np.diff(fork.tasks.t_gen) >= 0).all()
    play(fork, aging())
    assert fork.summary()["delivered"] == head + 30


def test_an_la_only_fork_may_hold_more_tasks_than_the_episode(default):
    _, setup, dataset = default
    wh = Warehouse(setup)
    wh.reset(dataset)
    play(wh, aging(), 500)
    assert wh.next_decision()
    origin, dest = setup.layout.origins[:40].astype(np.int64), setup.layout.destinations[-40:].astype(np.int64)
    assert (origin != dest).all()
    # 40 drawn tasks beyond the few left: the fork plays them all and counts each delivery.
    fork = wh.fork("la_only", lambda t, arrivals, buffered: (np.full(40, t + 1), origin, dest))
    assert fork.n_tasks == wh.la.head + 40 > 505
    play(fork, aging())
    assert fork.summary()["delivered"] == wh.la.head + 40


class Legal(Observer):
    """Checks the fleet's fields against Fleet's table at every step (`advance`) and, called by the
    loop, after every decision."""

    def __init__(self):
        self.checks = 0

    def check(self, wh):
        assert wh.fleet.violations() == []
        self.checks += 1

    def advance(self, wh, events, until):
        self.check(wh)


@pytest.mark.parametrize("layout, fleet", [("open64", 30), ("sorting64", 30)])
def test_the_fleet_fields_stay_legal_at_every_step(compose_cfg, layout, fleet):
    cfg = compose_cfg(f"layout={layout}", f"fleet={fleet}", "tasks=200")
    setup = build(cfg).setup
    dataset = generate(load_option("dataset", "gauss"), 200, setup.layout, fleet, True, 4)
    legal, policy, wh = Legal(), aging(), Warehouse(setup)
    wh.reset(dataset, legal)
    while wh.next_decision():
        view = wh.view()
        wh.decide(policy.choose(view).slot, view)
        legal.check(wh)
    assert wh.summary()["delivered"] == 200 and legal.checks > 400


def test_a_stale_view_is_refused(default):
    _, setup, dataset = default
    wh = Warehouse(setup)
    wh.reset(dataset)
    assert wh.next_decision()
    view = wh.view()
    wh.decide(0, view)
    assert wh.next_decision()
    with pytest.raises(RuntimeError, match="the view is of decision 0"):
        wh.decide(0, view)


def test_a_saved_episode_without_a_part_s_array_is_refused_in_one_line(default):
    """A state saved by an older simulator (here without the metrics' `figures`) cannot be continued."""
    from heural.errors import ConfigError

    _, setup, dataset = default
    wh = Warehouse(setup)
    wh.reset(dataset)
    wh.play(aging(), 10)
    state = wh.state_dict()
    del state["metrics"]["figures"]
    with pytest.raises(ConfigError, match="no figures for its EpisodeMetrics"):
        Warehouse(setup).load_state_dict(state)
