"""The report's other pages: an e-stop analysis (``estop.json``), a sweep (``sweep.json``
and ``results.parquet``), and two plan directories compared."""

from __future__ import annotations

import csv
import html
import json
from pathlib import Path

import numpy as np

from ..exceptions import OutputError
from ..output.labels import format_value, label
from .common import document, figure_html
from .tables import quantity_table, scalars

__all__ = ["compare_page", "estop_page", "sweep_page"]

_COLOURS = {"frozen": "#d62728", "reactive": "#1f77b4", "planned": "#2ca02c"}


def estop_page(directory: Path, links: dict | None = None) -> str:
    """An e-stop analysis: the minimum stability degree after the trigger against the
    trigger time, per response, and each response's numbers (hardest tip-free
    deceleration among them); ``links`` ({response directory: its page's href}) are listed."""
    import plotly.graph_objects as go

    record = json.loads((directory / "estop.json").read_text())
    with open(directory / "estop.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    fig = go.Figure()
    for response in dict.fromkeys(r["response"] for r in rows):
        mine = [r for r in rows if r["response"] == response]
        fig.add_trace(go.Scatter(
            x=[float(r["t_trigger"]) for r in mine], y=[float(r["min_degree"]) for r in mine],
            mode="lines+markers", name=response, marker={"size": 4},
            line={"color": _COLOURS.get(response)},
            hovertemplate="trigger at %{x:.3f} s<br>min degree %{y:.3f}"))
    fig.add_hline(y=0.0, line={"color": "black", "width": 1})
    fig.update_layout(height=420, xaxis_title="trigger time [s]",
                      yaxis_title="min stability degree after the trigger",
                      margin={"l": 60, "r": 20, "t": 30, "b": 40})
    stop = {k: record[k] for k in ("decel", "jerk", "latency", "triggers") if k in record}
    tables = "".join(f"<h3>{html.escape(name)}</h3>"
                     + quantity_table(scalars(values), f"estop-{name}")
                     for name, values in record.get("responses", {}).items())
    verify = ""
    if (directory / "verify.json").is_file():  # `ballast verify --estop`: MuJoCo's replay
        record_v = json.loads((directory / "verify.json").read_text())
        verify = ("<section id='section-verify'><h2>MuJoCo (verify.json)</h2>"
                  + quantity_table(scalars(record_v, flatten=True), "verify") + "</section>")
    listed = "".join(f"<li><a href='{html.escape(href)}'>{html.escape(name)}</a></li>"
                     for name, href in (links or {}).items())
    if listed:
        verify += ("<section id='section-responses'><h2>Each response's plan, animated</h2>"
                   f"<ul>{listed}</ul></section>")
    body = (f"<section id='section-estop'><h2>The stop</h2>{quantity_table(stop, 'estop')}"
            f"<h2>Min stability degree against the trigger time</h2>{figure_html(fig, 'estop-plot')}"
            f"<h2>Each response</h2>{tables}</section>{verify}")
    return document(f"e-stop analysis ({directory.name})", body)


# What binds where a sweep's plan is infeasible: the first span's reason, grouped as an
# engineer reads them; each group one colour of the sweep's map.
OUTCOMES = (  # (name, colour, reasons)
    ("feasible", "#2ca02c", ("",)),
    ("stability: the ZMP would leave the valid region", "#d62728",
     ("prohibitive", "outside_valid", "frozen_kept", "correction", "not_converged")),
    ("slips: friction", "#ff7f0e", ("slip",)),
    ("a joint: range, speed, acceleration or effort", "#9467bd",
     ("joint_limit", "joint_speed", "joint_accel", "joint_effort", "unreachable")),
    ("the endpoint's task", "#8c564b", ("task", "task_error")),
    ("the vehicle's limits", "#e377c2", ("vehicle_limit",)),
    ("a collision", "#17becf", ("collision", "clearance")),
    ("other (error)", "#7f7f7f", ()),
)


def _outcome(row: dict) -> int:
    """The index in :data:`OUTCOMES` of a sweep row (its feasibility, else its reason)."""
    if row.get("feasible"):
        return 0
    reason = str(row.get("reason") or "")
    for i, (_, _, reasons) in enumerate(OUTCOMES[1:-1], start=1):
        if reason in reasons:
            return i
    return len(OUTCOMES) - 1


def _shown(value) -> str:
    """A swept value as a person reads it: a number by ``:g``, anything else as it is."""
    return f"{value:g}" if isinstance(value, int | float) else str(value)


def _positions(values: list) -> list:
    """A map axis's positions: the values when they are numbers, else 0, 1, ... (the same
    list object when numbers, so a caller can tell)."""
    if all(isinstance(v, int | float) and not isinstance(v, bool) for v in values):
        return values
    return list(range(len(values)))


def _axis_title(key: str) -> str:
    from ..scenario.units import unit_of

    unit = unit_of(key)
    return f"{key} [{unit}]" if unit else key


def _boundary(xs: list, ys: list, outcome: np.ndarray) -> tuple[list, list]:
    """The feasible cells' border against infeasible neighbours, as line segments on the
    cells' edges (x, y lists with None between segments). ``outcome`` (len(ys), len(xs))."""
    def edges(values: list) -> np.ndarray:
        v = np.asarray(values, dtype=float)
        if len(v) == 1:
            return np.array([v[0] - 0.5, v[0] + 0.5])
        mid = 0.5 * (v[1:] + v[:-1])
        return np.concatenate([[2 * v[0] - mid[0]], mid, [2 * v[-1] - mid[-1]]])

    ex, ey = edges(xs), edges(ys)
    feasible = outcome == 0
    lx: list = []
    ly: list = []
    rows, cols = feasible.shape
    for i in range(rows):
        for j in range(cols):
            if j + 1 < cols and feasible[i, j] != feasible[i, j + 1]:
                lx += [ex[j + 1], ex[j + 1], None]
                ly += [ey[i], ey[i + 1], None]
            if i + 1 < rows and feasible[i, j] != feasible[i + 1, j]:
                lx += [ex[j], ex[j + 1], None]
                ly += [ey[i + 1], ey[i + 1], None]
    return lx, ly


def sweep_page(directory: Path) -> str:
    """A sweep: for every slice (each value of the fields after the first two), a map over
    the first two fields of what each plan's outcome is: feasible, or the reason that binds
    (tipping, slip, a joint, ...), the feasible/infeasible boundary drawn on the cells'
    edges, units on every axis; each cell's hover names its row, minimum degrees included.
    A table counts the outcomes per slice."""
    import plotly.graph_objects as go
    import pyarrow.parquet as pq

    meta = json.loads((directory / "sweep.json").read_text())
    table = pq.read_table(directory / "results.parquet").to_pylist()
    fields = list(meta["fields"])
    if len(fields) < 2:
        fields = fields + [None]
    fx, fy, rest = fields[0], fields[1], fields[2:]
    groups: dict = {}
    for row in table:
        key = tuple(row[f] for f in rest if f is not None)
        groups.setdefault(key, []).append(row)
    shown = ("feasible", "min_degree_free", "min_degree", "residual", "iterations",
             "max_required_friction", "reason")
    n_out = len(OUTCOMES)
    colourscale = []
    for i, (_, colour, _) in enumerate(OUTCOMES):  # one flat band per outcome
        colourscale += [[i / n_out, colour], [(i + 1) / n_out, colour]]
    parts, counts = [], []
    for n, (key, rows) in enumerate(sorted(groups.items())):
        xs = sorted({r[fx] for r in rows})
        ys = sorted({r[fy] for r in rows}) if fy is not None else [0]
        z = np.full((len(ys), len(xs)), np.nan)
        text = [["" for _ in xs] for _ in ys]
        for r in rows:
            i = ys.index(r[fy]) if fy is not None else 0
            j = xs.index(r[fx])
            z[i, j] = _outcome(r)
            text[i][j] = "<br>".join(
                [f"{OUTCOMES[int(z[i, j])][0]}"]
                + [f"{_axis_title(f)} = {_shown(r[f])}" for f in fields if f is not None]
                + [f"{label(k)}: {format_value(k, r.get(k))}" for k in shown if k in r])
        slice_name = ", ".join(f"{_axis_title(f)} = {_shown(v)}"
                               for f, v in zip(rest, key, strict=True))
        px, py = _positions(xs), _positions(ys)  # a field of words: its values 0, 1, ...
        fig = go.Figure(go.Heatmap(
            x=px, y=py, z=z + 0.5, text=text, hoverinfo="text", zmin=0.0, zmax=float(n_out),
            colorscale=colourscale, showscale=False, xgap=1, ygap=1))
        lx, ly = _boundary(px, py, np.nan_to_num(z, nan=n_out - 1).astype(int))
        fig.add_trace(go.Scatter(x=lx, y=ly, mode="lines", line={"color": "black", "width": 3},
                                 name="feasible | infeasible", hoverinfo="skip"))
        present = sorted({int(v) for v in z[np.isfinite(z)]})
        for i in present:  # the legend: the outcomes this slice has
            fig.add_trace(go.Scatter(x=[None], y=[None], mode="markers", name=OUTCOMES[i][0],
                                     marker={"color": OUTCOMES[i][1], "size": 12,
                                             "symbol": "square"}))
        fig.update_layout(height=480, xaxis_title=_axis_title(fx),
                          yaxis_title=_axis_title(fy) if fy is not None else "",
                          margin={"l": 80, "r": 20, "t": 50, "b": 60},
                          legend={"orientation": "h", "y": -0.18},
                          title=slice_name or "the envelope")
        for axis, values, pos in (("xaxis", xs, px), ("yaxis", ys, py)):
            if pos is not values:  # words at their positions
                fig.update_layout({axis: {"tickvals": pos, "ticktext": [str(v) for v in values]}})
        parts.append(figure_html(fig, f"sweep-map-{n}"))
        tally = np.bincount(z[np.isfinite(z)].astype(int), minlength=n_out).tolist()  # per cell
        counts.append((slice_name or "all", len(rows), tally))
    used = [i for i in range(n_out) if any(t[i] for _, _, t in counts)]
    head = "".join(f"<th>{html.escape(OUTCOMES[i][0])}</th>" for i in used)
    body_rows = "".join(
        f"<tr><td>{html.escape(name)}</td><td>{total}</td>"
        + "".join(f"<td>{tally[i]}</td>" for i in used) + "</tr>"
        for name, total, tally in counts)
    tally_html = (f"<table id='sweep-outcomes'><tr><th>slice</th><th>plans</th>{head}</tr>"
                  f"{body_rows}</table>")
    body = (f"<p>{html.escape(str(meta.get('source', '')))}: {meta.get('combinations')} plans "
            f"over {', '.join(html.escape(_axis_title(f)) for f in meta['fields'])}. Each cell "
            "is one plan: green where it is feasible, else coloured by the reason that binds "
            "first; the black line is the feasible/infeasible boundary. Hover a cell for its "
            "row.</p>" + tally_html + "".join(parts))
    return document(f"sweep ({directory.name})", f"<section id='section-sweep'>{body}</section>")


def compare_page(run_a: Path, run_b: Path) -> str:
    """Two plan directories on the same axes: their ZMP (x̄, ȳ) and stability degree against
    time, and their summaries side by side with the difference."""
    import plotly.graph_objects as go
    from plotly.subplots import make_subplots

    from ..output.io import read_plan_directory

    runs = []
    for run in (run_a, run_b):
        if not (run / "summary.json").is_file():
            raise OutputError(f"{run}: no plan here (no summary.json); give two plan directories")
        runs.append(read_plan_directory(run))
    fig = make_subplots(rows=3, cols=1, shared_xaxes=True, vertical_spacing=0.06,
                        subplot_titles=("x̄ of the ZMP [m]", "ȳ of the ZMP [m]",
                                        "stability degree"))
    for (summary, cols), run, color in zip(runs, (run_a, run_b), ("#1f77b4", "#ff7f0e"),
                                           strict=True):
        name = f"{run.name} ({summary['scenario']})"
        for row, key in ((1, "zmp_x"), (2, "zmp_y"), (3, "degree")):
            fig.add_trace(go.Scatter(x=np.asarray(cols["t"], dtype=np.float32),
                                     y=np.asarray(cols[key], dtype=np.float32), mode="lines",
                                     name=name, legendgroup=name, showlegend=row == 1,
                                     line={"color": color}), row=row, col=1)
    fig.update_xaxes(title_text="time [s]", row=3, col=1)
    fig.update_layout(height=720, margin={"l": 60, "r": 20, "t": 40, "b": 40},
                      hovermode="x unified")
    a, b = (scalars(s) for s, _ in runs)
    rows = []
    for key in dict.fromkeys([*a, *b]):
        va, vb = a.get(key), b.get(key)
        diff = "—"
        if isinstance(va, int | float) and isinstance(vb, int | float) \
                and not isinstance(va, bool) and not isinstance(vb, bool):
            diff = format_value(key, vb - va)
        elif va != vb:
            diff = "differs"
        rows.append(f"<tr><th>{html.escape(label(key))}</th><td data-key='{html.escape(key)}' "
                    f"data-run='a'>{html.escape(format_value(key, va))}</td>"
                    f"<td data-key='{html.escape(key)}' data-run='b'>"
                    f"{html.escape(format_value(key, vb))}</td><td>{html.escape(diff)}</td></tr>")
    head = (f"<tr><th></th><th>{html.escape(run_a.name)}</th><th>{html.escape(run_b.name)}</th>"
            "<th>second − first</th></tr>")
    body = (f"<section id='section-compare'>{figure_html(fig, 'compare-plot')}"
            f"<h2>Summaries</h2><table id='compare'>{head}{''.join(rows)}</table></section>")
    return document(f"{run_a.name} against {run_b.name}", body)
