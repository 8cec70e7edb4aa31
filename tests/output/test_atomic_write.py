"""A text file written whole or not at all, with a plain write's mode."""

from __future__ import annotations

import os

import pytest

from ballast.output.io import write_text_atomically


def test_the_file_is_whole_with_the_umask_s_mode_and_no_temporary_is_left(tmp_path):
    umask = os.umask(0o022)
    try:
        write_text_atomically(tmp_path / "a" / "s.toml", "name = 'x'\n")
    finally:
        os.umask(umask)
    target = tmp_path / "a" / "s.toml"
    assert target.read_text() == "name = 'x'\n"
    assert target.stat().st_mode & 0o777 == 0o644
    assert sorted(p.name for p in target.parent.iterdir()) == ["s.toml"]


def test_a_failed_write_leaves_the_old_file_and_no_temporary(tmp_path):
    target = tmp_path / "s.toml"
    target.write_text("old")
    with pytest.raises(UnicodeEncodeError):
        write_text_atomically(target, "\udcff")  # a lone surrogate cannot be UTF-8
    assert target.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["s.toml"]
