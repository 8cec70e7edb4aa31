"""Sweeps (:doc:`/guide/sweeps`): a grid of scenario values planned on a Dask cluster.

- :mod:`.spec`: sweep files, the grid, validation of every combination;
- :mod:`.run`: batches on the workers, results streamed to ``results.parquet``, resume;
- :mod:`.envelope`: the envelope figure.

Dask and pyarrow (extra ``sweep``) are imported only when a sweep runs.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

from .spec import SweepSpec, builtin_sweeps, read_sweep

__all__ = ["SweepSpec", "builtin_sweeps", "read_sweep", "sweep"]


def sweep(spec: SweepSpec | str | Path, client=None, *, out: str | Path | None = None,
          workers: int | None = None):
    """Plan every combination of a sweep; returns its rows (a pandas DataFrame), in grid order.

    Parameters
    ----------
    spec : SweepSpec, or a built-in sweep's name or a sweep file
    client : distributed.Client, optional
        Default: a local cluster (or the sweep's ``[run] scheduler``).
    out : path, optional
        Where the results go (and are resumed from); default: a temporary folder.
    """
    from .run import read_results, run_sweep
    from .spec import combination_key

    spec = spec if isinstance(spec, SweepSpec) else read_sweep(spec)
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(out) if out is not None else Path(tmp)
        run_sweep(spec, folder, client=client, workers=workers, progress=False)
        table = read_results(folder)
    order = {combination_key(c): i for i, c in enumerate(spec.combinations())}
    table = table.assign(_order=table["key"].map(order)).sort_values("_order")
    return table.drop(columns="_order").reset_index(drop=True)
