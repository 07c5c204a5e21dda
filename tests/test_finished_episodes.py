"""A killed evaluation loses no finished episode (heural.finished_episodes): resume=true plays only the rest,
and the rows are those of a run never killed; a resume under another config, or over a file that is not an
evaluation's rows, is refused in one line."""

import json

import pandas as pd
import pytest
from hydra import compose, initialize_config_dir

import heural.evaluate
from heural.config import CONF_DIR
from heural.errors import ConfigError
from heural.finished_episodes import FILE
from heural.record import load_episode
from heural.run import run
from tests.conftest import SMALL

# Wall-clock figures: the only columns two runs of one config may disagree on.
TIMING = ["seconds", "s_per_task", "decisions_per_s"]
# A randomized policy beside a rule, 3 test sets x 2 lists x 2 policies = 12 episodes, the first list of each
# test set recorded: every kind of row, and draws that depend on the episode's own reset alone.
RUN = ("policy=random", "eval.baselines=[greedy_cost]", "seed=3", "eval.lists=2")
EPISODES = 12
# The episode as heural.evaluate plays it, before any test wraps it.
PLAY = heural.evaluate.run_episode


class Stop(Exception):
    """What the kill is in these tests: an exception out of the evaluation after `after` episodes."""


def counting(monkeypatch, after: int | None = None) -> list:
    """Count the episodes heural.evaluate plays (the list's length); stop the run at episode `after` + 1."""
    played = []

    def run_episode(*args, **kwargs):
        if after is not None and len(played) == after:
            raise Stop
        played.append(1)
        return PLAY(*args, **kwargs)

    monkeypatch.setattr(heural.evaluate, "run_episode", run_episode)
    return played


def cfg(*overrides: str):
    """RUN's composed config, with `overrides`."""
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
        return compose("config", overrides=[*SMALL, *RUN, *overrides], return_hydra_config=False)


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The folder of the run never killed."""
    folder = tmp_path_factory.mktemp("reference")
    run(cfg(), folder)
    return folder


def killed(tmp_path, monkeypatch, after: int):
    """A folder whose evaluation was stopped after `after` episodes."""
    folder = tmp_path / "run"
    counting(monkeypatch, after)
    with pytest.raises(Stop):
        run(cfg(), folder)
    return folder


def test_a_killed_evaluation_plays_only_the_rest_and_gives_the_rows_of_a_run_never_killed(reference, tmp_path,
                                                                                           monkeypatch):
    done = reference
    folder = killed(tmp_path, monkeypatch, after=5)
    lines = (folder / FILE).read_text().splitlines()
    assert len(lines) == 1 + 5 and not (folder / "eval.parquet").exists()
    assert json.loads(lines[0])["config"]["seed"] == 3
    # A kill while a row was being written leaves a torn last line: its episode is played again.
    with open(folder / FILE, "a") as f:
        f.write('{"policy": "rand')
    with pytest.raises(ConfigError, match=rf"holds an earlier run \({FILE}, episodes\)"):
        run(cfg(), folder)

    played = counting(monkeypatch)
    frame = run(cfg("resume=true"), folder)
    assert len(played) == EPISODES - 5
    expected = pd.read_parquet(done / "eval.parquet")
    pd.testing.assert_frame_equal(pd.read_parquet(folder / "eval.parquet").drop(columns=TIMING),
                                  expected.drop(columns=TIMING), check_exact=True)
    pd.testing.assert_frame_equal(frame.drop(columns=TIMING), expected.drop(columns=TIMING), check_exact=True,
                                  check_dtype=False)
    assert not (folder / FILE).exists()
    # The episodes recorded before the kill are kept as they were; the one recorded after it is the same
    # episode, whose header's config says it ran under resume=true.
    recorded = sorted(p.name for p in (done / "episodes").iterdir())
    assert sorted(p.name for p in (folder / "episodes").iterdir()) == recorded
    assert recorded == ["random_gauss_0.mcap", "random_gauss_moderate_0.mcap", "random_uniform_0.mcap"]
    for name in recorded[:2]:
        assert (folder / "episodes" / name).read_bytes() == (done / "episodes" / name).read_bytes(), name
    again, first = (load_episode(f / "episodes" / recorded[2]) for f in (folder, done))
    assert again.episode["config"] == {**first.episode["config"], "resume": True}
    assert (again.decisions, again.plans, again.summary) == (first.decisions, first.plans, first.summary)
    assert len(json.loads((folder / "provenance.json").read_text())["resumed"]) == 1
    # Finished now: nothing is left to continue.
    with pytest.raises(ConfigError, match="resume=true continues a stopped run"):
        run(cfg("resume=true"), folder)


def test_a_resume_under_another_config_is_refused_and_leaves_the_rows(tmp_path, monkeypatch):
    folder = killed(tmp_path, monkeypatch, after=3)
    before = (folder / FILE).read_bytes()
    changed = r"\(seed: 3 then, 4 now, trainer.seed: 3 then, 4 now\); nothing but resume may change"
    with pytest.raises(ConfigError, match=rf"was evaluated with another config {changed}"):
        run(cfg("resume=true", "seed=4"), folder)
    assert (folder / FILE).read_bytes() == before


def test_a_file_that_is_not_an_evaluations_rows_is_refused(tmp_path, monkeypatch):
    folder = killed(tmp_path, monkeypatch, after=2)
    lines = (folder / FILE).read_text().splitlines()
    (folder / FILE).write_text("\n".join([lines[0], "not json", *lines[1:]]) + "\n")
    with pytest.raises(ConfigError, match="is not a stopped evaluation's rows; move it aside"):
        run(cfg("resume=true"), folder)


def test_resume_needs_a_stopped_run(tmp_path):
    with pytest.raises(ConfigError, match=f"resume=true continues a stopped run: .* or an evaluation's {FILE}"):
        run(cfg("resume=true"), tmp_path / "new")
