"""The terminal's progress bar: drawn on a terminal once a job has run a second, never on a
pipe or a log."""

from __future__ import annotations

import io

from rich.console import Console

from ballast.output import progress as bar_module


def test_a_terminal_gets_the_bar_and_a_pipe_gets_none(monkeypatch):
    monkeypatch.setattr(bar_module, "SHOW_AFTER", 0.0)
    screen = io.StringIO()
    with bar_module.bar("MuJoCo replays", Console(file=screen, force_terminal=True)) as cb:
        for k in range(0, 101, 25):
            cb(k, 100)
    assert "MuJoCo replays" in screen.getvalue() and "100/100" in screen.getvalue()
    with bar_module.bar("MuJoCo replays", Console(file=io.StringIO())) as cb:
        assert cb is None


def test_a_short_job_draws_nothing(monkeypatch):
    monkeypatch.setattr(bar_module, "SHOW_AFTER", 3600.0)
    screen = io.StringIO()
    with bar_module.bar("online", Console(file=screen, force_terminal=True)) as cb:
        cb(1, 2)
        cb(2, 2)
    assert screen.getvalue() == ""


def test_a_stage_counts_on_the_whole_job():
    """Two equal stages of n: the second's k is the job's n + k of 2 n; an unknown total
    stays unknown; no callback stays none."""
    seen = []
    bar_module.stage(lambda d, t: seen.append((d, t)), 1, 2)(3, 10)
    bar_module.stage(lambda d, t: seen.append((d, t)), 0, 2)(3, None)
    assert seen == [(13, 20), (3, None)]
    assert bar_module.stage(None, 0, 2) is None
