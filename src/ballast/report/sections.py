"""The report's sections of each analysis a plan may carry, each an HTML fragment, or ""
when the plan has no data for it:

- :func:`fastest`: the fastest drive's speed profiles against arc length and where
  stability binds (:doc:`/guide/fastest`);
- :func:`world_task`: the world plane, with the vehicle's derived path, the endpoint's
  task and the rigid carry (:doc:`/guide/level3`);
- :func:`limits`: the wheels' loads against ``min_wheel_load``, the friction required
  against μ, and the joints' speeds and efforts as fractions of their limits (:doc:`/guide/limits`);
- :func:`online`: ``ballast online``'s comparisons (``online.json``, :doc:`/guide/online`).
"""

from __future__ import annotations

import html

import numpy as np

from ..exceptions import MissingExtraError
from ..output.labels import format_value
from .common import figure_html

__all__ = ["fastest", "limits", "online", "world_task"]

_ARMS = ("frozen", "preview", "online", "offline")

def fastest(go, summary: dict, scenario) -> str:
    """The fastest drive (``summary["fastest"]``): the speed profiles [m/s] against arc
    length [m] that :doc:`/guide/fastest` compares (recomputed from the scenario and the limits found:
    the limits' own, the fastest with the ballast arm, with the arm frozen, and toppra's
    frozen-arm optimum where toppra is installed), the stretches where stability binds
    shaded, and the drive times compared."""
    drive = summary.get("fastest")
    if drive is None:
        return ""
    from ..level3.fastest import drive_profiles

    try:
        profiles = drive_profiles(scenario, drive["limits"], drive["limits_frozen"])
    except MissingExtraError:  # no toppra: the three drives ballast's own profile gives
        profiles = drive_profiles(scenario, drive["limits"], drive["limits_frozen"], False)
    styles = {"limits": ("#7f7f7f", "dash"), "fastest (ballast arm)": ("#1f77b4", None),
              "frozen arm": ("#d62728", None),
              "frozen arm, toppra (jerk unlimited)": ("#d62728", "dot")}
    fig = go.Figure()
    for name, (duration, s_arc, v) in profiles.items():
        color, dash = styles.get(name, ("black", None))
        fig.add_trace(go.Scatter(x=np.asarray(s_arc, np.float32), y=np.asarray(v, np.float32),
                                 name=f"{name}: {duration:.3f} s", mode="lines",
                                 line={"color": color, "dash": dash},
                                 hovertemplate="s = %{x:.3f} m<br>%{y:.3f} m/s"))
    shapes = [{"type": "rect", "xref": "x", "yref": "paper", "x0": s0, "x1": s1, "y0": 0,
               "y1": 1, "fillcolor": "#ffbb78", "opacity": 0.35, "line": {"width": 0}}
              for s0, s1 in drive.get("binding", [])]
    fig.add_trace(go.Scatter(x=[None], y=[None], mode="markers", name="stability binds",
                             marker={"color": "#ffbb78", "symbol": "square", "size": 12}))
    fig.update_layout(height=380, shapes=shapes, xaxis_title="arc length [m]",
                      yaxis_title="speed [m/s]", margin={"l": 60, "r": 20, "t": 30, "b": 40})
    rows = "".join(f"<tr><th>{html.escape(name)}</th><td data-key='{key}'>"
                   f"{format_value(key, summary.get(key))}</td></tr>"
                   for name, key in (("the limits' own profile", "duration_limits"),
                                     ("fastest, ballast arm", "duration"),
                                     ("fastest, arm frozen", "duration_frozen"),
                                     ("time-optimal, arm frozen (toppra)",
                                      "duration_frozen_toppra")))
    limits = ", ".join(f"{k} {v:.2f} m/s²" for k, v in drive["limits"].items())
    return (f"<section id='section-fastest'><h2>The fastest drive</h2><p>{drive['plans']} "
            f"plans in {drive['outer_iterations']} rounds; limits found: {limits}.</p>"
            f"<table id='fastest'>{rows}</table>{figure_html(fig, 'fastest-plot')}</section>")


def world_task(go, summary: dict, cols: dict) -> str:
    """A world task (level 3): the plane of O-XYZ with the vehicle's derived path, the
    rigid carry's, the endpoint's task and where the endpoint went."""
    if "ee_world_x" not in cols or "x_free" not in cols:
        return ""
    fig = go.Figure()
    for xk, yk, name, color, dash in (("x", "y", "vehicle, derived", "#1f77b4", None),
                                      ("x_free", "y_free", "vehicle, rigid carry", "#d62728",
                                       "dash"),
                                      ("task_x", "task_y", "endpoint's task", "#2ca02c", None),
                                      ("ee_world_x", "ee_world_y", "endpoint", "#9467bd",
                                       "dot")):
        if xk in cols:
            fig.add_trace(go.Scatter(x=cols[xk], y=cols[yk], name=name, mode="lines",
                                     line={"color": color, "dash": dash},
                                     hovertemplate="X = %{x:.3f} m<br>Y = %{y:.3f} m"))
    fig.update_layout(height=420, xaxis_title="X [m]", yaxis_title="Y [m]",
                      yaxis={"scaleanchor": "x"}, margin={"l": 60, "r": 20, "t": 30, "b": 40})
    level3 = summary.get("level3", {})
    chosen = html.escape(str(level3.get("chosen", "")))
    return (f"<section id='section-world-task'><h2>The world task</h2><p>The vehicle's motion "
            f"derived from the endpoint's task ({chosen}); the rigid carry is the vehicle "
            f"following the task with the arm frozen.</p>{figure_html(fig, 'world-plot')}</section>")


def limits(go, make_subplots, summary: dict, cols: dict, model, scenario) -> str:
    """Wheel loads [N] against the required minimum, the friction coefficient required
    against μ, and each joint's speed and effort over its limit."""
    loads = sorted((k for k in cols if k.startswith("load_")), key=lambda k: int(k[5:]))
    if not loads and "required_friction" not in cols:
        return ""
    t = cols["t"]
    fig = make_subplots(rows=2, cols=1, shared_xaxes=True, vertical_spacing=0.1,
                        subplot_titles=("wheel normal loads [N]", "required friction coefficient"))
    for i, key in enumerate(loads):
        x, y = model.support[i] if i < len(model.support) else (np.nan, np.nan)
        fig.add_trace(go.Scatter(**_envelope(t, cols[key]), mode="lines", name=f"wheel ({x:+.2f}, "
                                 f"{y:+.2f}) m", hovertemplate="%{y:.1f} N"), row=1, col=1)
    need = scenario.stability.min_wheel_load
    if need is not None:
        fig.add_trace(go.Scatter(x=[t[0], t[-1]], y=[need, need], mode="lines",
                                 name="min_wheel_load", line={"color": "black", "dash": "dash"}),
                      row=1, col=1)
    if "required_friction" in cols:
        fig.add_trace(go.Scatter(**_envelope(t, cols["required_friction"]), mode="lines",
                                 name="required friction", line={"color": "#8c564b"}),
                      row=2, col=1)
        mu = summary.get("friction")
        if mu is not None:
            fig.add_trace(go.Scatter(x=[t[0], t[-1]], y=[mu, mu], mode="lines", name="μ",
                                     line={"color": "black", "dash": "dot"}), row=2, col=1)
    fig.update_xaxes(title_text="time [s]", row=2, col=1)
    fig.update_layout(height=560, margin={"l": 60, "r": 20, "t": 40, "b": 40})
    parts = [f"<section id='section-limits'><h2>Physical limits</h2>{figure_html(fig, 'limits-plot')}"]
    ratios = make_subplots(rows=1, cols=2, subplot_titles=("joint speed ÷ its limit",
                                                           "joint effort ÷ its limit"))
    drawn = False
    for j, name in enumerate(model.joint_names):
        for col, key, limit in ((1, f"qd_{name}", model.speed_limit[j]),
                                (2, f"effort_{name}", model.effort_limit[j])):
            if key in cols and np.isfinite(limit) and limit > 0:
                ratios.add_trace(go.Scatter(**_envelope(t, np.abs(cols[key]) / limit), mode="lines",
                                            name=f"{name} ({'speed' if col == 1 else 'effort'})",
                                            hovertemplate="%{y:.3f}"), row=1, col=col)
                drawn = True
    if drawn:
        ratios.update_xaxes(title_text="time [s]")
        ratios.update_layout(height=360, margin={"l": 60, "r": 20, "t": 40, "b": 40})
        parts.append(figure_html(ratios, "joint-limits-plot"))
    joints = summary.get("joints")
    if joints:
        head = ("<tr><th>joint</th><th>peak speed</th><th>speed ÷ limit</th><th>peak "
                "acceleration</th><th>peak effort</th><th>effort ÷ limit</th></tr>")
        body = "".join(
            f"<tr><td>{html.escape(n)}</td><td>{_num(r.get('peak_speed'), 3)}</td>"
            f"<td>{_num(r.get('speed_ratio'), 3)}</td><td>{_num(r.get('peak_accel'), 3)}</td>"
            f"<td>{_num(r.get('peak_effort'), 1)}</td><td>{_num(r.get('effort_ratio'), 3)}</td>"
            "</tr>" for n, r in joints.items())
        parts.append("<p>Peaks per joint (rad/s or m/s, rad/s² or m/s², N m or N; — where the "
                     f"robot gives no limit):</p><table id='joints'>{head}{body}</table>")
    return "".join(parts) + "</section>"


MAX_POINTS = 3000  # per trace of the limits' plots: their extremes kept (see _envelope)


def _envelope(t: np.ndarray, y: np.ndarray, points: int = MAX_POINTS) -> dict:
    """``{"x": t, "y": y}`` thinned to about ``points`` samples, each bin's minimum and maximum kept in
    time order: a long plan's peaks (a wheel's lightest load, a joint's fastest moment) stay
    on the plot, at a bounded page size."""
    n = len(t)
    if n <= points:
        return {"x": t, "y": y}
    bins = points // 2
    edges = np.linspace(0, n, bins + 1).astype(int)
    starts, width = edges[:-1], np.diff(edges)
    full = width.max()
    idx = np.minimum(starts[:, None] + np.arange(full)[None, :], n - 1)  # (bins, full)
    idx = np.where(np.arange(full)[None, :] < width[:, None], idx, starts[:, None])
    window = y[idx]
    lo = idx[np.arange(bins), np.argmin(window, axis=1)]
    hi = idx[np.arange(bins), np.argmax(window, axis=1)]
    keep = np.unique(np.concatenate([lo, hi, [0, n - 1]]))
    return {"x": t[keep], "y": y[keep]}


def _num(value, digits: int) -> str:
    return "—" if value is None else f"{value:.{digits}f}"


def online(go, record: dict | None) -> str:
    """``online.json`` (:doc:`/guide/online`): the executed controller, the frozen arm, the other
    controller at the same horizon and the offline plan, each's minimum stability degree,
    largest excursion outside the valid region and whether it tipped, with the cycles' wall
    times; a bar chart of the minimum degrees."""
    if record is None:
        return ""
    arms = {record["controller"]: record} | record.get("compare", {})
    names = [a for a in _ARMS if a in arms]
    rows = []
    for name in names:
        r = arms[name]
        cyc = r.get("cycle_seconds")
        times = "—" if cyc is None else (f"{cyc['p50'] * 1e3:.2f} / {cyc['p99'] * 1e3:.2f} / "
                                         f"{cyc['max'] * 1e3:.2f}")
        if r.get("failed"):
            cells = "<td>—</td><td>—</td><td class='bad'>no ZMP</td>"
        else:
            cells = (f"<td data-key='min_degree'>{_num(r['min_degree'], 3)}</td>"
                     f"<td data-key='max_outside_valid'>"
                     f"{format_value('max_outside_valid', r['max_outside_valid'])}</td>"
                     f"<td class='{'bad' if r['tipped'] else 'ok'}'>"
                     f"{'yes' if r['tipped'] else 'no'}</td>")
        rows.append(f"<tr><th>{html.escape(name)}</th>{cells}<td>{times}</td></tr>")
    degrees = [arms[n].get("min_degree") for n in names]
    fig = go.Figure(go.Bar(x=names, y=[np.nan if d is None else d for d in degrees],
                           marker={"color": ["#d62728", "#ff7f0e", "#1f77b4", "#7f7f7f"]
                                   [:len(names)]}))
    fig.update_layout(height=300, yaxis_title="min stability degree",
                      margin={"l": 60, "r": 20, "t": 30, "b": 40})
    reveal = f"; the drive's change revealed at {record['reveal']:g} s" \
        if record.get("reveal") is not None else ""
    return (f"<section id='section-online'><h2>Online (online.json)</h2><p>The drive known "
            f"{record['horizon']:g} s ahead, {record['rate']:g} cycles per second, "
            f"{record['cycles']} cycles{reveal}.</p><table id='online'><tr><th>arm</th>"
            "<th>min stability degree</th><th>ZMP outside the valid region, max</th>"
            "<th>tipped</th><th>cycle p50 / p99 / max [ms]</th></tr>" + "".join(rows)
            + f"</table>{figure_html(fig, 'online-plot')}</section>")
