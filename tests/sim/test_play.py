"""A rule played by the compiled loop (`Warehouse.play`) is the episode its policy plays in Python, to the bit:
the same decisions, costs and realized figures, and the same state at every point it stops."""

import numpy as np
import pytest

from heural.build import build, list_seed
from heural.config import load_option
from heural.policies import make_policy
from heural.policies.base import Choice, Policy
from heural.policies.baselines import Fifo
from heural.sim.episode.events import DECISION, PLAN
from heural.sim.episode.observer import Observer
from heural.sim.episode.warehouse import Warehouse
from heural.sim.rules import allocation
from heural.sim.rules.reward import RewardParams, step_costs
from heural.sim.world.datasets import generate

RULES = ("fifo", "lifo", "bruteforce", "greedy_cost", "bruteforce_aging")


class InPython(Policy):
    """`rule`'s policy without its compiled twin: `Warehouse.play` takes each of its decisions in Python."""

    def __init__(self, policy: Policy):
        self.policy, self.name = policy, policy.name

    def choose(self, view) -> Choice:
        return self.policy.choose(view)


def setup_of(compose_cfg, *overrides: str, tasks: int = 200):
    run = build(compose_cfg(f"tasks={tasks}", *overrides))
    dataset = generate(load_option("dataset", "gauss"), tasks, run.setup.layout, run.setup.fleet,
                       run.setup.params.charging, list_seed(7357, "gauss", 0))
    return run.setup, dataset


def played(setup, dataset, policy, decisions: int | None = None) -> Warehouse:
    wh = Warehouse(setup)
    wh.reset(dataset)
    wh.play(policy, decisions)
    return wh


def same_state(a: Warehouse, b: Warehouse) -> None:
    assert a.state_dict() == b.state_dict()
    assert a.summary() == b.summary()


@pytest.mark.parametrize("planner", ["astar", "pibt"])
@pytest.mark.parametrize("charging", ["true", "false"])
def test_every_rule_played_compiled_is_its_episode_in_python(compose_cfg, planner, charging):
    setup, dataset = setup_of(compose_cfg, f"planner={planner}", f"charging={charging}",
                              "battery.discharge_per_move=0.2")
    for name in RULES:
        policy = make_policy(load_option("policy", name))
        assert policy.rule is not None
        python = played(setup, dataset, InPython(policy))
        # The compiled play never asks the policy.
        asked = []
        choose = policy.choose
        policy.choose = lambda view: asked.append(1) or choose(view)
        compiled = played(setup, dataset, policy)
        same_state(compiled, python)
        assert compiled.metrics.delivered == compiled.metrics.decisions == 200 and asked == []


def test_a_fork_that_plays_a_horizon_stops_where_the_python_loop_stops(compose_cfg):
    """From decisions 0, 37 and 150 on, 20 decisions compiled and in Python leave the same fork; near the end,
    play stops once every task is chosen."""
    setup, dataset = setup_of(compose_cfg)
    policy = make_policy(load_option("policy", "bruteforce_aging"))
    wh = Warehouse(setup)
    wh.reset(dataset)
    for at in (0, 37, 150, 195):
        wh.play(InPython(policy), at - wh.metrics.decisions)
        assert wh.next_decision() and wh.metrics.decisions == at
        compiled, python = wh.fork(), wh.fork()
        compiled.play(policy, 20)
        python.play(InPython(policy), 20)
        same_state(compiled, python)
        assert compiled.metrics.decisions == min(at + 20, 200)
        assert wh.metrics.decisions == at


def test_a_decision_whose_robot_needs_a_wider_queue_is_taken_in_python_and_the_play_goes_on(compose_cfg):
    """With 6 tasks outstanding per robot, queues outgrow their first 4 places: the loop leaves those
    decisions to Python (which widens the queue), and the episode is still the Python one."""
    setup, dataset = setup_of(compose_cfg, "sim.outstanding_per_robot=6")
    policy = make_policy(load_option("policy", "bruteforce"))
    compiled = played(setup, dataset, policy)
    same_state(compiled, played(setup, dataset, InPython(policy)))
    assert compiled.fleet.queue.shape[1] > 4


class Rows(Observer):
    """Every row logged, with the cells, LA ids and probabilities it points to, as plain tuples."""

    def __init__(self):
        self.rows = []

    def advance(self, wh, events, until):
        for row in events.rows:
            fields = tuple(row[name].item() for name in ("t", "kind", "task", "robot", "state", "action", "trto",
                                                         "ttgt", "penalty", "cost"))
            self.rows.append(fields + (tuple(events.ints[row["lo"]:row["hi"]].tolist()),
                                       tuple(events.floats[row["plo"]:max(row["phi"], row["plo"])].tolist())))


@pytest.mark.parametrize("planner", ["astar", "pibt"])
@pytest.mark.parametrize("name", RULES)
def test_a_watched_episode_plays_compiled_and_logs_what_python_logs(compose_cfg, planner, name):
    """An observer does not stop the compiled play: the rule's `choose` is never asked, and the log holds
    the rows the decisions taken in Python log (each task event, plan and decision, in the same order)."""
    setup, dataset = setup_of(compose_cfg, f"planner={planner}", "charging=true", "battery.discharge_per_move=0.2",
                              tasks=120)
    policy = make_policy(load_option("policy", name))
    logged = {}
    for how, player in (("python", InPython(policy)), ("compiled", policy)):
        asked = []
        if how == "compiled":
            policy.choose = lambda view: asked.append(view)
        wh, logged[how] = Warehouse(setup), Rows()
        wh.reset(dataset, logged[how])
        wh.play(player)
        assert not asked and wh.metrics.delivered == 120
    kinds = [row[1] for row in logged["python"].rows]
    # A*'s every task's two legs at least; PIBT plans no legs, it moves the robots a step at a time.
    assert kinds.count(DECISION) == 120 and kinds.count(PLAN) >= (240 if planner == "astar" else 0)
    assert logged["compiled"].rows == logged["python"].rows


# The rules on one decision of 3 slots x 2 robots, chosen at step 100 (t_threshold 75, lead 10).
COMPLETION = np.array([[50, 40], [40, 60], [45, 41]], dtype=np.int64)
TRTO = np.array([[9, 3], [2, 8], [1, 1]], dtype=np.int64)
T_EXEC = np.array([[10, 10], [30, 30], [20, 20]], dtype=np.int64)
REWARD = np.array([0.75, 1.0, 25.0, 75.0])


@pytest.mark.parametrize("rule,lead,t_stamp,slot", [
    (allocation.FIFO, 0, [90, 50, 95], 0),
    (allocation.LIFO, 0, [90, 50, 95], 2),
    # (0, 1) and (1, 0) both finish at 40: the lower slot.
    (allocation.BRUTEFORCE, 0, [90, 50, 95], 0),
    # Costs: slot 0 (robot 1) 3 + 0.75 x (10 - 90) = -57; slot 1 (robot 0) 2 + 0.75 x (30 - 20) + 25 = 34.5;
    # slot 2 (robot 1) 1 + 0.75 x (20 - 100) = -59.
    (allocation.GREEDY_COST, 0, [90, 20, 100], 2),
    # Ages 10, 30, 5: none within [65, 75], so bruteforce's slot 0.
    (allocation.BRUTEFORCE_AGING, 10, [90, 70, 95], 0),
    # Ages 35, 70, 32: slot 1 is due.
    (allocation.BRUTEFORCE_AGING, 10, [65, 30, 68], 1),
    # Ages 70, 74, 80: slots 0 and 1 are due, the older (1) first; 80 is past the threshold, left to bruteforce.
    (allocation.BRUTEFORCE_AGING, 10, [30, 26, 20], 1),
])
def test_each_rule_takes_its_slot(rule, lead, t_stamp, slot):
    stamps = np.array(t_stamp, dtype=np.int64)
    assert allocation.choose(rule, lead, COMPLETION, TRTO, T_EXEC, stamps, 3, 100, REWARD) == slot


def test_bruteforce_reads_only_the_first_size_slots():
    completion = np.array([[50, 41], [40, 60], [1, 1]], dtype=np.int64)
    assert allocation.bruteforce(completion, 2) == 1
    assert allocation.bruteforce(completion, 3) == 2


def test_a_subclass_with_its_own_choose_decides_in_python():
    class Newest(Fifo):
        def choose(self, view):
            return Choice(view.la_size - 1)

    assert Fifo().rule is not None and Newest().rule is None


def test_the_kernels_choose_as_the_numpy_rules_did_on_ties_and_copies():
    """The rules as numpy wrote them before their kernels (argmin over the flattened completion, argmax of
    the due ages, argmin of equation 1's totals), on 2,000 random decisions of small integers (many
    ties), the last slots copies of slot 0 as a short LA pads them."""
    rng = np.random.default_rng(5)
    reward = np.array([0.75, 1.0, 25.0, 75.0])
    for _ in range(2000):
        k, n, size = 5, int(rng.integers(1, 4)), int(rng.integers(1, 6))
        completion, trto, t_exec = (rng.integers(0, 4, (k, n)) for _ in range(3))
        t_stamp = rng.integers(0, 100, k)
        for a in (completion, trto, t_exec, t_stamp):
            a[size:] = a[0]
        now, lead = 100, int(rng.integers(0, 30))
        assert allocation.bruteforce(completion, k) == int(np.argmin(completion, axis=None)) // n
        j = np.argmin(completion, axis=1)
        *_, cost = step_costs(trto[np.arange(k), j], t_exec[np.arange(k), j], t_stamp, now, RewardParams())
        assert allocation.greedy_cost(completion, trto, t_exec, t_stamp, k, now, reward) == int(np.argmin(cost))
        age = now - t_stamp
        due = (age >= 75 - lead) & (age <= 75)
        aged = int(np.argmax(np.where(due, age, -1))) if due.any() else int(np.argmin(completion, axis=None)) // n
        assert allocation.bruteforce_aging(completion, t_stamp, k, now, 75, lead) == aged
        # Over the real tasks only, the same slot.
        for rule in (allocation.BRUTEFORCE, allocation.GREEDY_COST, allocation.BRUTEFORCE_AGING):
            assert allocation.choose(rule, lead, completion, trto, t_exec, t_stamp, size, now, reward) == \
                allocation.choose(rule, lead, completion, trto, t_exec, t_stamp, k, now, reward)


def test_without_the_all_pairs_table_every_decision_goes_through_python(compose_cfg):
    """A map too large for the all-pairs table (here: the table taken away) has the loop search each distance
    row it needs, and leaves every decision to Python: the same episode, the rule asked at every one (20)."""
    setup, dataset = setup_of(compose_cfg, tasks=20)
    policy = make_policy(load_option("policy", "bruteforce_aging"))
    expected = played(setup, dataset, policy)
    setup.__dict__["all_distances"] = np.zeros((0, 0), dtype=np.uint16)
    asked = []
    choose = policy.choose
    policy.choose = lambda view: asked.append(1) or choose(view)
    same_state(played(setup, dataset, policy), expected)
    assert len(asked) == 20
