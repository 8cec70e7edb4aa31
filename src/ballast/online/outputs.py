"""What ``ballast online --out DIR`` writes (:doc:`/guide/online`).

- ``plan.csv``, ``summary.json`` and ``figures/`` of the executed motion (:doc:`/guide/paper` columns);
- ``online.json``: the horizon, rate, cycles, per-cycle wall times and the measures, with
  ``compare`` (the frozen arm, the other controller, the offline plan);
- ``figures/online.png``: the four motions' ZMP and stability degree against time.
"""

from __future__ import annotations

import json
from pathlib import Path

from matplotlib.figure import Figure

from ..output.io import _json_ready, write_plan
from .run import OnlineResult

__all__ = ["online_figure", "write_online"]

_STYLE = {"frozen": ("tab:red", "-", 1.2), "preview": ("tab:orange", "-", 1.2),
          "online": ("tab:blue", "-", 1.6), "offline": ("0.3", "--", 1.0)}


def online_figure(result: OnlineResult) -> Figure:
    """ZMP x̄ against time and the stability degree, for the frozen arm, preview control, the
    online stabiliser and the offline plan (the valid region's band shaded)."""
    fig = Figure(figsize=(8.0, 6.0), layout="constrained")
    axs = fig.subplots(2, 1, sharex=True)
    plans = {name: p for name, p in ({result.controller: result.plan} | result.compare).items()
             if not isinstance(p, str)}
    reg = result.plan.regions
    lo, hi = reg.valid.vertices[:, 0].min(), reg.valid.vertices[:, 0].max()
    axs[0].axhspan(lo, hi, color="0.9", label="valid region")
    for v in (reg.stable.vertices[:, 0].min(), reg.stable.vertices[:, 0].max()):
        axs[0].axhline(v, color="k", lw=1.0)
    for name in ("frozen", "preview", "online", "offline"):
        if name not in plans:
            continue
        color, ls, lw = _STYLE[name]
        p = plans[name]
        axs[0].plot(p.t, p.zmp[:, 0], color=color, ls=ls, lw=lw, label=name)
        axs[1].plot(p.t, p.degree, color=color, ls=ls, lw=lw, label=name)
    axs[1].axhline(0.0, color="k", lw=1.0)
    axs[0].set_ylabel("x̄ ZMP [m]")
    axs[1].set_ylabel("stability degree")
    axs[1].set_xlabel("time [s]")
    a = result.announcements
    if a is not None and a.announced is not None:
        for ax in axs:
            ax.axvline(a.reveal, color="tab:purple", lw=1.0, ls=":")
        axs[0].plot([], [], color="tab:purple", lw=1.0, ls=":", label="reveal")
    for ax in axs:
        ax.grid(alpha=0.3)
    handles, labels = axs[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncols=6, fontsize=8)
    fig.suptitle(f"{result.plan.scenario_name}: H = {result.horizon:g} s at "
                 f"{result.rate:g} Hz")
    return fig


def write_online(result: OnlineResult, directory: str | Path, *, figures: bool = True) -> Path:
    """Write the run into ``directory`` (replaced as a whole, or left as it was)."""
    summary = result.summary()

    def extra(staging: Path) -> None:
        (staging / "online.json").write_text(json.dumps(_json_ready(summary), indent=2) + "\n")
        if figures:
            online_figure(result).savefig(staging / "figures" / "online.png", dpi=120)

    return write_plan(result.plan, directory, figures=figures,
                      extra_summary={"online": {k: summary[k] for k in
                                                ("controller", "horizon", "rate")}},
                      extra=extra)

