"""The terminal's progress bar for the long jobs (``ballast fastest``, ``estop``, ``verify``,
``online``; ``ballast sweep`` has its own, with plans per second).

The library's long functions take ``progress``, a callable ``progress(done, total)`` they
call as work finishes (``total`` None while it is not known, as in a search). They print
nothing themselves; :func:`bar` gives the CLI such a callable that draws a rich bar on
stderr, shown only on a terminal and only once the job has run for a second, and gone when
it ends.
"""

from __future__ import annotations

import contextlib
import threading
import time
from collections.abc import Callable, Iterator

__all__ = ["ProgressCallback", "bar", "stage"]

ProgressCallback = Callable[[int, "int | None"], None]
SHOW_AFTER = 1.0  # [s] a job shorter than this shows no bar


def stage(progress: ProgressCallback | None, index: int, stages: int
          ) -> ProgressCallback | None:
    """The callback of stage ``index`` of ``stages`` equal ones (two replays, two runs), on
    the whole job's count: ``stage(p, 1, 2)(k, n)`` calls ``p(n + k, 2 n)``. None stays None."""
    if progress is None:
        return None

    def part(done: int, total: int | None) -> None:
        progress(done if total is None else index * total + done,
                 None if total is None else stages * total)

    return part


class _Bar:
    """``progress(done, total)`` drawing a rich bar once the job has run SHOW_AFTER s."""

    def __init__(self, what: str, console):
        self.what, self.console = what, console
        self.started = time.perf_counter()
        self.lock = threading.Lock()  # the e-stop's triggers report from worker threads
        self.rich = self.task = None

    def __call__(self, done: int, total: int | None) -> None:
        with self.lock:
            if self.rich is None:
                if time.perf_counter() - self.started < SHOW_AFTER:
                    return
                from rich.progress import (
                    BarColumn,
                    MofNCompleteColumn,
                    Progress,
                    TextColumn,
                    TimeElapsedColumn,
                )

                self.rich = Progress(TextColumn(self.what), BarColumn(), MofNCompleteColumn(),
                                     TimeElapsedColumn(), console=self.console, transient=True)
                self.rich.start()
                self.task = self.rich.add_task(self.what, total=total)
            self.rich.update(self.task, completed=done, total=total)

    def close(self) -> None:
        if self.rich is not None:
            self.rich.stop()


@contextlib.contextmanager
def bar(what: str, console) -> Iterator[ProgressCallback | None]:
    """A progress callback drawing on ``console`` (a rich Console) when it is a terminal;
    None otherwise (a log or a pipe gets no bar).

    Parameters
    ----------
    what : str
        The bar's label ("MuJoCo replays").
    console : rich.console.Console
    """
    if not console.is_terminal:
        yield None
        return
    drawn = _Bar(what, console)
    try:
        yield drawn
    finally:
        drawn.close()
