"""Many plans at once: :func:`plan_many`, on threads, with a progress bar.

Threads, not processes: the planner's kernels (numba, ``nogil``) and numpy's loops run
without the GIL, and a thread hands its Plan back without pickling it. A plan does pickle
(its deferred measures stay deferred; a held posture goes as one sample): a paper plan is
2.1 MB, 1–2 ms to pickle and 0.6 ms to load. Through a two-process pool (fork) that made
152 paper plans/s against the threads' 196.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Sequence
from concurrent.futures import ThreadPoolExecutor

from ..levels import plan
from ..planner.result import Plan
from ..scenario import Scenario

__all__ = ["plan_many"]

_SERIAL_BELOW = 4  # fewer scenarios than this per worker are planned in this process


def plan_many(scenarios: Iterable[Scenario], *, workers: int | None = None,
              progress: bool | None = None) -> list[Plan]:
    """Plan every scenario, in order, on all cores.

    Parameters
    ----------
    scenarios : iterable of Scenario
    workers : int, optional
        Threads to use; default: the number of CPUs. 1 plans in the calling thread.
    progress : bool, optional
        Show a progress bar; default: for more than 50 scenarios.

    Returns
    -------
    list of Plan
        In the order of ``scenarios``.
    """
    items: Sequence[Scenario] = list(scenarios)
    workers = max(1, workers or os.cpu_count() or 1)
    show = len(items) > 50 if progress is None else progress
    if workers == 1 or len(items) < _SERIAL_BELOW * workers:
        iterator = map(plan, items)
        return list(_track(iterator, len(items)) if show else iterator)
    with ThreadPoolExecutor(max_workers=workers) as pool:
        iterator = pool.map(plan, items)
        return list(_track(iterator, len(items)) if show else iterator)


def _track(iterator, total: int):
    from rich.progress import track

    return track(iterator, total=total, description="planning", transient=True)
