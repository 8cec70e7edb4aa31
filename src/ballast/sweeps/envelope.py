"""The stability envelope of a sweep: its first two varied fields as axes (:doc:`/guide/sweeps`)."""

from __future__ import annotations

import numpy as np
from matplotlib.colors import TwoSlopeNorm
from matplotlib.figure import Figure

__all__ = ["envelope"]


def envelope(table, fields: tuple[str, ...], title: str = "",
             friction: float | None = None) -> Figure:
    """Two panels over the first two varied fields: the compensated plans' minimum stability
    degree with their feasibility boundary, and the frozen arm's (``min_degree_free``) with
    the boundary of its ZMP staying in the valid region (degree ≥ the valid region's).

    Parameters
    ----------
    table : pandas.DataFrame
        The sweep's rows.
    fields : tuple of str
        The varied fields; the first two are the axes (one field: a single row of cells).
    friction : float, optional
        The ground's μ: the left panel also draws where the plans start to need more
        (``max_required_friction = μ``, :doc:`/guide/limits`).
    """
    fx = fields[0]
    fy = fields[1] if len(fields) > 1 else None
    xs = np.sort(table[fx].unique())
    ys = np.sort(table[fy].unique()) if fy else np.array([0.0])
    rows = np.searchsorted(ys, table[fy].to_numpy()) if fy else np.zeros(len(table), dtype=int)
    cols = np.searchsorted(xs, table[fx].to_numpy())
    grid = {}
    names = ["min_degree", "min_degree_free", "feasible"]
    if "max_required_friction" in table:
        names.append("max_required_friction")
    for name in names:
        g = np.full((len(ys), len(xs)), np.nan)
        g[rows, cols] = table[name].to_numpy(dtype=float)  # a third field: its last value
        grid[name] = g
    fig = Figure(figsize=(11.0, 4.6), layout="constrained")
    axs = fig.subplots(1, 2, sharey=True)
    norm = TwoSlopeNorm(vmin=min(-0.5, np.nanmin(grid["min_degree_free"])), vcenter=0.0,
                        vmax=1.0)
    panels = ((axs[0], "min_degree", "ballast arm: min stability degree",
               grid["feasible"] > 0.5),
              (axs[1], "min_degree_free", "frozen arm: min stability degree", None))
    valid_level = np.nanmax(grid["min_degree"]) if np.isfinite(grid["min_degree"]).any() else 0.5
    for ax, key, label, feasible in panels:
        mesh = ax.pcolormesh(xs, ys, grid[key], cmap="RdYlGn", norm=norm, shading="nearest")
        if fy and len(xs) > 1 and len(ys) > 1:
            if feasible is not None:
                ax.contour(xs, ys, feasible.astype(float), levels=[0.5], colors="k",
                           linewidths=2.0)
                ax.plot([], [], color="k", lw=2.0, label="feasible | infeasible")
                need = grid.get("max_required_friction")
                if friction is not None and need is not None and np.nanmin(need) < friction \
                        < np.nanmax(need):
                    ax.contour(xs, ys, need, levels=[friction], colors="#1f77b4",
                               linewidths=1.5, linestyles=":")
                    ax.plot([], [], color="#1f77b4", lw=1.5, ls=":",
                            label=f"slips beyond: μ = {friction:g}")
            else:  # where the frozen ZMP leaves the valid region
                ax.contour(xs, ys, grid[key], levels=[min(valid_level, 0.5) - 1e-3],
                           colors="k", linewidths=2.0, linestyles="--")
                ax.plot([], [], color="k", lw=2.0, ls="--", label="frozen ZMP leaves the valid region")
            ax.legend(loc="upper right", fontsize=8)
        ax.set_title(label, fontsize=10)
        ax.set_xlabel(fx)
        fig.colorbar(mesh, ax=ax, shrink=0.9)
    axs[0].set_ylabel(fy or "")
    fig.suptitle(title or "stability envelope")
    return fig
