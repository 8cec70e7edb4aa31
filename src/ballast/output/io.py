"""Plan output files (:doc:`/guide/paper`), written atomically.

``DIR/plan.csv``, ``DIR/summary.json`` and ``DIR/figures/`` are first written to a
temporary sibling directory that is renamed into place only when complete, so
an interrupted or failed run never leaves a half-written plan that looks whole,
and a re-run replaces the old plan cleanly.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import tempfile
from collections.abc import Callable
from pathlib import Path

import numpy as np

from ..exceptions import NumericalError, OutputError, ScenarioError
from ..planner.result import Plan

__all__ = ["check_not_a_file", "check_replaceable", "read_plan_csv", "read_plan_directory", "write_plan"]

_CSV_FORMAT = "%.15g"  # enough digits that finite differences of the columns stay exact


def _json_ready(value):
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _json_ready(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_json_ready(v) for v in value]
    return value


def write_plan(plan: Plan, directory: str | Path, *, figures: bool = True,
               extra_summary: dict | None = None,
               extra: Callable[[Path], None] | None = None, figure_processes: int = 1) -> Path:
    """Write ``plan.csv``, ``summary.json`` and (optionally) ``figures/`` into ``directory``.

    ``extra(staging)`` writes more files beside them (``ballast online``'s ``online.json``),
    in the same all-or-nothing replacement of the directory. ``figure_processes`` is
    :func:`~ballast.output.plots.save_figures`'s ``processes`` (the CLI draws in two).

    Raises
    ------
    OutputError
        If ``directory`` is an existing file or cannot be created.
    NumericalError
        If a column holds NaN or inf (nothing is written then).
    """
    directory = Path(directory)
    check_replaceable(directory)
    columns = plan.columns()
    table = np.column_stack(list(columns.values()))
    if not np.all(np.isfinite(table)):
        bad = [k for k, v in columns.items() if not np.all(np.isfinite(v))]
        raise NumericalError(f"plan has non-finite values in columns {', '.join(bad)}; not written")
    try:
        directory.parent.mkdir(parents=True, exist_ok=True)
        staging = Path(tempfile.mkdtemp(prefix=f".{directory.name}.", dir=directory.parent))
        umask = os.umask(0)
        os.umask(umask)
        staging.chmod(0o777 & ~umask)  # mkdtemp makes it private; the plan is not
    except OSError as exc:
        raise OutputError(f"--out {directory}: cannot create ({exc.strerror})") from None
    try:
        np.savetxt(staging / "plan.csv", table, delimiter=",", fmt=_CSV_FORMAT,
                   header=",".join(columns), comments="")
        summary = plan.summary() | (extra_summary or {})
        (staging / "summary.json").write_text(json.dumps(_json_ready(summary), indent=2) + "\n")
        if figures:
            from .plots import save_figures

            save_figures(plan, staging / "figures", processes=figure_processes)
        if extra is not None:
            extra(staging)
        _replace_directory(staging, directory)
    except OSError as exc:
        shutil.rmtree(staging, ignore_errors=True)
        raise OutputError(f"--out {directory}: cannot write the plan ({exc}); "
                          "nothing was changed") from None
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    return directory


# What a folder ballast wrote holds at its top: a plan (and what verify, the report and
# online add beside it), or an e-stop analysis. Only such a folder is replaced whole.
_WRITTEN_BY_BALLAST = ("summary.json", "estop.json")


def check_not_a_file(directory: str | Path) -> None:
    """Refuse an output folder's path that names a file.

    Raises
    ------
    OutputError
        ``directory`` is a file.
    """
    if Path(directory).exists() and not Path(directory).is_dir():
        raise OutputError(f"--out {directory}: is a file; give a directory path")


def check_replaceable(directory: str | Path) -> None:
    """Refuse an output folder that holds what ballast did not write: a plan's folder is
    replaced whole, and a user's own files must not go with it.

    Raises
    ------
    OutputError
        ``directory`` is a file, or a non-empty folder without ``summary.json`` or
        ``estop.json`` (naming one of the files it holds).
    """
    directory = Path(directory)
    check_not_a_file(directory)
    for parent in directory.parents:  # a folder cannot be made inside a file
        if parent.exists():
            if not parent.is_dir():
                raise OutputError(f"--out {directory}: {parent} is a file; give a directory path")
            break
    if not directory.is_dir() or any((directory / n).is_file() for n in _WRITTEN_BY_BALLAST):
        return
    held = sorted(p.name for p in directory.iterdir())
    if held:
        raise OutputError(f"--out {directory}: holds files ballast did not write ({held[0]}"
                          f"{f' and {len(held) - 1} more' if len(held) > 1 else ''}), and "
                          "its output replaces the folder whole; give a new or empty directory")


def _replace_directory(staging: Path, directory: Path) -> None:
    """Rename ``staging`` to ``directory``, replacing an old one."""
    if directory.exists():
        old = Path(tempfile.mkdtemp(prefix=f".{directory.name}.old.", dir=directory.parent))
        old.rmdir()
        directory.rename(old)
        try:
            staging.rename(directory)
        except OSError:
            old.rename(directory)  # put the previous plan back
            raise
        shutil.rmtree(old, ignore_errors=True)
    else:
        staging.rename(directory)


def read_plan_csv(path: str | Path) -> dict[str, np.ndarray]:
    """Read a plan.csv back: column name → (N,) array."""
    path = Path(path)
    with path.open() as fh:
        names = fh.readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return {name: data[:, i] for i, name in enumerate(names)}


def read_plan_directory(directory: str | Path) -> tuple[dict, dict[str, np.ndarray]]:
    """``summary.json`` and ``plan.csv``'s columns of a plan directory.

    Raises
    ------
    ScenarioError
        One line: the directory, and what cannot be read (or that the summary has no
        ``scenario_spec``).
    """
    directory = Path(directory)
    try:
        summary = json.loads((directory / "summary.json").read_text())
        cols = read_plan_csv(directory / "plan.csv")
    except (OSError, ValueError) as exc:
        raise ScenarioError(f"{directory}: not a readable plan directory ({exc})") from None
    if "scenario_spec" not in summary:
        raise ScenarioError(f"{directory}/summary.json: scenario_spec is missing")
    return summary, cols


def write_text_atomically(target: str | Path, text: str) -> None:
    """``text`` into ``target`` through a sibling temporary file and a rename: a reader sees
    the old file or the new one, never half of it, and a failure leaves no temporary file.
    The file gets the mode a plain write would (0666 less the umask), not mkstemp's 0600."""
    target = Path(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
