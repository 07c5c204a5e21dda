"""The seed streams: the sealed test stream is the default, the suite never evaluates on it, and a test
stream that could draw the training or validation lists is refused."""

import os
import zlib

import numpy as np
import pytest
from hydra import compose, initialize_config_dir

from heural.agent.dagger import TRAIN_STREAM
from heural.build import VALIDATION_STREAM as BUILD_VALIDATION
from heural.build import build, list_seed, validation_lists
from heural.compose import group_options
from heural.config import CONF_DIR, checked, load_option
from heural.errors import ConfigError
from heural.evaluate import DEVELOPMENT_ONLY, eval_sets
from heural.run import run
from heural.schema import (DEVELOPMENT_STREAM, SEALED_STREAM, TRAINING_STREAM, VALIDATION_STREAM, EvalConfig,
                           stream_name)
from tests.commandline import assert_one_line, main_in_process


def test_the_default_is_the_sealed_stream_with_25_lists():
    assert EvalConfig().test_seed == SEALED_STREAM == 481742732
    assert EvalConfig().lists == 25
    assert SEALED_STREAM not in (TRAINING_STREAM, VALIDATION_STREAM, DEVELOPMENT_STREAM)


def test_the_named_eval_options():
    # Composed without the suite's SMALL, which sets eval.test_seed and eval.lists itself.
    def eval_of(option):
        with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
            return checked(compose("config", overrides=[f"eval={option}", "policy=fifo"])).eval

    assert (eval_of("default").test_seed, eval_of("default").lists) == (SEALED_STREAM, 25)
    assert (eval_of("paper5").test_seed, eval_of("paper5").lists) == (SEALED_STREAM, 5)
    assert (eval_of("development").test_seed, eval_of("development").lists) == (DEVELOPMENT_STREAM, 25)
    assert (eval_of("default").stream, eval_of("validation").stream, eval_of("validation").lists) == \
        ("test", "validation", 5)


def test_the_streams_labels():
    assert [stream_name(s) for s in (SEALED_STREAM, DEVELOPMENT_STREAM, 99)] == ["sealed", "development", "99"]


def test_the_reserved_words_are_the_ones_the_lists_use():
    assert TRAINING_STREAM == TRAIN_STREAM == 1
    assert VALIDATION_STREAM == BUILD_VALIDATION == 2


@pytest.mark.parametrize("seed, whose", [(1, "DAgger's training lists'"), (2, "the validation lists'")])
def test_a_test_stream_that_could_draw_training_or_validation_lists_is_refused(seed, whose, tmp_path,
                                                                               monkeypatch, capsys):
    with pytest.raises(ConfigError, match=f"eval.test_seed={seed} is {whose} stream"):
        EvalConfig(test_seed=seed)
    monkeypatch.chdir(tmp_path)
    code, err = main_in_process(["policy=fifo", f"eval.test_seed={seed}"], monkeypatch, capsys)
    assert code == 2
    assert_one_line(err, f"eval.test_seed={seed} is {whose} stream")
    assert not (tmp_path / "runs").exists()


def test_the_shipped_datasets_lists_cannot_be_a_ppo_training_seed():
    """A PPO list's seed is one integer below 2^63 - 1: as SeedSequence words (lo, hi) with hi < 2^31, the same
    as (lo, hi, 0). A fixed list's middle word is its dataset's crc32: at or above 2^31, none can match."""
    for name in group_options("dataset"):
        assert zlib.crc32(load_option("dataset", name).name.encode()) >= 2**31, name
    lo, hi = 5, 7
    assert (np.random.SeedSequence(lo + (hi << 32)).generate_state(4) ==
            np.random.SeedSequence((lo, hi, 0)).generate_state(4)).all()


def test_the_suite_never_evaluates_on_the_sealed_stream(compose_cfg):
    assert os.environ[DEVELOPMENT_ONLY] == "1"
    assert checked(compose_cfg()).eval.test_seed == DEVELOPMENT_STREAM


def test_the_sealed_stream_is_refused_before_a_list_is_drawn(compose_cfg, monkeypatch, tmp_path, capsys):
    def no_list(*args, **kwargs):
        raise AssertionError("a sealed list was drawn")

    monkeypatch.setattr("heural.evaluate.generate", no_list)
    built = build(compose_cfg(f"eval.test_seed={SEALED_STREAM}"))
    with pytest.raises(ConfigError, match=f"{DEVELOPMENT_ONLY}=1 refuses the sealed test stream"):
        eval_sets(built)
    monkeypatch.chdir(tmp_path)
    code, err = main_in_process(["policy=fifo", "tasks=20", "fleet=2", f"eval.test_seed={SEALED_STREAM}",
                                 f"hydra.run.dir={tmp_path / 'run'}"], monkeypatch, capsys)
    assert code == 2
    assert_one_line(err, "refuses the sealed test stream")
    assert not (tmp_path / "run" / "eval.parquet").exists()


def test_the_rows_name_their_stream(compose_cfg, tmp_path):
    frame = run(compose_cfg("tasks=20", "eval.record=0", "eval.rrd=false"), tmp_path / "dev")
    assert set(frame["stream"]) == {"development"}
    other = run(compose_cfg("tasks=20", "eval.record=0", "eval.rrd=false", "eval.test_seed=99"), tmp_path / "other")
    assert set(other["stream"]) == {"99"}
    assert list_seed(99, "gauss", 0) == (99, zlib.crc32(b"gauss"), 0)


def test_eval_validation_plays_the_validation_lists_and_labels_them(compose_cfg, tmp_path):
    # The suite's config sets the development stream; eval.stream=validation takes the default test_seed back.
    cfg = compose_cfg("tasks=20", "eval.record=0", "eval.rrd=false", "eval.lists=2", "eval.sets=[similar]",
                      f"eval.test_seed={SEALED_STREAM}", "eval.stream=validation")
    built = build(cfg)
    played = eval_sets(built)[0].lists
    trained_on = validation_lists(built)
    for a, b in zip(played, trained_on[:2], strict=True):
        assert a.tasks.equals(b.tasks) and a.robots.equals(b.robots)
    frame = run(cfg, tmp_path / "validation")
    assert set(frame["stream"]) == {"validation"} and len(frame) == 2 * (1 + len(built.config.eval.baselines))


def test_eval_validation_with_a_test_seed_is_refused(monkeypatch, tmp_path, capsys):
    with pytest.raises(ConfigError, match="eval.stream=validation draws the validation lists"):
        EvalConfig(stream="validation", test_seed=DEVELOPMENT_STREAM)
    with pytest.raises(ConfigError, match="eval.stream"):
        EvalConfig(stream="sealed")
    monkeypatch.chdir(tmp_path)
    code, err = main_in_process(["policy=fifo", "eval=validation", f"eval.test_seed={DEVELOPMENT_STREAM}"],
                                monkeypatch, capsys)
    assert code == 2
    assert_one_line(err, f"eval.test_seed={DEVELOPMENT_STREAM} would not be used")
