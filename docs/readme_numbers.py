"""Fill the run-produced numbers of the README and the documentation's pages from the runs
that produce them.

Every such number in ``README.md`` and in ``docs/**/*.md`` sits between two markers,
``<!--v SOURCE KEY FORMAT-->0.347<!--/v-->``; this script replaces the text between them
with the value read now (``make readme``, after ``make demo``; ``make bench`` writes its own
block into ``docs/explanation/benchmarks.md``). Generated pages (``docs/_build``,
``docs/auto_tutorials``, ``docs/reference/_generated``) are not read.

SOURCE
    ``NAME`` for ``runs/NAME/summary.json``, ``NAME/verify`` for ``runs/NAME/verify.json``,
    ``NAME/envelope`` for the sweep ``runs/NAME/results.parquet`` (see KEY), ``bench`` for
    ``benchmarks/results.json``, ``NAME/plan`` for ``runs/NAME/plan.csv`` (see KEY),
    ``derived`` for a ratio of two of a run's numbers (``DERIVED``),
    ``NAME/study`` for ``runs/NAME/study.json`` (``docs/online_study.py``),
    ``NAME/sim-robot`` for ``runs/NAME/sim_robot.json`` (``tools/closed_loop.py``),
    ``NAME/estop`` for ``runs/NAME/estop/estop.json`` and ``NAME/estop-verify`` for
    ``runs/NAME/estop-worst/verify.json`` (``make demo``'s e-stop runs),
    ``NAME/bag`` for ``runs/NAME/bag`` (``ballast export``: ``size_mb``, and
    ``plan_csv_mb`` for its plan.csv's size),
    ``NAME/model`` for the built-in scenario's robot model (``total_mass``, ``arm_mass``)
    and regions (``valid.xmax``, ``stable.xmax``: the region's largest x̄).
KEY
    A dotted path into the JSON (``compensated.cop_rms``, ``fastest.limits.decel``); a
    segment ``field=value`` picks the element of a list of objects whose ``field`` is
    ``value`` (``builtins.scenario=paper.seconds``). For a plan: ``ee_x.min``, ``ee_z.max``,
    ``ee_x.start`` (a column's minimum, maximum, first value). For an envelope:
    ``PAYLOAD.feasible`` (the largest ``motion.max_decel`` of a feasible ballast plan at that
    payload, or that ``terrain.slope`` in a sweep over slopes), ``PAYLOAD.frozen`` (the
    largest whose frozen-arm ZMP stays valid; "below LOWEST" if none) or ``PAYLOAD.slip``
    (the largest needing friction ≤ 0.6).
FORMAT
    A format spec, optionally after a scale: ``.3f``, ``1e3*.1f`` (m → mm), ``-1*.3f``.

Usage: ``python docs/readme_numbers.py [--check] [FILE ...]``; ``--check`` exits 1 if a
number would change (a page is stale), naming each with its file. A number whose source is
missing is left as it is and named; the exit status is then 1. Without FILE, every file
:func:`pages` lists.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from functools import cache
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
MARKER = re.compile(r"<!--v (\S+) (\S+) (\S+?)-->(.*?)<!--/v-->", re.S)


@cache
def _json(path: Path):
    return json.loads(path.read_text())


@cache
def _columns(path: Path) -> dict:
    import numpy as np

    data = np.genfromtxt(path, delimiter=",", names=True)
    return {name: data[name] for name in data.dtype.names}


@cache
def _envelope(run: Path):
    import pandas as pd

    return pd.read_parquet(run / "results.parquet")


def _walk(data, key: str):
    for part in key.split("."):
        if isinstance(data, list) and "=" in part:
            field, value = part.split("=", 1)
            data = next(row for row in data if str(row.get(field)) == value)
        elif isinstance(data, list):
            data = data[int(part)]
        else:
            data = data[part]
    return data


def value(source: str, key: str):
    """The number ``key`` of ``source`` (see the module's docstring)."""
    if source == "derived":
        return DERIVED[key]()
    if source == "bench":
        return _walk(_json(ROOT / "benchmarks" / "results.json"), key)
    name, _, kind = source.partition("/")
    run = ROOT / "runs" / name
    if kind == "":
        return _walk(_json(run / "summary.json"), key)
    if kind == "verify":
        return _walk(_json(run / "verify.json"), key)
    if kind == "sim-robot":  # tools/closed_loop.py NAME --out runs/NAME (SPEC §17)
        return _walk(_json(run / "sim_robot.json"), key)
    if kind == "study":  # docs/online_study.py --out runs/NAME
        return _walk(_json(run / "study.json"), key)
    if kind == "estop":  # ballast estop NAME --out runs/NAME/estop
        return _walk(_json(run / "estop" / "estop.json"), key)
    if kind == "estop-verify":  # ballast verify NAME --estop T --out runs/NAME/estop-worst
        return _walk(_json(run / "estop-worst" / "verify.json"), key)
    if kind == "bag":  # ballast export runs/NAME: the folder's size and the plan's, [MB]
        if key == "plan_csv_mb":
            return (run / "plan.csv").stat().st_size / 1e6
        if key == "size_mb":
            return sum(f.stat().st_size for f in (run / "bag").iterdir()) / 1e6
        raise KeyError(key)
    if kind == "plan":
        column, stat = key.rsplit(".", 1)
        data = _columns(run / "plan.csv")[column]
        return {"min": data.min(), "max": data.max(), "start": data[0]}[stat]
    if kind == "model":  # the scenario's robot and regions, as the planner builds them
        import ballast
        from ballast.model import build_model
        from ballast.stability.build import build_regions

        scenario = ballast.load_scenario(name)
        robot = build_model(scenario)
        if key.startswith(("stable.", "valid.")):
            region, stat = key.split(".")
            return float(getattr(build_regions(scenario, robot), region).vertices[:, 0].max()) \
                if stat == "xmax" else None
        return float(getattr(robot, key))
    if kind == "envelope":
        payload, which = key.split(".")
        rows = _envelope(run)
        field = next(f for f in ("payload.mass", "terrain.slope") if f in rows)  # the row's
        rows = rows[abs(rows[field] - float(payload)) < 1e-9]
        # the frozen arm's ZMP in the valid region: degree >= the valid edge's (0.5 here)
        if which == "slip":  # the largest braking whose plan needs no more than μ = 0.6
            ok = rows["max_required_friction"] <= 0.6
        else:
            ok = rows["feasible"] if which == "feasible" else \
                rows["min_degree_free"] >= 0.5 - 1e-3
        if not ok.any():
            return f"below {rows['motion.max_decel'].min():g}"
        return float(rows.loc[ok, "motion.max_decel"].max())
    raise ValueError(f"unknown source {source!r}")


def _ratio(run: str, a: str, b: str) -> float:
    return float(value(run, a)) / float(value(run, b))


DERIVED = {  # numbers a run produces as a ratio of two of its own
    "paper-fast.limits_over_toppra":
        lambda: _ratio("paper-fast", "duration_limits", "duration_frozen_toppra"),
    "paper-fast.fastest_over_toppra":
        lambda: _ratio("paper-fast", "duration", "duration_frozen_toppra"),
    "paper-fast.frozen_over_toppra":
        lambda: _ratio("paper-fast", "duration_frozen", "duration_frozen_toppra"),
    "bench.plan_ms_for_300":  # one core's plan time that 300 plans/s would take
        lambda: 1e3 * float(value("bench", "parallelism.ratio")) / 300.0,
    "bench.sweep_speedup": lambda: _ratio("bench", "sweep.seconds_1_workers",
                                          "sweep.seconds_2_workers"),
    "paper-fast.decel_ratio":
        lambda: _ratio("paper-fast", "fastest.limits.decel", "fastest.limits_frozen.decel"),
}


def render(source: str, key: str, fmt: str) -> str:
    scale, _, spec = fmt.rpartition("*")
    v = value(source, key)
    if isinstance(v, str):
        return v
    if v is None:  # a measure that does not exist (preview control's motion with no ZMP)
        return "—"
    if isinstance(v, bool):
        return str(v).lower()
    x = float(v) * (float(scale) if scale else 1.0)
    return format(int(round(x)), spec) if spec.endswith("d") else format(x, spec)


def fill(text: str) -> tuple[str, list[str], list[str]]:
    """``text`` with every marked number read again, what changed, and what could not be
    read (left as it was)."""
    changes: list[str] = []
    missing: list[str] = []

    def one(m: re.Match) -> str:
        source, key, fmt, old = m.groups()
        try:
            new = render(source, key, fmt)
        except (OSError, KeyError, StopIteration, ValueError) as exc:
            missing.append(f"{source} {key}: {type(exc).__name__}: {exc}")
            new = old
        if new != old:
            changes.append(f"{source} {key}: {old} -> {new}")
        return f"<!--v {source} {key} {fmt}-->{new}<!--/v-->"

    return MARKER.sub(one, text), changes, missing


GENERATED = ("_build", "auto_tutorials", "_generated")  # folders of docs/ not read


def pages(root: Path = ROOT) -> list[Path]:
    """The files whose markers are filled: ``README.md`` and every ``docs/**/*.md`` but the
    generated ones."""
    docs = sorted(p for p in (root / "docs").rglob("*.md")
                  if not set(p.relative_to(root / "docs").parts) & set(GENERATED))
    return [root / "README.md", *docs]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="only say what would change")
    ap.add_argument("files", nargs="*", type=Path, help="default: README.md and docs/**/*.md")
    args = ap.parse_args(argv)
    stale = unread = 0
    for path in args.files or pages():
        old = path.read_text()
        text, changes, missing = fill(old)
        name = path.relative_to(ROOT) if path.is_relative_to(ROOT) else path
        for line in changes:
            print(f"{name}: {line}")
        for line in missing:
            print(f"{name}: not read (run make demo / make bench first?): {line}",
                  file=sys.stderr)
        stale += len(changes)
        unread += len(missing)
        if not args.check and text != old:
            path.write_text(text)
        if not args.check and (changes or missing or MARKER.search(old)):
            print(f"{name}: {len(MARKER.findall(text))} numbers, {len(changes)} changed, "
                  f"{len(missing)} not read")
    if args.check:
        return 1 if stale or unread else 0
    return 1 if unread else 0


if __name__ == "__main__":
    sys.exit(main())
