"""Every built-in scenario planned: median time, iterations, residual, stability.

Uses only ``ballast``'s public API (``load_scenario``, ``plan``), so that the same code
measures the commit before the speed work (:mod:`baseline`) and today's.
"""

from __future__ import annotations

import time

import numpy as np

BUILTINS = ("paper", "emergency-stop", "bend", "paper-urdf", "tiago-estop", "tray",
            "tiago-tray", "paper-fast", "paper-push", "tray-carry", "tiago-push")


def measure_builtins(runs: int, log=print, names=BUILTINS) -> list[dict]:
    """One row per built-in: median wall time [s] of ``ballast.plan`` over ``runs`` calls
    (after one warm-up; a seventh of them, at least 3, for the slow ones), its iterations
    and residual."""
    import ballast

    rows = []
    for name in names:
        sc = ballast.load_scenario(name)
        plan = ballast.plan(sc)
        k = runs if plan.seconds < 0.1 else max(3, runs // 7)
        times = []
        for _ in range(k):
            t0 = time.perf_counter()
            plan = ballast.plan(sc)
            times.append(time.perf_counter() - t0)
        summary = plan.summary()
        rows.append({"scenario": name, "samples": int(plan.samples), "runs": k,
                     "seconds": float(np.median(times)), "iterations": int(plan.iterations),
                     "residual": float(plan.residual), "feasible": bool(plan.feasible),
                     "min_degree": float(summary["min_degree"])})
        log(f"builtin {name:15s} {rows[-1]['seconds'] * 1e3:9.2f} ms  "
            f"{plan.iterations} it  residual {plan.residual:.3e} m  "
            f"min degree {summary['min_degree']:.4f}")
    return rows


def measure_batch(count: int, repeats: int = 3) -> dict:
    """plan_many of ``count`` paper plans on every core: the median of ``repeats`` batches,
    and one batch on one thread."""
    import os

    import ballast

    sc = ballast.load_scenario("paper")
    items = [sc] * count
    ballast.plan_many(items[:8], workers=1)
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        ballast.plan_many(items, progress=False)
        times.append(time.perf_counter() - t0)
    t = float(np.median(times))
    t0 = time.perf_counter()
    ballast.plan_many(items, workers=1, progress=False)
    serial = time.perf_counter() - t0
    return {"plans": count, "seconds": t, "plans_per_second": count / t, "repeats": repeats,
            "workers": os.cpu_count(), "serial_plans_per_second": count / serial}

