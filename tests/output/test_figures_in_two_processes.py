"""The figures drawn in two processes are the figures drawn in one, byte for byte, and a
figure the forked copy cannot draw is an OutputError, not a silent gap."""

from __future__ import annotations

import pytest

from ballast.exceptions import OutputError
from ballast.output import plots


def test_two_processes_draw_the_same_files_as_one(paper_plan, tmp_path):
    one = plots.save_figures(paper_plan, tmp_path / "one", processes=1)
    two = plots.save_figures(paper_plan, tmp_path / "two", processes=2)
    assert [p.name for p in one] == [p.name for p in two] and len(one) >= 4
    for a, b in zip(one, two, strict=True):
        assert a.read_bytes() == b.read_bytes(), a.name


def test_a_figure_the_copy_cannot_draw_is_an_error(paper_plan, tmp_path, monkeypatch):
    def broken(plan):
        raise RuntimeError("no figure")

    second = list(plots.FIGURES)[1]  # the forked copy draws every second figure
    monkeypatch.setitem(plots.FIGURES, second, broken)
    with pytest.raises(OutputError, match=second):
        plots.save_figures(paper_plan, tmp_path / "broken", processes=2)
