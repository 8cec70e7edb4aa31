"""Which page a directory gets, written atomically."""

from __future__ import annotations

import os
from pathlib import Path

from ..exceptions import OutputError
from ..output.io import write_text_atomically

__all__ = ["write_report"]


def write_report(run_dir: str | Path, out: str | Path | None = None,
                 other: str | Path | None = None) -> Path:
    """Write the report of a directory, atomically; returns its path (default
    ``RUN_DIR/report.html``, or ``RUN_DIR/compare-<OTHER>.html`` for two).

    Parameters
    ----------
    run_dir : path
        A plan directory (``summary.json``), an e-stop analysis (``estop.json``; each of its
        responses' plan directories, ``worst/<response>/`` or ``<response>/``, gets its page
        too, linked from the analysis's) or a sweep (``sweep.json``).
    other : path, optional
        A second plan directory: one page comparing the two.
    """
    from .other import compare_page, estop_page, sweep_page
    from .page import build_report

    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise OutputError(f"{run_dir}: no such directory")
    default = "report.html" if other is None else f"compare-{Path(other).name}.html"
    target = Path(out) if out is not None else run_dir / default
    if target.exists() and target.is_dir():
        raise OutputError(f"--out {target}: is a directory; give a file path")
    if other is not None:
        page = compare_page(run_dir, Path(other))
    elif (run_dir / "summary.json").is_file():
        page = build_report(run_dir)
    elif (run_dir / "estop.json").is_file():
        links = {}
        for sub in sorted([*run_dir.glob("worst/*/summary.json"), *run_dir.glob("*/summary.json")]):
            write_text_atomically(sub.parent / "report.html", build_report(sub.parent))
            links[sub.parent.relative_to(run_dir).as_posix()] = Path(os.path.relpath(
                sub.parent / "report.html", target.parent)).as_posix()
        page = estop_page(run_dir, links)
    elif (run_dir / "sweep.json").is_file():
        page = sweep_page(run_dir)
    else:
        raise OutputError(f"{run_dir}: nothing to report (no summary.json, estop.json or "
                          "sweep.json): give a directory written by ballast plan, estop or sweep")
    write_text_atomically(target, page)
    return target
