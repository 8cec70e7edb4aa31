"""The "before" side of the bench's before/after table: ``benchmarks/before.json``.

Run against the commit before the redesign (issue 29; before it, the speed work's
e2ef14d), with that commit's package on the path, on the machine that runs ``make bench``::

    git worktree add /tmp/ballast-before 4b404a0
    PYTHONPATH=/tmp/ballast-before/src .venv/bin/python benchmarks/baseline.py

It keeps that commit's own ``make bench`` results (its ``benchmarks/results.json``) and
adds every built-in scenario measured by :func:`scenarios.measure_builtins`. ``make
bench`` runs it itself, in a temporary worktree, so that both sides are measured in one
run; the committed ``before.json`` is the fallback without git history.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).parent
sys.path.insert(0, str(HERE))

from scenarios import BUILTINS, measure_batch, measure_builtins  # noqa: E402

COMMIT = "4b404a0"  # the last commit before the redesign (issue 29)


def main(argv=None) -> int:
    import argparse

    import ballast

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=HERE / "before.json")
    ap.add_argument("--only", action="append", help="these built-ins only (repeatable)")
    ap.add_argument("--batch", type=int, help="plan_many of this many paper plans instead")
    args = ap.parse_args(argv)
    if args.batch:
        args.out.write_text(json.dumps(measure_batch(args.batch), indent=2) + "\n")
        return 0

    source = Path(ballast.__file__).resolve()
    old = json.loads(subprocess.run(["git", "show", f"{COMMIT}:benchmarks/results.json"],
                                    cwd=HERE, check=True, capture_output=True,
                                    text=True).stdout)
    out = {"commit": COMMIT, "package": str(source), "bench": old,
           "builtins": measure_builtins(21, names=args.only or BUILTINS)}
    args.out.write_text(json.dumps(out, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
