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


def sweep_page(directory: Path) -> str:
    """A sweep: the envelope as heatmaps of the compensated minimum degree over its first
    two fields (one per value of a third), each cell's hover naming its row."""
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
    parts = []
    for n, (key, rows) in enumerate(sorted(groups.items())):
        xs = sorted({r[fx] for r in rows})
        ys = sorted({r[fy] for r in rows}) if fy is not None else [0]
        z = np.full((len(ys), len(xs)), np.nan)
        text = [["" for _ in xs] for _ in ys]
        for r in rows:
            i = ys.index(r[fy]) if fy is not None else 0
            j = xs.index(r[fx])
            z[i, j] = r["min_degree"] if r["min_degree"] is not None else np.nan
            text[i][j] = "<br>".join(
                [f"{f} = {r[f]:g}" for f in fields if f is not None]
                + [f"{label(k)}: {format_value(k, r.get(k))}" for k in shown if k in r])
        fig = go.Figure(go.Heatmap(x=xs, y=ys, z=z, text=text, hoverinfo="text",
                                   colorscale="RdYlGn", zmid=0.0,
                                   colorbar={"title": "min degree"}))
        fig.update_layout(height=460, xaxis_title=fx, yaxis_title=fy or "",
                          margin={"l": 70, "r": 20, "t": 40, "b": 50},
                          title=", ".join(f"{f} = {v:g}" for f, v in zip(rest, key, strict=True))
                          or "the envelope")
        parts.append(figure_html(fig, f"sweep-heatmap-{n}"))
    body = (f"<p>{html.escape(str(meta.get('source', '')))}: {meta.get('combinations')} plans "
            f"over {', '.join(html.escape(f) for f in meta['fields'])}. Colour: the compensated "
            "plan's minimum stability degree (below 0 it tips); hover a cell for its row.</p>"
            + "".join(parts))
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
