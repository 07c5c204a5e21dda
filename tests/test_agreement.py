"""python -m heural.agreement: the share of an agent's decisions each rule would have taken too."""

import subprocess
import sys

import pytest

from heural.agreement import agreement
from heural.build import build
from heural.config import load_option
from heural.evaluate import eval_sets
from heural.policies import make_policy
from heural.run import run


def test_a_rule_agrees_with_itself_on_every_decision(compose_cfg):
    cfg = compose_cfg()
    built = build(cfg)
    fifo, bruteforce = (make_policy(load_option("policy", name)) for name in ("fifo", "bruteforce"))
    shares, entropy = agreement(built.setup, bruteforce, {"fifo": fifo, "bruteforce": bruteforce},
                                eval_sets(built)[0].lists)
    assert shares["bruteforce"] == 1.0 and 0 < shares["fifo"] < 1
    assert entropy == 0.0  # rules give no probabilities


def test_the_command_reports_a_trained_checkpoint(compose_cfg, tmp_path):
    tiny = ["tasks=30", "trainer.episodes=2", "trainer.num_steps=16", "trainer.num_envs=2", "trainer.validate_every=2",
            "trainer.validation_lists=1"]
    run(compose_cfg("policy=ppo", *tiny), tmp_path)
    done = subprocess.run([sys.executable, "-m", "heural.agreement", str(tmp_path / "checkpoints" / "best.pt"),
                           "tasks=30", "fleet=4", "eval.lists=1"], capture_output=True, text=True, timeout=300)
    # No eval.test_seed given, and the suite refuses the sealed stream: the development set is the default.
    assert done.returncode == 0, done.stderr
    lines = done.stdout.splitlines()
    assert lines[0].endswith("test set similar (1 lists): the agent's task is the one of")
    assert [line.split()[0] for line in lines[1:6]] == ["fifo", "lifo", "bruteforce", "greedy_cost", "bruteforce_aging"]
    assert "mean entropy of its choices" in lines[6]


@pytest.mark.parametrize("args, fragment", [([], "usage"), (["missing.pt"], "missing.pt: file not found")])
def test_bad_input_gives_one_line_and_exit_2(args, fragment, tmp_path):
    done = subprocess.run([sys.executable, "-m", "heural.agreement", *args], capture_output=True, text=True,
                          timeout=300, cwd=tmp_path)
    assert done.returncode == 2 and len(done.stderr.strip().splitlines()) == 1 and fragment in done.stderr
