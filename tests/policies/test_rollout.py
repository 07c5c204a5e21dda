"""The rollout planner: hand-worked scores on the tiny floor, the real episode left alone, copies
tried once, the la_only sampler, determinism, bad keys, and a recorded run the validator passes.

The tiny floor is 8 x 5 with no obstacles: d is the Manhattan distance and a lone robot's legs
take exactly d steps, so a fork's costs can be worked out by hand.
"""

import dataclasses
import sys

import numpy as np
import pytest

from heural.build import build
from heural.config import load_option, typed
from heural.errors import ConfigError
from heural.policies import Choice, make_policy
from heural.policies.rollout import ArrivalStream, Rollout
from heural.run import main, run
from heural.sim.world.datasets import draw_tasks
from heural.sim.rules.params import SimParams
from heural.sim.rules.reward import RewardParams
from heural.policies.settings import Teacher, rule_options
from heural.sim.world.settings import UniformDataset

# Three tasks at t = 0 for one robot at (2, 0): (t_gen, ox, oy, dx, dy).
A, B, C = (0, 1, 0, 0, 0), (0, 3, 0, 1, 1), (0, 7, 4, 6, 4)
# The la_only sampler's distribution on the tiny floor.
UNIFORM = UniformDataset(name="tiny", low=0, high=40)
# A longer episode on the tiny floor: 3 robots, charging, arrivals over 40 steps.
TASKS = [(0, 1, 1, 6, 3), (0, 7, 0, 2, 4), (1, 3, 2, 3, 0), (2, 5, 4, 0, 1), (4, 2, 3, 7, 3), (5, 6, 1, 1, 0),
         (9, 0, 2, 5, 2), (12, 4, 4, 4, 0), (15, 7, 2, 1, 3), (18, 2, 0, 6, 4), (30, 1, 3, 7, 1), (31, 5, 0, 0, 0),
         (32, 3, 4, 3, 1), (40, 6, 2, 2, 2), (41, 0, 1, 7, 4)]
ROBOTS = [(2, 2, 31.0), (5, 2, 32.0), (7, 4, 33.0)]


def first_view(tiny_warehouse, tasks, t_threshold=75, la=3):
    """The decision at t = 0 of one robot at (2, 0), no charging."""
    wh = tiny_warehouse(SimParams(la=la, charging=False, reward=RewardParams(t_threshold=t_threshold)), tasks,
                        [(2, 0)])
    assert wh.next_decision()
    return wh.view()


def play(wh, policy) -> list[int]:
    """Run the episode with `policy`; the slots it chose."""
    slots = []
    while wh.next_decision():
        view = wh.view()
        slots.append(policy.choose(view).slot)
        wh.decide(slots[-1], view)
    return slots


@pytest.mark.parametrize("t_threshold, horizon, expected", [
    # From (2, 0) at t = 0: A takes 1 + 1 steps (TRTO 1), B 1 + 3 (TRTO 1), C 9 + 1 (TRTO 9).
    # horizon 0: the slot's step cost, and every task left has age 0.
    (75, 0, [1.0, 1.0, 9.0]),
    # horizon 1, base bruteforce, then the terminal charge 0.75 x age of the task left:
    #   A; at t = 2 from (0, 0) B (completion 8 < C's 14): 3 + 0.75 x 2; C left, age 2:   1 + 4.5 + 1.5 = 7
    #   B; at t = 4 from (1, 1) A (6 < 14): 1 + 0.75 x 4; C left, age 4:                   1 + 4 + 3 = 8
    #   C; at t = 10 from (6, 4) A and B tie at 20, A is the lower slot: 9 + 7.5; B, age 10: 9 + 16.5 + 7.5 = 33
    (75, 1, [7.0, 8.0, 33.0]),
    # t_threshold 3: a task chosen or left after more than 3 steps also costs p = 25.
    #   B's fork: A chosen at age 4 (+25), C left at age 4 (+25):   8 + 50 = 58
    #   C's fork: A chosen at age 10 (+25), B left at age 10 (+25): 33 + 50 = 83
    (3, 1, [7.0, 58.0, 83.0]),
])
def test_scores_are_the_forks_equation_1_cost_plus_the_terminal_charge(tiny_warehouse, t_threshold, horizon,
                                                                        expected):
    view = first_view(tiny_warehouse, [A, B, C], t_threshold)
    np.testing.assert_array_equal(view.estimates.completion[:, 0], [2, 4, 10])
    rollout = make_policy(rule_options("rollout", base="bruteforce", horizon=horizon))
    assert rollout.scores(view).tolist() == expected
    assert rollout.choose(view).slot == int(np.argmin(expected))


def test_the_rollout_takes_a_later_task_than_its_base_and_the_episode_is_cheaper(tiny_warehouse):
    """A (done at t = 2, at (0, 0)) or B (done at t = 4, at (1, 1)) first, from (2, 0):
    A then B costs 1 + (3 + 0.75 x 2) = 5.5; B then A costs 1 + (1 + 0.75 x 4) = 5.
    bruteforce_aging takes A, the earlier completion; the rollout sees that B leaves the robot
    next to A's origin."""
    params = SimParams(la=2, charging=False)
    view = first_view(tiny_warehouse, [A, B], la=2)
    assert make_policy(rule_options("bruteforce_aging")).choose(view).slot == 0
    rollout = make_policy(rule_options("rollout"))
    assert rollout.scores(view).tolist() == [5.5, 5.0] and rollout.choose(view).slot == 1
    costs = {}
    for name in ("bruteforce_aging", "rollout"):
        wh = tiny_warehouse(params, [A, B], [(2, 0)])
        play(wh, make_policy(rule_options(name)))
        costs[name] = wh.summary()["cost"]
    assert costs == {"bruteforce_aging": 5.5e-3, "rollout": 5.0e-3}


def test_ties_go_to_the_lower_slot(tiny_warehouse):
    view = first_view(tiny_warehouse, [A, B, C])
    assert make_policy(rule_options("rollout", horizon=0)).choose(view).slot == 0


@pytest.mark.parametrize("information", ["full", "arrived", "la_only"])
def test_the_rollout_leaves_the_real_episode_as_its_choices_alone_would(tiny_warehouse, information):
    params = SimParams(la=3, charging=True)
    wh = tiny_warehouse(params, TASKS, ROBOTS)
    samples = 2 if information == "la_only" else 1
    rollout = make_policy(rule_options("rollout", information=information, samples=samples, horizon=4), wh.setup, UNIFORM)
    rollout.reset(0)
    slots = play(wh, rollout)
    assert len(slots) == len(TASKS)
    replayed = tiny_warehouse(params, TASKS, ROBOTS)
    assert play(replayed, FixedSlots(slots)) == slots
    assert replayed.summary() == wh.summary()
    assert wh.summary()["delivered"] == len(TASKS) and wh.summary()["charging_visits"] > 0


class FixedSlots:
    """Takes the given slots in turn."""

    def __init__(self, slots):
        self.slots = iter(slots)

    def choose(self, view):
        return Choice(next(self.slots))


def counting(view):
    """`view` whose forks are logged: (sampler, the tasks it gave) per fork."""
    forks = []

    def fork(information, sampler):
        given = []
        forks.append((sampler, given))

        def logged(*known):
            given.append(sampler(*known))
            return given[-1]

        return view.fork(information, sampler and logged)

    return dataclasses.replace(view, _fork=fork), forks


def test_copies_of_slot_0_are_scored_once_as_slot_0(tiny_warehouse):
    view = first_view(tiny_warehouse, [A, B])
    assert (view.slots.tolist(), view.la_size) == ([0, 1, 0], 2)
    view, forks = counting(view)
    scores = make_policy(rule_options("rollout", base="bruteforce")).scores(view)
    assert scores.tolist() == [5.5, 5.0, 5.5] and len(forks) == 2


def test_a_lone_task_is_taken_without_a_fork(tiny_warehouse):
    view, forks = counting(first_view(tiny_warehouse, [A]))
    assert view.slots.tolist() == [0, 0, 0]
    assert make_policy(rule_options("rollout")).choose(view).slot == 0 and forks == []


def test_la_only_forks_of_every_slot_share_each_draw(tiny_warehouse):
    wh = tiny_warehouse(SimParams(la=3, charging=False), [A, B, C, (30, 0, 0, 7, 4), (35, 4, 2, 0, 3)], [(2, 0)])
    assert wh.next_decision()
    view, forks = counting(wh.view())
    rollout = make_policy(rule_options("rollout", information="la_only", samples=4), wh.setup, UNIFORM)
    rollout.reset(1)
    rollout.scores(view)
    assert len(forks) == 3 * 4
    samplers = [sampler for sampler, _ in forks]
    assert samplers[:4] * 3 == samplers and len(set(map(id, samplers[:4]))) == 4
    # The tasks behind the LA are drawn once per sample, and every slot's fork gets them.
    draws = [given for _, given in forks]
    for s in range(4):
        for slot in (1, 2):
            assert len(draws[4 * slot + s]) == 1
            for a, b in zip(draws[s][0], draws[4 * slot + s][0]):
                np.testing.assert_array_equal(a, b)
    assert not np.array_equal(draws[0][0][0], draws[1][0][0])


def test_the_arrival_stream_keeps_the_buffer_and_continues_at_the_latest_rate(tiny_warehouse):
    layout = tiny_warehouse(SimParams(), [A], [(2, 0)]).layout
    sampler = ArrivalStream(UNIFORM, layout, count=4)
    sampler.reset(5)
    arrivals = np.array([0, 0, 1, 2, 4, 5, 9])
    t_gen, origin, dest = sampler(10, arrivals, 2)
    # The two buffered tasks at their arrival times; then two after t = 10 at the rate of the latest 4
    # arrivals, 4 in the 8 steps since t = 2: exponential gaps of mean 2.
    rng = np.random.default_rng(5)
    gaps = rng.exponential(2.0, size=2)
    _, o, d, _ = draw_tasks("uniform", {"low": 0, "high": 40}, 4, layout, rng)
    np.testing.assert_array_equal(t_gen, [5, 9, *(11 + np.floor(np.cumsum(gaps)))])
    np.testing.assert_array_equal(origin, o)
    np.testing.assert_array_equal(dest, d)
    assert (origin != dest).all() and t_gen.dtype == origin.dtype == np.int64
    # A buffer as long as the draw: nothing arrives later.
    np.testing.assert_array_equal(sampler(10, arrivals, 6)[0], [0, 1, 2, 4])
    # The same draw 100 steps later: the stream has stopped, and the next arrivals are further off.
    sampler.reset(5)
    late = sampler(110, arrivals, 0)[0]
    sampler.reset(5)
    soon = sampler(10, arrivals, 0)[0]
    assert (late - 110 > soon - 10).all() and (np.diff(late) >= np.diff(soon)).all()


def test_the_same_seed_gives_the_same_episode(tiny_warehouse):
    params = SimParams(la=3, charging=True)
    runs = []
    for seed in (3, 3):
        wh = tiny_warehouse(params, TASKS, ROBOTS)
        rollout = make_policy(rule_options("rollout", information="la_only", samples=2, base="random", horizon=3), wh.setup, UNIFORM)
        rollout.reset(seed)
        runs.append((play(wh, rollout), wh.summary()))
    assert runs[0] == runs[1]


@pytest.mark.parametrize("keys, message", [
    ({"base": "ppo"}, "policy rollout: policy.base='ppo' is not a rule; allowed fifo, lifo, bruteforce, random, "
                      "greedy_cost, bruteforce_aging"),
    ({"base": "rollout"}, "policy.base='rollout' is not a rule"),
    ({"horizon": -1}, "policy rollout: policy.horizon=-1 is out of range; allowed an integer >= 0"),
    ({"horizon": 2.5}, "policy.horizon=2.5 is out of range"),
    ({"horizon": True}, "policy.horizon=True is out of range"),
    ({"information": "all"}, "policy rollout: policy.information='all' is unknown; allowed full, arrived, la_only"),
    ({"samples": 0}, "policy rollout: policy.samples=0 is out of range; allowed an integer >= 1"),
    ({"samples": 4}, "policy.samples=4 averages redrawn futures, but information=arrived forks are exact; "
                     "allowed 1, or information=la_only"),
    ({"information": "la_only"}, "information=la_only draws tasks from the run's dataset config and layout"),
    ({"depth": 3}, "policy rollout: unknown keys ['depth'], missing keys []; allowed keys base, horizon, information, "
                   "name, samples"),
])
def test_bad_keys_are_one_clear_config_error(keys, message):
    with pytest.raises(ConfigError) as err:
        make_policy(typed("policy", {"name": "rollout", **keys}))
    assert message in str(err.value)


def test_a_bad_key_on_the_command_line_is_one_line_and_exit_code_2(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(sys, "argv", ["heural.run", "policy=rollout", "policy.horizon=-1", "tasks=20", "fleet=4",
                                      "eval.baselines=[]", f"hydra.run.dir={tmp_path / 'run'}"])
    with pytest.raises(SystemExit) as exit_:
        main()
    err = capsys.readouterr().err
    assert exit_.value.code == 2 and "Traceback" not in err
    assert err.splitlines() == ["error: policy rollout: policy.horizon=-1 is out of range; allowed an integer >= 0"]


@pytest.mark.parametrize("policy, name", [(["policy=rollout", "policy.horizon=5"], "rollout"),
                                          (["policy=rollout", "policy.horizon=3", "policy.information=la_only",
                                            "policy.samples=2"], "rollout_la_only")])
def test_recorded_rollout_episodes_pass_the_validator(compose_cfg, tmp_path, policy, name):
    # evaluate() runs the validator on every recording and raises on any violation.
    frame = run(compose_cfg(*policy, "tasks=30", "eval.baselines=[bruteforce_aging]"), tmp_path)
    rows = frame[frame["policy"] == name]
    assert len(rows) == 3 and rows["recorded"].all() and (rows["delivered"] == 30).all()
    assert len(list((tmp_path / "episodes").glob(f"{name}_*.mcap"))) == 3


def test_each_information_mode_has_its_own_name_in_the_tables():
    assert [Rollout(Teacher(information=mode)).name for mode in ("arrived", "full")] == ["rollout", "rollout_full"]


def test_the_la_only_reference_is_a_baseline_by_its_own_name(compose_cfg):
    # eval.baselines=[rollout_la_only] loads conf/policy/rollout_la_only.yaml: the setting chosen on validation.
    built = build(compose_cfg())
    policy = make_policy(load_option("policy", "rollout_la_only"), built.setup, built.config.dataset)
    assert (policy.name, policy.information, policy.horizon, policy.samples) == ("rollout_la_only", "la_only", 5, 4)
