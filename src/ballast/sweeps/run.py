"""Running a sweep on Dask (:doc:`/guide/sweeps`): batches of plans on the workers, results streamed.

The base scenario travels to every worker once (``Client.scatter(..., broadcast=True)``);
each task plans a batch of combinations there and returns their rows. Rows stream in as
tasks finish (``as_completed``) and each batch is written at once as one part of the
``results.parquet`` dataset (a folder of parquet files, read whole by pandas and
pyarrow), atomically, so a crash loses at most the tasks in flight. Running the same
sweep again into the same folder plans only the combinations that have no row yet; the
rows are deduplicated by combination when read (a task that Dask ran twice after a worker
died is counted once). A plan that raises is a row with ``reason = "error: ..."``.
"""

from __future__ import annotations

import json
import os
import sys
import tempfile
import time
import uuid
from pathlib import Path

import numpy as np

from ..exceptions import MissingExtraError, OutputError, ScenarioError
from ..output.io import check_not_a_file
from .spec import SweepSpec, apply_combination, combination_key

__all__ = ["COLUMNS", "read_results", "run_sweep"]

COLUMNS = ("feasible", "min_degree_free", "min_degree", "residual", "iterations", "seconds",
           "reason", "max_required_friction")
RESULTS = "results.parquet"
_TARGET_TASK_SECONDS = 0.5  # about this much planning per task, so scheduling stays small


def require_dask():
    try:
        import distributed
        import pyarrow
    except ImportError:  # pragma: no cover - depends on the environment
        raise MissingExtraError("sweeps need Dask and pyarrow: pip install 'ballast[sweep]'") \
            from None
    return distributed, pyarrow


def plan_batch(base: dict, base_source: str, base_dir: str | None, fields: tuple,
               combinations: list) -> list[dict]:
    """Plan each combination (on a worker); returns one row per combination."""
    from ..levels import plan
    from ..validation import scenario_from_dict

    rows = []
    for combination in combinations:
        row = {"key": combination_key(combination),
               **{f: v for f, v in zip(fields, combination, strict=True)}}
        started = time.perf_counter()
        try:
            p = plan(scenario_from_dict(apply_combination(base, fields, combination),
                                        base_source, base_dir))
            first = p.spans[0].reason if p.spans else ""
            row |= {"feasible": bool(p.feasible), "min_degree_free": float(p.degree_free.min()),
                    "min_degree": float(p.degree.min()), "residual": float(p.residual),
                    "iterations": int(p.iterations), "reason": first,
                    "max_required_friction": float(np.max(p.measures.required_friction))
                    if p.measures is not None else float("nan")}
        except Exception as exc:  # a plan that raises is a row, and the sweep goes on
            row |= {"feasible": False, "min_degree_free": float("nan"),
                    "min_degree": float("nan"), "residual": float("nan"), "iterations": 0,
                    "reason": f"error: {type(exc).__name__}: {' '.join(str(exc).split())}",
                    "max_required_friction": float("nan")}
        row["seconds"] = time.perf_counter() - started
        rows.append(row)
    return rows


def read_results(out: str | Path):
    """The rows written so far (pandas DataFrame), one per combination, or None."""
    import pandas as pd

    path = Path(out) / RESULTS
    parts = sorted(path.glob("part-*.parquet")) if path.is_dir() else []
    if not parts:
        return None
    table = pd.concat([pd.read_parquet(p) for p in parts], ignore_index=True)
    return table.drop_duplicates("key", keep="first").reset_index(drop=True)


def _write_part(out: Path, rows: list[dict], fields: tuple) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    columns = ["key", *fields, *COLUMNS]
    table = pa.Table.from_pylist([{c: r[c] for c in columns} for r in rows])
    folder = out / RESULTS
    folder.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=".part-", suffix=".tmp", dir=folder)
    os.close(fd)
    pq.write_table(table, tmp)
    os.replace(tmp, folder / f"part-{time.time_ns()}-{uuid.uuid4().hex[:8]}.parquet")


class _Progress:
    """A rich progress bar on a terminal; otherwise one line per 10 %."""

    def __init__(self, total: int, done: int, enabled: bool):
        self.total, self.done, self.enabled = total, done, enabled
        self.started = time.perf_counter()
        self.bar = None
        self.next_tenth = (10 * done // max(total, 1) + 1)
        if enabled and sys.stdout.isatty():
            from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

            self.bar = Progress(TextColumn("sweep"), BarColumn(), MofNCompleteColumn(),
                                TextColumn("{task.fields[rate]:.1f} plans/s"),
                                TimeRemainingColumn())
            self.bar.start()
            self.task = self.bar.add_task("plans", total=total, completed=done, rate=0.0)

    def advance(self, n: int, planned: int) -> None:
        self.done += n
        rate = planned / max(time.perf_counter() - self.started, 1e-9)
        if self.bar is not None:
            self.bar.update(self.task, advance=n, rate=rate)
        elif self.enabled:
            reached = 10 * self.done // self.total if self.total else 0  # tenths done
            if reached >= self.next_tenth:  # one line however many tenths a batch crossed
                left = (self.total - self.done) / rate if rate > 0 else float("nan")
                print(f"sweep: {self.done}/{self.total} ({10 * reached}%), "
                      f"{rate:.1f} plans/s, about {left:.0f} s left", flush=True)
                self.next_tenth = reached + 1

    def close(self) -> None:
        if self.bar is not None:
            self.bar.stop()


def _client(spec: SweepSpec, scheduler: str | None, workers: int | None):
    distributed, _ = require_dask()
    address = scheduler or spec.scheduler
    if address and address != "local":
        try:
            return distributed.Client(address, timeout="20s"), None
        except (OSError, ValueError) as exc:  # refused, timed out, or not an address
            where = "--scheduler" if scheduler else f"{spec.source}: run.scheduler"
            raise ScenarioError(f"{where}: cannot reach the Dask scheduler {address} "
                                f"({' '.join(str(exc).split())})") from None
    # no dashboard, and the scheduler's HTTP server (health, metrics) on a free port of
    # 127.0.0.1: on 8787, Dask's default, a second cluster on the machine moves it with a warning
    cluster = distributed.LocalCluster(n_workers=workers or spec.workers, threads_per_worker=1,
                                       processes=True, host="127.0.0.1", dashboard_address=None,
                                       scheduler_kwargs={"dashboard_address": "127.0.0.1:0"})
    return distributed.Client(cluster), cluster


def run_sweep(spec: SweepSpec, out: str | Path, *, client=None, scheduler: str | None = None,
              workers: int | None = None, force: bool = False, progress: bool = True,
              batch: int | None = None) -> dict:
    """Plan every missing combination of ``spec`` into ``out`` on a Dask cluster.

    Parameters
    ----------
    spec : SweepSpec
    out : path
        The sweep's folder: ``results.parquet``, ``sweep.json`` and ``figures/``.
    client : distributed.Client, optional
        An existing client; default: the ``scheduler`` address, or a ``LocalCluster`` of
        ``workers`` processes on 127.0.0.1.
    force : bool
        Plan into a folder that holds another sweep's results (they are removed).
    batch : int, optional
        Combinations per task; default: about half a second of planning.

    Returns
    -------
    dict
        ``{"combinations", "planned", "already", "seconds"}``.

    Raises
    ------
    OutputError
        ``out`` holds a different sweep, and not ``force``.
    """
    _, _ = require_dask()
    from distributed import as_completed

    out = Path(out)
    check_not_a_file(out)
    record = out / "sweep.json"
    fingerprint = spec.fingerprint()
    replace = False
    if record.is_file():
        old = json.loads(record.read_text()).get("fingerprint")
        if old != fingerprint:
            if not force:
                raise OutputError(f"--out {out}: holds the results of a different sweep; "
                                  "give another --out, or --force to replace them")
            replace = True
    existing = None if replace else read_results(out)
    done = set() if existing is None else set(existing["key"])
    todo = [c for c in spec.combinations() if combination_key(c) not in done]
    own_client = client is None
    cluster = None
    started = time.perf_counter()
    if todo and own_client:  # before anything is written: a scheduler that cannot be reached
        client, cluster = _client(spec, scheduler, workers)
    bar = None
    try:
        if replace:
            import shutil

            shutil.rmtree(out / RESULTS, ignore_errors=True)
        out.mkdir(parents=True, exist_ok=True)
        record.write_text(json.dumps({"fingerprint": fingerprint, "source": spec.source,
                                      "fields": list(spec.fields),
                                      "combinations": spec.size}, indent=2) + "\n")
        bar = _Progress(spec.size, spec.size - len(todo), progress)
        if todo:
            n_workers = max(1, len(client.scheduler_info()["workers"]))
            size = batch or _batch_size(spec, len(todo), n_workers)
            base = client.scatter(spec.base, broadcast=True)
            batches = [todo[i:i + size] for i in range(0, len(todo), size)]
            futures = client.map(plan_batch, [base] * len(batches),
                                 [spec.base_source] * len(batches),
                                 [spec.base_dir] * len(batches),
                                 [spec.fields] * len(batches), batches, pure=False)
            planned = 0
            for future in as_completed(futures):
                rows = future.result()
                _write_part(out, rows, spec.fields)
                planned += len(rows)
                bar.advance(len(rows), planned)
    finally:
        if bar is not None:
            bar.close()
        if own_client and client is not None:
            client.close()
        if cluster is not None:
            cluster.close()
    return {"combinations": spec.size, "planned": len(todo),
            "already": spec.size - len(todo), "seconds": time.perf_counter() - started}


def _batch_size(spec: SweepSpec, count: int, workers: int) -> int:
    """Combinations per task: about ``_TARGET_TASK_SECONDS`` of planning, and at least four
    tasks per worker so that the load balances (one plan of the first combination timed)."""
    from ..levels import plan
    from ..validation import scenario_from_dict

    first = spec.combinations()[0]
    try:
        t0 = time.perf_counter()
        plan(scenario_from_dict(spec.scenario_data(first), spec.base_source, spec.base_dir))
        per_plan = max(time.perf_counter() - t0, 1e-3)
    except ScenarioError:
        per_plan = 0.05
    size = max(1, int(_TARGET_TASK_SECONDS / per_plan))
    return max(1, min(size, count // (4 * workers) or 1))
