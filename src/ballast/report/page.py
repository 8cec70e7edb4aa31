"""A plan directory's page (``summary.json``, ``plan.csv``, ``verify.json``).

It works from ``file://`` with no network: plotly.js (the copy bundled with the plotly
package) and every style are inlined. It shows an animated 3D view of the robot (its
meshes or particles, :mod:`.shapes`, else sticks between its joints; the support polygon
and the valid region on the ground, the ZMP and the centre of mass projected on it; the
frozen arm and the compensated motion side by side; play/pause and a time slider), the ZMP
against time (full resolution; a marker follows the slider's time), the infeasible spans,
each analysis the plan has (:mod:`.sections`), the summary and MuJoCo's results with
their units (:mod:`.tables`). The animation is decimated to at most ``MAX_FRAMES`` frames;
the plots are not.
"""

from __future__ import annotations

import html
import json
from pathlib import Path

import numpy as np

from ..model.packages import resolve_uri
from ..output.labels import format_time
from . import sections
from .common import document, figure_html, require_plotly
from .tables import quantity_table, scalars

__all__ = ["MAX_FRAMES", "build_report"]

MAX_FRAMES = 120  # animation frames at most


def _read(run_dir: Path):
    from ..model import build_model
    from ..output.io import read_plan_directory
    from ..validation import scenario_from_dict

    summary, cols = read_plan_directory(run_dir)
    scenario = scenario_from_dict(summary["scenario_spec"], f"{run_dir}/summary.json")
    verify = online = None
    if (run_dir / "verify.json").is_file():
        verify = json.loads((run_dir / "verify.json").read_text())
    if (run_dir / "online.json").is_file():
        online = json.loads((run_dir / "online.json").read_text())
    return summary, cols, scenario, build_model(scenario), verify, online


def _sticks(model, kin) -> np.ndarray:
    """(F, K, 3) polylines in O' through the joints to the endpoint, NaN between branches,
    plus each body's centre of mass joined to its joint (the bodies as sticks), of the
    kinematics ``kin`` (F samples)."""
    n = model.n_joints
    segments = []
    for j in range(n):  # each joint to its parent (or to the ground under the base)
        p = model.parent[j]
        start = kin.joint_origins[:, p] if p >= 0 else kin.joint_origins[:, j] * [1, 1, 0]
        segments.append((start, kin.joint_origins[:, j]))
    segments.append((kin.joint_origins[:, model.endpoint_joint], kin.endpoint))
    for b in range(1, len(model.body_mass)):
        segments.append((kin.joint_origins[:, model.body_joint[b]], kin.particles[:, b]))
    nan = np.full_like(kin.endpoint, np.nan)
    return np.stack([x for a, b in segments for x in (a, b, nan)], axis=1)


def _closed(vertices: np.ndarray) -> np.ndarray:
    return np.vstack([vertices, vertices[:1]])


def _mesh(go, vertices, parts, name, legend=True):
    """One Mesh3d of ``parts`` at ``vertices`` (V, 3) (their concatenation)."""
    faces, colors, offset = [], [], 0
    for part in parts:
        faces.append(part.faces + offset)
        colors += [part.color] * len(part.faces)
        offset += len(part.vertices)
    f = np.concatenate(faces).astype(np.int32)
    v = vertices.astype(np.float32)  # [m] to 0.1 µm at 1 m, half the page of float64
    return go.Mesh3d(x=v[:, 0], y=v[:, 1], z=v[:, 2], i=f[:, 0], j=f[:, 1], k=f[:, 2],
                     facecolor=colors, flatshading=True, name=name, showlegend=legend,
                     hoverinfo="name",
                     lighting={"ambient": 0.55, "diffuse": 0.8, "specular": 0.1})


def _scene(fig, go, scenario, model, cols, frames_idx):
    """The 3D view: static ground regions, the robot's two motions (its meshes where they
    can be read, else sticks), ZMP and CoM markers."""
    from ..stability.build import build_regions
    from .shapes import pose_parts, robot_parts

    regions = build_regions(scenario, model)
    q = np.column_stack([cols[f"q_{n}"] for n in model.joint_names])
    urdf = scenario.robot is not None
    try:
        parts = robot_parts(model, resolve_uri(scenario.robot.urdf) if urdf else None)
    except (OSError, ValueError):  # the URDF is gone since the plan: sticks
        parts = []
    here = np.zeros(3)
    shift = np.array([0.0, 1.2 * float(np.ptp(model.support[:, 1]) + 0.6), 0.0])  # side by side
    kin = model.forward(q[frames_idx])
    com = model.com(q[frames_idx])
    zmp = np.column_stack([cols["zmp_x"], cols["zmp_y"]])[frames_idx]
    zmp_free = np.column_stack([cols["zmp_free_x"], cols["zmp_free_y"]])[frames_idx]
    com0 = model.com(model.q0[None])[0]

    def line(p, name, color, width=6, dash=None, legend=True):
        return go.Scatter3d(x=p[:, 0], y=p[:, 1], z=p[:, 2], mode="lines", name=name,
                            line={"color": color, "width": width, **({"dash": dash} if dash
                                                                     else {})},
                            showlegend=legend)

    def ground(poly, name, color, dash=None, at=here, legend=True):
        p = np.column_stack([poly, np.zeros(len(poly))]) + at
        return line(p, name, color, 3, dash, legend)

    def point(xy, z, name, color, symbol="circle", at=here):
        return go.Scatter3d(x=[xy[0] + at[0]], y=[xy[1] + at[1]], z=[z], mode="markers",
                            name=name, marker={"color": color, "size": 5, "symbol": symbol})

    support, valid = _closed(regions.stable.vertices), _closed(regions.valid.vertices)
    static = [ground(support, "support polygon", "black"),
              ground(valid, "valid region", "green", "dash"),
              ground(support, "support polygon (frozen arm)", "black", at=shift, legend=False),
              ground(valid, "valid region (frozen arm)", "green", "dash", at=shift,
                     legend=False)]
    terrain = _ground_in_vehicle(scenario, model, cols, frames_idx)
    obstacles, pair_at = _collisions(go, scenario, model, cols, frames_idx, kin, shift)
    static += obstacles

    def markers(k):
        out = [point(zmp[k], 0.0, "ZMP (compensated)", "#1f77b4", "diamond"),
               point(com[k, :2], 0.0, "CoM projection", "#2ca02c", "x"),
               point(zmp_free[k], 0.0, "ZMP (frozen arm)", "#d62728", "diamond", at=shift),
               point(com0[:2], 0.0, "CoM projection (frozen)", "#2ca02c", "x", at=shift)]
        if terrain is not None:  # SPEC §18: the ground around the robot and gravity, in O'
            grid, down = terrain[0][k], terrain[1][k]
            out += [go.Surface(x=grid[..., 0], y=grid[..., 1], z=grid[..., 2], name="ground",
                               showscale=False, opacity=0.35, colorscale="Greys",
                               showlegend=True),
                    line(np.vstack([com[k], com[k] + 0.3 * down]), "gravity", "#9467bd", 5)]
        if pair_at is not None:  # SPEC §19: the world's obstacles, the closest pair
            out += pair_at(k)
        return out
    moving = [p for p in parts if p.moving]
    fixed = [p for p in parts if not p.moving]
    if moving:
        kin0 = model.forward(model.q0[None])
        if fixed:
            v = pose_parts(model, kin0, fixed, urdf)[0]
            static += [_mesh(go, v, fixed, "vehicle"),
                       _mesh(go, v + shift, fixed, "vehicle (frozen arm)", legend=False)]
        static.append(_mesh(go, pose_parts(model, kin0, moving, urdf)[0] + shift, moving,
                            "frozen arm"))
        posed = pose_parts(model, kin, moving, urdf).astype(np.float32)
        first = _mesh(go, posed[0], moving, "compensated arm")
        # in the frames a mesh's faces and colours stay: only its vertices move
        arm = lambda k: go.Mesh3d(x=posed[k, :, 0], y=posed[k, :, 1], z=posed[k, :, 2])  # noqa: E731
    else:  # sticks
        frozen = _sticks(model, model.forward(model.q0[None]))[0]
        sticks = _sticks(model, kin)
        static.append(line(frozen + shift, "frozen arm", "#d62728"))
        arm = lambda k: line(sticks[k], "compensated arm", "#1f77b4")  # noqa: E731
        first = arm(0)
    for trace in [*static, first, *markers(0)]:
        fig.add_trace(trace)
    traces = list(range(len(static), len(fig.data)))
    t = cols["t"][frames_idx]
    fig.frames = [go.Frame(data=[arm(k), *markers(k)], name=f"{t[k]:.3f}", traces=traces)
                  for k in range(len(frames_idx))]
    steps = [{"method": "animate", "label": f"{t[k]:.2f}",
              "args": [[f"{t[k]:.3f}"], {"mode": "immediate", "frame": {"duration": 0,
                                                                          "redraw": True},
                                           "transition": {"duration": 0}}]}
             for k in range(len(frames_idx))]
    fig.update_layout(
        scene={"aspectmode": "data", "xaxis_title": "x̄ [m]", "yaxis_title": "ȳ [m]",
               "zaxis_title": "z̄ [m]", "camera": {"eye": {"x": 1.6, "y": -1.6, "z": 0.9}}},
        height=620, margin={"l": 0, "r": 0, "t": 40, "b": 0},
        title="the robot in O': compensated (left) and frozen arm (right)",
        updatemenus=[{"type": "buttons", "showactive": False, "x": 0.02, "y": 0.02,
                      "buttons": [
                          {"label": "play", "method": "animate",
                           "args": [None, {"frame": {"duration": 40, "redraw": True},
                                           "fromcurrent": True, "transition": {"duration": 0}}]},
                          {"label": "pause", "method": "animate",
                           "args": [[None], {"mode": "immediate", "frame": {"duration": 0,
                                                                              "redraw": False}}]}]}],
        sliders=[{"active": 0, "steps": steps, "x": 0.12, "len": 0.86, "y": 0.02,
                  "currentvalue": {"prefix": "t = ", "suffix": " s"}}])


def _obstacle_mesh(trimesh, spec):
    """An ``[[obstacle]]``'s triangle mesh in its own frame: vertices (V, 3) [m], faces (F, 3)."""
    size = np.asarray(spec.size, dtype=float)
    if spec.shape == "box":
        mesh = trimesh.creation.box(extents=size)
    elif spec.shape == "sphere":
        mesh = trimesh.creation.icosphere(subdivisions=2, radius=size[0])
    else:
        mesh = trimesh.creation.cylinder(radius=size[0], height=size[1], sections=24)
    return np.asarray(mesh.vertices, dtype=float), np.asarray(mesh.faces, dtype=np.int64)


def _collisions(go, scenario, model, cols, frames_idx, kin, shift):
    """:doc:`/guide/collisions` in the 3D view: the obstacles (those on the vehicle once, the world's per
    frame,
    seen from O') and, per frame, the closest checked pair's nearest points joined by a line
    named with its distance (``shift``: where the frozen arm's view is). Returns (static
    traces, per-frame traces for frame k), or
    ``([], None)`` where nothing is checked."""
    from ..collision.distance import pair_distances
    from ..collision.pairs import build_pairs
    from ..collision.shapes import obstacle_placement
    from ..motion.ground import frame_rotation
    from .shapes import _trimesh

    check = build_pairs(scenario, model, scenario.name)
    if check is None or not len(check.pairs):
        return [], None
    k = np.asarray(frames_idx)
    zero = np.zeros(len(k))
    rot = frame_rotation(cols["yaw"][k], cols["pitch"][k] if "pitch" in cols else zero,
                         cols["roll"][k] if "roll" in cols else zero)
    origin = np.column_stack([cols["x"][k], cols["y"][k],
                              cols["ground_z"][k] if "ground_z" in cols else zero])
    d = pair_distances(check.bodies, check.pairs, kin, (origin, rot), check.margin)
    closest = d.closest
    rows = np.arange(len(k))
    a, b, _ = d.nearest(rows, closest)
    names = check.names
    trimesh = _trimesh()
    static, moving = [], []
    for spec in scenario.obstacle:
        if trimesh is None:
            break
        v, f = _obstacle_mesh(trimesh, spec)
        rotation, position = obstacle_placement(spec)
        placed = v @ rotation.T + position
        name = spec.name or f"obstacle_{len(static) + len(moving)}"
        if spec.frame == "vehicle":  # beside both views
            static += [go.Mesh3d(x=p[:, 0], y=p[:, 1], z=p[:, 2], i=f[:, 0], j=f[:, 1],
                                 k=f[:, 2], color="#8c564b", opacity=0.5, name=name,
                                 showlegend=legend, hoverinfo="name")
                       for p, legend in ((placed, True), (placed + shift, False))]
        else:  # O-XYZ → O' per frame: Rᵀ (p − o)
            seen = np.einsum("fji,fvj->fvi", rot, placed[None] - origin[:, None, :])
            moving.append((name, seen.astype(np.float32), f))

    def frame(i: int) -> list:
        out = [go.Mesh3d(x=v[i, :, 0], y=v[i, :, 1], z=v[i, :, 2], i=f[:, 0], j=f[:, 1],
                         k=f[:, 2], color="#8c564b", opacity=0.5, name=name, showlegend=True,
                         hoverinfo="name") for name, v, f in moving]
        near = d.value[i, closest[i]]
        colour = "#d62728" if near < check.margin else "#ff7f0e"
        out.append(go.Scatter3d(
            x=[a[i, 0], b[i, 0]], y=[a[i, 1], b[i, 1]], z=[a[i, 2], b[i, 2]],
            mode="lines+markers", line={"color": colour, "width": 5},
            marker={"size": 3, "color": colour},
            name=f"closest: {names[closest[i]]}, {near * 1e3:.1f} mm", showlegend=True))
        return out

    return static, frame


def _ground_in_vehicle(scenario, model, cols, frames_idx, half: float = 1.0, nodes: int = 21):
    """On terrain (plan.csv's ``pitch``): per frame, the ground within ``half`` [m] of the
    vehicle, (F, nodes, nodes, 3) in O' (``Rᵀ (p − o)``), and gravity's direction (F, 3) in O';
    None on level ground."""
    if "pitch" not in cols:
        return None
    from ..motion.ground import frame_rotation
    from ..terrain import build_terrain

    surface = build_terrain(scenario, model.support).surface
    k = np.asarray(frames_idx)
    rot = frame_rotation(cols["yaw"][k], cols["pitch"][k], cols["roll"][k])  # (F, 3, 3)
    origin = np.column_stack([cols["x"][k], cols["y"][k], cols["ground_z"][k]])
    u = np.linspace(-half, half, nodes)
    plane = np.stack(np.meshgrid(u, u, indexing="xy"), axis=-1)  # (n, n, 2) in O'
    flat = np.concatenate([plane, np.zeros(plane.shape[:2] + (1,))], axis=-1)
    world = origin[:, None, None, :] + np.einsum("fij,abj->fabi", rot, flat)
    world[..., 2] = surface.height(world[..., :2])  # the ground under each point
    grid = np.einsum("fji,fabj->fabi", rot, world - origin[:, None, None, :])
    down = np.einsum("fji,j->fi", rot, np.array([0.0, 0.0, -1.0]))
    return grid, down


def _zmp_plots(go, make_subplots, cols):
    fig = make_subplots(rows=2, cols=1, shared_xaxes=True, vertical_spacing=0.08,
                        subplot_titles=("x̄ of the ZMP [m]", "ȳ of the ZMP [m]"))
    t = cols["t"]
    for row, axis in ((1, "x"), (2, "y")):
        for key, name, color, dash in ((f"zmp_free_{axis}", "frozen arm", "#d62728", None),
                                       (f"zmp_target_{axis}", "corrected target", "#7f7f7f",
                                        "dash"),
                                       (f"zmp_{axis}", "compensated", "#1f77b4", None)):
            fig.add_trace(go.Scatter(x=t, y=cols[key], name=name, mode="lines",
                                     line={"color": color, "dash": dash},
                                     legendgroup=name, showlegend=row == 1,
                                     hovertemplate="t = %{x:.3f} s<br>%{y:.4f} m"), row=row,
                          col=1)
    fig.update_xaxes(title_text="time [s]", row=2, col=1)
    fig.update_layout(height=520, margin={"l": 60, "r": 20, "t": 40, "b": 40},
                      hovermode="x unified",
                      shapes=[{"type": "line", "xref": "x", "yref": "paper", "x0": t[0],
                               "x1": t[0], "y0": 0, "y1": 1, "line": {"color": "#ff7f0e"}}])
    return fig


_LINK_JS = """(function(){var s=document.getElementById('robot-view'),z=document.getElementById('zmp-plots');
if(!s||!z){return;}function at(t){Plotly.relayout(z,{'shapes[0].x0':t,'shapes[0].x1':t});}
s.on('plotly_sliderchange',function(e){at(parseFloat(e.step.label));});
s.on('plotly_animatingframe',function(e){at(parseFloat(e.name));});})();"""


def build_report(run_dir: str | Path) -> str:
    """The HTML page of a plan directory (``plan.csv``, ``summary.json``, ``verify.json``,
    ``online.json``)."""
    require_plotly()
    import plotly.graph_objects as go
    from plotly.subplots import make_subplots

    run_dir = Path(run_dir)
    summary, cols, scenario, model, verify, online = _read(run_dir)
    n = len(cols["t"])
    frames_idx = np.unique(np.linspace(0, n - 1, min(MAX_FRAMES, n)).round().astype(int))
    scene = go.Figure()
    _scene(scene, go, scenario, model, cols, frames_idx)
    # the plots' columns in float32 (1e-7 relative, far below a pixel): half the page
    light = {k: np.asarray(v, dtype=np.float32) if np.asarray(v).dtype.kind == "f" else v
             for k, v in cols.items()}
    zmp = _zmp_plots(go, make_subplots, light)
    scene_html = figure_html(scene, "robot-view", auto_play=False)
    zmp_html = figure_html(zmp, "zmp-plots")
    top = scalars(summary)
    spans = summary.get("spans", [])
    spans_html = ("<p class='ok'>feasible: no infeasible span.</p>" if not spans else
                  "<table id='spans'><tr><th>reason</th><th>from [s]</th><th>to [s]</th>"
                  "<th>detail</th></tr>" + "".join(
                      f"<tr><td>{html.escape(s['reason'])}</td>"
                      f"<td>{format_time(s['t_start'], summary['dt'])}</td>"
                      f"<td>{format_time(s['t_end'], summary['dt'])}</td>"
                      f"<td>{html.escape(s['detail'])}</td></tr>"
                      for s in spans) + "</table>")
    verify_html = ""
    if verify is not None:
        verify_html = ("<section id='section-verify'><h2>MuJoCo (verify.json)</h2>"
                       + quantity_table(scalars(verify, flatten=True), "verify") + "</section>")
    analyses = (sections.online(go, online) + sections.fastest(go, summary, scenario)
                + sections.world_task(go, summary, light)
                + sections.limits(go, make_subplots, summary, light, model, scenario))
    state = '<span class="ok">feasible</span>' if summary["feasible"] else \
        '<span class="bad">infeasible</span>'
    return document(f"plan {summary['scenario']}", f"""<p>{state}; {summary['samples']} samples at
{summary['dt'] * 1e3:g} ms; {len(frames_idx)} animation frames.</p>
<h2>The robot</h2>{scene_html}
<h2>ZMP against time</h2>{zmp_html}
<h2>Where the plan falls short</h2>{spans_html}
{analyses}
<h2>Summary (summary.json)</h2>{quantity_table(top, "summary")}
{verify_html}
<script>{_LINK_JS}</script>""")
