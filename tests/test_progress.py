"""Progress over episodes (heural/progress.py): one log line per N episodes with an ETA, a bar only when asked for."""

import logging
import re

import pytest
from tqdm import tqdm

import heural.progress
from heural.progress import Progress, show_bars

LINE = re.compile(r"training: (\d+)/(\d+) episodes \[\d\d:\d\d<\d\d:\d\d, +[\d.]+(s/episode|episode/s)\](.*)")


def lines(caplog) -> list[tuple]:
    return [LINE.fullmatch(record.getMessage()).groups() for record in caplog.records]


def test_a_log_gets_a_line_every_n_episodes_and_at_the_end(caplog):
    caplog.set_level(logging.INFO)
    with Progress(logging.getLogger("test"), "training", total=7, every=3) as progress:
        for episode in range(7):
            progress.advance(cost=f"{episode:.2f}", best_validation="1.00")
    assert [(done, total, figures) for done, total, _, figures in lines(caplog)] == [
        ("3", "7", ", cost 2.00, best validation 1.00"), ("6", "7", ", cost 5.00, best validation 1.00"),
        ("7", "7", ", cost 6.00, best validation 1.00")]


def test_a_resumed_run_counts_on_from_its_checkpoint(caplog):
    caplog.set_level(logging.INFO)
    with Progress(logging.getLogger("test"), "training", total=6, every=2, start=4) as progress:
        progress.advance()
        progress.advance()
    assert [(done, figures) for done, _, _, figures in lines(caplog)] == [("6", "")]


class EveryUpdate(tqdm):
    """tqdm redrawing at every update: tqdm's own bar skips redraws closer than `mininterval` (0.1 s)
    apart, so on a fast machine four quick episodes would leave the bar at 0/4."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs, mininterval=0)


@pytest.fixture
def bars(monkeypatch):
    monkeypatch.setattr(heural.progress, "tqdm", EveryUpdate)
    show_bars(True)
    yield
    show_bars(False)


def test_a_bar_is_drawn_only_when_asked_for_and_the_log_lines_still_come(bars, caplog, capsys):
    caplog.set_level(logging.INFO)
    with Progress(logging.getLogger("test"), "training", total=4, every=2) as progress:
        for _ in range(4):
            progress.advance(cost="3.00")
    drawn = capsys.readouterr().err
    # tqdm redraws its one line with carriage returns: done/total, elapsed<remaining and the figures.
    assert "\r" in drawn and "4/4" in drawn and "cost 3.00" in drawn
    assert [done for done, *_ in lines(caplog)] == ["2", "4"]
    show_bars(False)
    with Progress(logging.getLogger("test"), "training", total=1, every=1) as progress:
        progress.advance()
    assert capsys.readouterr().err == ""
