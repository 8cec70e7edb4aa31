"""The README's collision figure (issue 34, SPEC §19), from runs made now.

The least distance of the checked pairs against time on ``tiago-torso-free`` and
``tiago-rack-free`` (the compensation unconstrained: its collision only reported) and on
``tiago-torso`` and ``tiago-rack`` (the same drives, the compensation keeping the margin),
read from their plan.csv and summary.json.

Usage: ``python docs/collision_figure.py [--runs runs]``; writes
``RUNS/tiago-torso/figures/clearance_before_after.png``. ``make demo`` runs it after the
verify runs.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from matplotlib.figure import Figure

from ballast.output.io import read_plan_csv


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=Path, default=Path("runs"))
    args = parser.parse_args(argv)
    fig = Figure(figsize=(7.5, 5.6), layout="constrained")
    axs = fig.subplots(2, 1, sharex=True)
    for ax, case, title in ((axs[0], "tiago-torso", "the upper arm and the torso"),
                            (axs[1], "tiago-rack", "the wrist and a rack on the vehicle")):
        margin = None
        for name, label, colour in ((f"{case}-free", "unconstrained", "#d62728"),
                                    (case, "keeping the margin", "#1f77b4")):
            cols = read_plan_csv(args.runs / name / "plan.csv")
            summary = json.loads((args.runs / name / "summary.json").read_text())
            margin = summary["collision"]["margin"]
            ax.plot(cols["t"], cols["min_distance"] * 1e3, color=colour, lw=1.3,
                    label=f"{label}: least {summary['collision']['min_distance'] * 1e3:.1f} mm "
                          f"({summary['collision']['closest_pair']}), min degree "
                          f"{summary['min_degree']:.3f}")
        ax.axhline(margin * 1e3, color="k", ls="--", lw=1.0,
                   label=f"margin {margin * 1e3:g} mm")
        ax.set_ylabel("least distance [mm]")
        ax.set_ylim(0.0, None)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="lower left")
        ax.set_title(f"{case}: {title}", fontsize=9)
    axs[1].set_xlabel("time [s]")
    fig.suptitle("TIAGo braking at 0.8 m/s²: the arm's least distance to the other bodies")
    out = args.runs / "tiago-torso" / "figures" / "clearance_before_after.png"
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=120)
    print(f"written {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
