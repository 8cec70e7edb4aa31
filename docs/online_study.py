"""The README's online table and figure (issue 31, SPEC §16), from runs made now.

For each drive (paper-online, late-brake, tiago-online) it runs, on the same executed drive:
the frozen arm; preview control at H = 1.6 s; the online stabiliser at H = 0.4, 0.8 and
1.6 s (with preview control at the same horizons beside it); the offline plan. Each is
measured on its own ZMP by the full model (min stability degree, max excursion outside the
valid region) and in MuJoCo (lift-off): the online and preview runs with MuJoCo as the plant
in a closed loop, the frozen arm and the offline plan replayed. A sweep of the horizon on
the ideal plant, from 0.1 s to the whole drive, gives the figure.

Usage: ``python docs/online_study.py [--out runs/online-study]``; writes ``study.json`` and
``figures/min_degree_vs_horizon.png`` there. ``make demo`` runs it; ``make readme`` reads
``study.json`` into the README. In ``study.json``, ``table.DRIVE.online.400ms`` is the
stabiliser at H = 0.4 s with MuJoCo the plant; ``table.DRIVE.preview.400ms`` preview
control beside it on the ideal plant, except ``1600ms``, run with MuJoCo the plant too.
"""

from __future__ import annotations

import argparse
import json
from functools import partial
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

import ballast
from ballast.online.run import measures, run_online
from ballast.sim.closed_loop import MujocoPlant
from ballast.sim.verify import verify

DRIVES = ("paper-online", "late-brake", "tiago-online")
TABLE_HORIZONS = (0.4, 0.8, 1.6)  # [s]
SWEEP_HORIZONS = (0.1, 0.2, 0.4, 0.8, 1.2, 1.6, 2.4, 3.2)  # [s], and the whole drive


def _lift(ver) -> dict:
    s = ver.summary()["compensated"]
    return {"lift_off": s["lift_off"], "lift_off_time": s["lift_off_time"],
            "tipped": s["tipped"], "cop_rms": s["cop_rms"]}


def closed_loop(scenario, horizon: float, controller: str):
    """One controller at one horizon, MuJoCo the plant (the other controller on the ideal
    plant beside it): the run and its verification."""
    result = run_online(scenario, horizon=horizon, controller=controller,
                        plant_for=partial(MujocoPlant, scenario))
    return result, result.plant.verification(result)


def study_drive(name: str) -> dict:
    sc = ballast.load_scenario(name)
    row: dict = {"online": {}, "preview": {}}
    for h in TABLE_HORIZONS:
        result, ver = closed_loop(sc, h, "online")
        summary = result.summary()
        key = f"{round(h * 1000)}ms"  # no dot: the README's markers walk dotted keys
        row["online"][key] = summary | {"mujoco": _lift(ver)}
        row["preview"][key] = summary["compare"]["preview"]  # ideal plant
    frozen = ver.summary()["frozen"]  # the same drive at every horizon: the last run's
    row["frozen"] = summary["compare"]["frozen"] | {
        "mujoco": {k: frozen[k] for k in ("lift_off", "lift_off_time", "tipped")}}
    row["offline"] = summary["compare"]["offline"] | {
        "mujoco": _lift(verify(result.compare["offline"]))}
    result, ver = closed_loop(sc, 1.6, "preview")
    row["preview"]["1600ms"] = result.summary() | {"mujoco": _lift(ver)}
    return row


def sweep(name: str) -> dict:
    """min degree against H on the ideal plant, both controllers; the last H is the whole
    drive."""
    sc = ballast.load_scenario(name)
    first = run_online(sc, horizon=SWEEP_HORIZONS[0])
    whole = float(first.plan.t[-1] - first.plan.t[0])
    horizons = [h for h in SWEEP_HORIZONS if h < whole - 1e-9] + [whole]
    out = {"horizon": horizons, "online": [], "preview": [],
           "frozen": measures(first.compare["frozen"])["min_degree"],
           "offline": measures(first.compare["offline"])["min_degree"]}
    for h in horizons:
        r = first if h == horizons[0] else run_online(sc, horizon=h)
        out["online"].append(measures(r.plan)["min_degree"])
        p = r.compare["preview"]
        out["preview"].append(None if isinstance(p, str) else measures(p)["min_degree"])
    return out


def figure(sweeps: dict) -> Figure:
    fig = Figure(figsize=(10.0, 3.6), layout="constrained")
    axs = np.atleast_1d(fig.subplots(1, len(sweeps), sharey=False))
    for ax, (name, s) in zip(axs, sweeps.items(), strict=True):
        ax.semilogx(s["horizon"], s["online"], "o-", color="tab:blue", label="online")
        pv = np.array([np.nan if v is None else v for v in s["preview"]], dtype=float)
        ax.semilogx(s["horizon"], pv, "s-", color="tab:orange", label="preview (gap: no ZMP)")
        ax.axhline(s["offline"], color="0.3", ls="--", label="offline")
        ax.axhline(s["frozen"], color="tab:red", label="frozen arm")
        ax.axhline(0.0, color="k", lw=0.8)
        ax.set_title(name)
        ax.set_xlabel("horizon H [s]")
        ax.grid(alpha=0.3, which="both")
    axs[0].set_ylabel("min stability degree")
    axs[0].legend(fontsize=8)
    fig.suptitle("The drive known H ahead, 100 Hz, ideal plant (the last point: the whole drive)")
    return fig


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("runs/online-study"))
    args = ap.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    table = {name: study_drive(name) for name in DRIVES}
    sweeps = {name: sweep(name) for name in DRIVES}
    (args.out / "study.json").write_text(json.dumps({"table": table, "sweep": sweeps},
                                                    indent=2, default=float) + "\n")
    (args.out / "figures").mkdir(exist_ok=True)
    figure(sweeps).savefig(args.out / "figures" / "min_degree_vs_horizon.png", dpi=120)
    for name, row in table.items():
        print(name, "frozen", row["frozen"]["min_degree"],
              "online", {h: v["min_degree"] for h, v in row["online"].items()},
              "preview", {h: v["min_degree"] for h, v in row["preview"].items()},
              "offline", row["offline"]["min_degree"])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
