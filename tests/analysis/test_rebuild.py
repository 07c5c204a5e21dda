"""make results' driver: each finished folder skipped, a stopped run continued, an evaluation stopped before its first
row restarted."""

import pandas as pd
import pytest
from omegaconf import OmegaConf

from analysis import rebuild
from heural.finished_episodes import FILE as FINISHED

# A run small enough for a test, on the development stream.
TINY = ("policy=fifo", "tasks=40", "fleet=4", "eval.lists=1", "eval.baselines=[]", "eval.record=0", "eval.rrd=false",
        "eval.test_seed=7357")


def test_the_plan_holds_every_results_folder_once_and_transfer_after_its_checkpoints():
    folders = [folder for folder, _ in rebuild.RUNS]
    assert len(folders) == len(set(folders)) == 12 + 4 + 2 + 2 + 12 + 12 + 8 + 4 + 12 + 4 + 2 * (2 + 3 + 3)
    for i, (folder, overrides) in enumerate(rebuild.RUNS):
        checkpoint = [o for o in overrides if o.startswith("policy.checkpoint=")]
        if checkpoint:
            source = checkpoint[0].split("{out}/")[1].split("/checkpoints")[0]
            assert folders.index(source) < i, folder
    randomized = [f for f in folders if f.startswith(("random/", "rollout_la_only/"))]
    assert {f.rsplit("_seed-", 1)[1] for f in randomized} == {"0", "1", "2"}


def test_the_tuned_agent_is_the_search_best_trained_again_on_four_seeds():
    tuned = [(f, o) for f, o in rebuild.RUNS if f.startswith("ppo_tuned/")]
    best = OmegaConf.load(rebuild.SEARCH_BEST)
    assert [f.rsplit("_seed-", 1)[1] for f, _ in tuned] == ["0", "1", "2", "3"]
    for folder, overrides in tuned:
        assert set(best.overrides.split()) <= set(overrides) and rebuild.trains(overrides)
        assert "eval.baselines=[lifo,fifo,bruteforce_aging]" in overrides


def test_only_training_runs_continue():
    assert rebuild.trains(("dataset=gauss", "seed=1"))
    assert rebuild.trains(("experiment=table1_gauss", "agent=pairnet"))
    assert not rebuild.trains(("agent=pairnet", "trainer.episodes=0", "policy.checkpoint=x"))
    assert not rebuild.trains(("policy=rollout",))


def test_a_stopped_training_run_is_continued(tmp_path):
    (tmp_path / "t" / "checkpoints").mkdir(parents=True)
    assert rebuild.command(tmp_path, "t", ("seed=0",))[-2:] == ["resume=true", f"hydra.run.dir={tmp_path / 't'}"]
    assert "resume=true" not in rebuild.command(tmp_path, "fresh", ("seed=0",))


def test_an_evaluation_stopped_after_some_episodes_is_continued(tmp_path):
    stopped = tmp_path / "rules" / "tiny"
    stopped.mkdir(parents=True)
    assert "resume=true" not in rebuild.command(tmp_path, "rules/tiny", TINY)
    (stopped / FINISHED).write_text("{}\n")
    assert rebuild.command(tmp_path, "rules/tiny", TINY)[-2:] == ["resume=true", f"hydra.run.dir={stopped}"]


def test_a_finished_folder_is_skipped_and_a_stopped_evaluation_restarted(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(rebuild, "RUNS", [("rules/tiny", TINY)])
    stale = tmp_path / "rules" / "tiny" / "episodes"
    stale.mkdir(parents=True)
    assert rebuild.main(["--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert out.startswith("restart rules/tiny: an evaluation stopped before its first row was kept\n")
    assert "done rules/tiny" in out and not stale.exists()
    rows = pd.read_parquet(tmp_path / "rules" / "tiny" / "eval.parquet")
    assert len(rows) == 3 and set(rows.policy) == {"fifo"}
    assert rebuild.main(["--out", str(tmp_path)]) == 0
    assert capsys.readouterr().out == ""


def test_only_that_matches_nothing_is_one_line_and_exit_code_2(capsys):
    with pytest.raises(SystemExit) as stop:
        rebuild.main(["--only", "nothing/*"])
    assert stop.value.code == 2
    assert capsys.readouterr().err.strip().startswith("error: --only nothing/*: matches no folder of --list")
