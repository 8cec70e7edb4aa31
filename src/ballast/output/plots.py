"""Figures of a :class:`~ballast.planner.result.Plan`, as in the paper (Figs. 4–7).

Plots never recompute physics: they draw what the plan carries. They use
:class:`matplotlib.figure.Figure` directly, so they work headless and do not
touch the global pyplot state. Not imported by ``import ballast``.
"""

from __future__ import annotations

import os
import signal
import threading
import traceback
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Polygon

from ..exceptions import OutputError
from ..frames import vehicle_to_world
from ..planner.result import Plan
from ..stability.regions import ConvexRegion

__all__ = [
    "carry",
    "endpoint",
    "estop",
    "limits",
    "save_figures",
    "vehicle_motion",
    "verification",
    "world_path",
    "zmp_path",
    "zmp_time",
]

_C_FREE = "#d62728"  # un-corrected
_C_TARGET = "#1f77b4"  # corrected
_C_ZMP = "#2ca02c"  # achieved
_FIGSIZE = (7.0, 4.6)


def _region_patch(region: ConvexRegion, **kw) -> Polygon:
    return Polygon(region.vertices, closed=True, fill=False, **kw)


def _region_band(ax, regions, k: int) -> tuple[float, float]:
    """Shade the valid region's extent along axis ``k`` and mark the stable region's edges.

    Returns the stable region's extent (lo, hi) [m].
    """
    vlo, vhi = regions.valid.vertices[:, k].min(), regions.valid.vertices[:, k].max()
    slo, shi = regions.stable.vertices[:, k].min(), regions.stable.vertices[:, k].max()
    ax.axhspan(vlo, vhi, color="0.9", label="valid stable region")
    for v in (slo, shi):
        ax.axhline(v, color="k", lw=1.0)
    return slo, shi


def vehicle_motion(plan: Plan) -> Figure:
    """Fig. 4: the vehicle's distance along its path, speed and accelerations against time.

    The lateral acceleration (positive to the left) is drawn when the path bends.
    """
    curved = bool(np.abs(plan.lateral_accel).max() > 1e-9)
    fig = Figure(figsize=(_FIGSIZE[0], _FIGSIZE[1] * (1.25 if curved else 1.0)),
                 layout="constrained")
    axs = fig.subplots(4 if curved else 3, 1, sharex=True)
    step = np.linalg.norm(np.diff(plan.position, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(step)])
    series = [(s, "distance [m]"), (plan.speed, "speed [m/s]"),
              (plan.path_accel, "acceleration\nalong [m/s²]")]
    if curved:
        series.append((plan.lateral_accel, "lateral\nacceleration [m/s²]"))
    for ax, (y, label) in zip(axs, series, strict=True):
        ax.plot(plan.t, y, color="k", lw=1.5)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axs[-1].set_xlabel("time [s]")
    fig.suptitle(f"Vehicle motion ({plan.scenario_name})")
    return fig


def zmp_path(plan: Plan) -> Figure:
    """Fig. 5: the ZMP in the X'–Y' plane with the regions and one S→G moved path."""
    fig = Figure(figsize=(9.0, 4.8), layout="constrained")
    ax = fig.subplots()
    reg = plan.regions
    ax.add_patch(_region_patch(reg.prohibitive, ls=":", lw=1.5, ec="0.3",
                               label="prohibitive boundary"))
    ax.add_patch(_region_patch(reg.stable, ls="-", lw=2.0, ec="k", label="stable region"))
    contacts = np.asarray(plan.model.support)
    ax.plot(contacts[:, 0], contacts[:, 1], "ks", ms=6, mfc="w", label="wheel contacts")
    ax.add_patch(_region_patch(reg.valid, ls="--", lw=1.5, ec="0.2", label="valid stable region"))
    ax.plot(*plan.zmp_free.T, color=_C_FREE, lw=1.8, label="un-corrected ZMP")
    ax.plot(*plan.zmp_target.T, color=_C_TARGET, lw=1.8, ls="--", label="corrected ZMP")
    ax.plot(*plan.zmp.T, color=_C_ZMP, lw=1.0, alpha=0.8, label="achieved ZMP")
    if len(plan.moved_path) > 1:
        path = plan.moved_path
        ax.plot(*path.T, "o-", color="#9467bd", ms=3, lw=1,
                label=f"moved path S→G ({len(path) - 1} steps, t = {plan.moved_path_time:.3f} s)")
        ax.annotate("S", path[0], xytext=(6, 6), textcoords="offset points", weight="bold")
        ax.annotate("G", path[-1], xytext=(-12, -14), textcoords="offset points", weight="bold")
    ax.plot(*reg.goal, "k+", ms=10, mew=1.5, label="goal state")
    lo, hi = reg.prohibitive.vertices.min(axis=0), reg.prohibitive.vertices.max(axis=0)
    pad = 0.05 * (hi - lo).max()
    ax.set_ylim(lo[1] - pad, hi[1] + pad)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x̄ [m]  (X', forward)")
    ax.set_ylabel("ȳ [m]")
    ax.grid(alpha=0.3)
    fig.legend(loc="outside right center", fontsize=8)
    fig.suptitle(f"ZMP moved path by the potential method ({plan.scenario_name})")
    return fig


def zmp_time(plan: Plan) -> Figure:
    """Fig. 6: ZMP x̄ and ȳ against time, un-corrected, corrected and achieved, with the valid band."""
    fig = Figure(figsize=_FIGSIZE, layout="constrained")
    axs = fig.subplots(2, 1, sharex=True)
    reg = plan.regions
    for k, (ax, name) in enumerate(zip(axs, ("x̄", "ȳ"), strict=True)):
        slo, shi = _region_band(ax, reg, k)
        ax.plot(plan.t, plan.zmp_free[:, k], color=_C_FREE, lw=1.5, label="un-corrected")
        ax.plot(plan.t, plan.zmp_target[:, k], color=_C_TARGET, lw=1.5, ls="--",
                label="corrected")
        ax.plot(plan.t, plan.zmp[:, k], color=_C_ZMP, lw=1.0, label="achieved")
        ax.set_ylabel(f"{name} ZMP [m]")
        ax.set_ylim(slo - 0.25 * (shi - slo), shi + 0.25 * (shi - slo))
        ax.grid(alpha=0.3)
    axs[0].plot([], [], color="k", lw=1.0, label="stable region edge")
    handles, labels = axs[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncols=5, fontsize=8)
    axs[-1].set_xlabel("time [s]")
    fig.suptitle(f"ZMP trajectory in O' ({plan.scenario_name})")
    return fig


def endpoint(plan: Plan) -> Figure:
    """Fig. 7: the arm endpoint's x̄, ȳ, z̄ in O' against time (frozen posture dashed)."""
    fig = Figure(figsize=_FIGSIZE, layout="constrained")
    ax = fig.subplots()
    for k, (name, colour) in enumerate(zip("xyz", ("#1f77b4", "#ff7f0e", "#2ca02c"),
                                           strict=True)):
        ax.plot(plan.t, plan.endpoint[:, k], color=colour, lw=1.8, label=f"{name}̄ (compensated)")
        ax.axhline(plan.endpoint_free[k], color=colour, lw=1.0, ls="--", alpha=0.7,
                   label=f"{name}̄ (frozen)")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("endpoint position in O' [m]")
    ax.grid(alpha=0.3)
    fig.legend(loc="outside right center", fontsize=8)
    fig.suptitle(f"Position of the manipulator's endpoint in O' ({plan.scenario_name})")
    return fig


def task(plan: Plan) -> Figure:
    """Level 2: the endpoint against its task over time, in O', and the error between them."""
    fig = Figure(figsize=(7.0, 5.5), layout="constrained")
    axs = fig.subplots(2, 1, sharex=True, height_ratios=[2, 1])
    for k, (name, colour) in enumerate(zip("xyz", ("#1f77b4", "#ff7f0e", "#2ca02c"),
                                           strict=True)):
        axs[0].plot(plan.t, plan.task[:, k], color=colour, lw=3.0, alpha=0.35,
                    label=f"task {name}̄")
        axs[0].plot(plan.t, plan.endpoint[:, k], color=colour, lw=1.2, label=f"endpoint {name}̄")
    axs[0].set_ylabel("position in O' [m]")
    axs[0].grid(alpha=0.3)
    axs[0].legend(fontsize=8, ncols=3)
    error = np.linalg.norm(plan.endpoint - plan.task, axis=1)
    axs[1].semilogy(plan.t, np.maximum(error, 1e-12), color="k", lw=1.2,
                    label="|endpoint − task|")
    axs[1].axhline(plan.scenario.task.tolerance, color="#d62728", ls="--", lw=1.0,
                   label=f"tolerance {plan.scenario.task.tolerance:g} m")
    if plan.task_orientation_error is not None:
        axs[1].semilogy(plan.t, np.maximum(plan.task_orientation_error, 1e-12), color="#9467bd",
                        lw=1.0, label="orientation error [rad]")
    axs[1].set_ylabel("error [m]")
    axs[1].set_xlabel("time [s]")
    axs[1].grid(alpha=0.3, which="both")
    axs[1].legend(fontsize=8)
    fig.suptitle(f"Endpoint task ({plan.scenario_name}): max error {error.max():.2e} m")
    return fig


def speed(plan: Plan) -> Figure:
    """Level 3: the speed profiles against arc length, the stretches where stability binds
    shaded."""
    drive = plan.drive
    fig = Figure(figsize=_FIGSIZE, layout="constrained")
    ax = fig.subplots()
    styles = {"limits": ("0.5", "--"), "fastest (ballast arm)": (_C_ZMP, "-"),
              "frozen arm": (_C_FREE, "-"), "frozen arm, toppra (jerk unlimited)": (_C_FREE, ":")}
    durations = {"limits": drive.duration_limits, "fastest (ballast arm)": drive.duration,
                 "frozen arm": drive.duration_frozen,
                 "frozen arm, toppra (jerk unlimited)": drive.duration_frozen_toppra}
    for name, (s_arc, v) in drive.profiles.items():
        colour, ls = styles.get(name, ("k", "-"))
        ax.plot(s_arc, v, color=colour, ls=ls, lw=1.8, label=f"{name}: {durations[name]:.3f} s")
    for k, (a, b) in enumerate(drive.binding):
        ax.axvspan(a, b, color="#ffbb78", alpha=0.35, label="stability binds" if k == 0 else None)
    ax.set_xlabel("arc length [m]")
    ax.set_ylabel("speed [m/s]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="lower center")
    fig.suptitle(f"Fastest drive ({plan.scenario_name}): {drive.duration:.3f} s, "
                 f"{drive.duration / drive.duration_frozen_toppra:.2f} × the frozen arm's optimum")
    return fig


def _footprints(ax, plan: Plan, count: int) -> np.ndarray:
    """Draw the support polygon in the world at ``count`` moments of the motion (and its
    first and last sample); returns those samples."""
    stable = plan.regions.stable.vertices
    moving = np.flatnonzero(np.abs(plan.speed) > 1e-6)
    pick = moving[np.linspace(0, len(moving) - 1, count).astype(int)] if moving.size \
        else np.array([0])
    samples = np.unique(np.concatenate([[0], pick, [plan.samples - 1]]))
    for n, k in enumerate(samples):
        c, s = np.cos(plan.yaw[k]), np.sin(plan.yaw[k])
        corners = plan.position[k] + stable @ np.array([[c, s], [-s, c]])
        ax.add_patch(Polygon(corners, closed=True, fill=False, ec="0.45", lw=0.9,
                             label="support polygon" if n == 0 else None))
    return samples


def world_path(plan: Plan, footprints: int = 12) -> Figure:
    """The path in the world plane, the vehicle's footprint at intervals and the ZMP in the world."""
    fig = Figure(figsize=(7.5, 6.0), layout="constrained")
    ax = fig.subplots()
    ax.plot(*plan.position.T, color="k", lw=1.2, label="vehicle origin O'")
    stable = plan.regions.stable.vertices
    for k in _footprints(ax, plan, footprints):
        c, s = np.cos(plan.yaw[k]), np.sin(plan.yaw[k])
        ax.plot(*(plan.position[k] + 0.6 * np.abs(stable).max() * np.array([c, s])),
                marker=(3, 0, np.degrees(plan.yaw[k]) - 90), color="0.45", ms=5)
    free_pose = (plan.position, plan.yaw) if plan.carry is None else (
        plan.carry.pose_free[:, :2], plan.carry.pose_free[:, 2])  # level 3: the rigid carry's
    free_world = vehicle_to_world(plan.zmp_free, *free_pose)
    ax.plot(*free_world.T, color=_C_FREE, lw=1.2,
            label="un-corrected ZMP" if plan.carry is None else "rigid carry's ZMP")
    ax.plot(*plan.zmp_world.T, color=_C_ZMP, lw=1.2, label="achieved ZMP")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("X [m]")
    ax.set_ylabel("Y [m]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="best")
    fig.suptitle(f"Path in the world plane ({plan.scenario_name})")
    return fig


def carry(plan: Plan, footprints: int = 10) -> Figure:
    """Level 3: the endpoint's world task, the vehicle's derived path and the rigid carry's in
    the world plane (footprints at intervals), and the stability degree of both against time."""
    fig = Figure(figsize=(8.0, 9.0), layout="constrained")
    ax, axd = fig.subplots(2, 1, height_ratios=[2.2, 1])
    c = plan.carry
    ax.plot(*c.task_world[:, :2].T, color="#9467bd", lw=3.0, alpha=0.5, label="endpoint's task")
    ax.plot(*c.pose_free[:, :2].T, color=_C_FREE, lw=1.2, ls="--",
            label="rigid carry: vehicle origin")
    ax.plot(*plan.position.T, color="k", lw=1.2, label="derived: vehicle origin")
    for n, k in enumerate(_footprints(ax, plan, footprints)):
        ee = plan.endpoint_world[k]
        ax.plot([plan.position[k, 0], ee[0]], [plan.position[k, 1], ee[1]], color="0.6", lw=0.8,
                label="O' to the endpoint" if n == 0 else None)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("X [m]")
    ax.set_ylabel("Y [m]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="best")
    axd.axhspan(0.0, plan.regions.safety_room / plan.regions.stable.inradius, color="0.9",
                label="outside the valid region")
    axd.plot(plan.t, plan.degree_free, color=_C_FREE, lw=1.2,
             label=f"rigid carry (min {plan.degree_free.min():.3f})")
    axd.plot(plan.t, plan.degree, color=_C_ZMP, lw=1.2,
             label=f"derived, {c.chosen} (min {plan.degree.min():.3f})")
    axd.set_xlabel("time [s]")
    axd.set_ylabel("stability degree")
    axd.grid(alpha=0.3)
    axd.legend(fontsize=8, loc="lower left")
    fig.suptitle(f"Level 3 ({plan.scenario_name}): the vehicle's motion derived from the "
                 "endpoint's task")
    return fig


def limits(plan: Plan) -> Figure:
    """:doc:`/guide/limits`: each wheel's load (with ``min_wheel_load``), the friction the motion needs
    (with μ), the joints' speeds and efforts as fractions of their limits, and the Force-Angle
    measure of the un-corrected and the compensated motion, against time."""
    m, f = plan.measures, plan.measures_free
    fig = Figure(figsize=(7.5, 9.0), layout="constrained")
    axs = fig.subplots(4, 1, sharex=True)
    for i in range(m.loads.shape[1]):
        axs[0].plot(plan.t, m.loads[:, i], lw=1.0, label=f"contact {i}")
    bound = plan.scenario.stability.min_wheel_load
    if bound is not None:
        axs[0].axhline(bound, color="k", ls="--", lw=1.0, label=f"min_wheel_load {bound:g} N")
    axs[0].set_ylabel("wheel load [N]")
    axs[0].legend(fontsize=7, ncols=3)
    axs[1].plot(plan.t, np.minimum(m.required_friction, 10.0), color="k", lw=1.2,
                label="required")
    if plan.friction is not None:
        axs[1].axhline(plan.friction, color=_C_FREE, ls="--", lw=1.0, label=f"μ = {plan.friction:g}")
    axs[1].set_ylabel("friction [1]")
    axs[1].legend(fontsize=7)
    model = plan.model
    for j, name in enumerate(plan.joint_names):
        for values, limit, style, what in ((m.qd, model.speed_limit, "-", "speed"),
                                           (m.effort, model.effort_limit, ":", "effort")):
            if np.isfinite(limit[j]):
                axs[2].plot(plan.t, np.abs(values[:, j]) / limit[j], ls=style, lw=1.0,
                            label=f"{name} {what}")
    axs[2].axhline(1.0, color="k", lw=1.0)
    axs[2].set_ylabel("fraction of the\njoint's limit")
    if axs[2].get_legend_handles_labels()[0]:
        axs[2].legend(fontsize=6, ncols=3)
    if f is not None:
        axs[3].plot(plan.t, f.force_angle, color=_C_FREE, lw=1.2, label="un-corrected")
    axs[3].plot(plan.t, m.force_angle, color=_C_ZMP, lw=1.2, label="compensated")
    axs[3].axhline(0.0, color="k", lw=1.0)
    axs[3].set_ylabel("Force-Angle β\n[rad N m]")
    axs[3].set_xlabel("time [s]")
    axs[3].legend(fontsize=7)
    for ax in axs:
        ax.grid(alpha=0.3)
    fig.suptitle(f"Physical limits ({plan.scenario_name})")
    return fig


def clearance(plan: Plan) -> Figure:
    """:doc:`/guide/collisions`: the least distance of the checked pairs against time, the margin, and the
    stretches where a pair comes within it (its ``collision`` spans)."""
    c = plan.clearance
    fig = Figure(figsize=(7.5, 3.2), layout="constrained")
    ax = fig.subplots()
    ax.plot(plan.t, c.distance * 1e3, color=_C_ZMP, lw=1.2, label="least distance")
    ax.axhline(c.margin * 1e3, color="k", ls="--", lw=1.0, label=f"margin {c.margin * 1e3:g} mm")
    for s in plan.spans:
        if s.reason == "collision":
            ax.axvspan(s.t_start, s.t_end, color=_C_FREE, alpha=0.2, lw=0)
    k = int(np.argmin(c.distance))
    ax.annotate(f"{c.names[int(c.closest[k])]}: {c.distance[k] * 1e3:.1f} mm",
                (plan.t[k], c.distance[k] * 1e3), textcoords="offset points", xytext=(6, -12),
                fontsize=8)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("least distance [mm]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.suptitle(f"Collisions ({plan.scenario_name})")
    return fig


def estop(analysis, name: str) -> Figure:
    """E-stops: the minimum stability degree after the trigger against the trigger's time, for
    each response, with the tipping line (degree 0: the ZMP on the stable region's edge) and
    the valid region's edge.

    Parameters
    ----------
    analysis : ballast.estop.analysis.EStopAnalysis
    name : str
        The scenario's name.
    """
    fig = Figure(figsize=_FIGSIZE, layout="constrained")
    ax = fig.subplots()
    colours = {"frozen": _C_FREE, "reactive": _C_ZMP, "planned": _C_TARGET}
    for response in analysis.responses:
        rows = [r for r in analysis.rows if r["response"] == response]
        t = np.array([r["t_trigger"] for r in rows])
        d = np.array([r["min_degree"] for r in rows])
        hardest = analysis.hardest.get(response)
        extra = "" if hardest is None else (f", hardest tip-free {hardest:.2f} m/s²"
                                            if np.isfinite(hardest) else ", tips at any")
        ax.plot(t, d, color=colours.get(response, "k"), marker="o", ms=3, lw=1.2,
                label=f"{response} (min {d.min():.3f}{extra})")
    ax.axhline(0.0, color="k", lw=1.2, label="tips (ZMP on the stable region's edge)")
    ax.set_xlabel("trigger time [s]")
    ax.set_ylabel("min stability degree after the trigger")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="best")
    s = analysis.stop
    fig.suptitle(f"Emergency stop at any moment ({name}): {s.decel:g} m/s², {s.jerk:g} m/s³, "
                 f"latency {s.latency * 1e3:g} ms")
    return fig


FIGURES = {
    "vehicle_motion.png": vehicle_motion,
    "world_path.png": world_path,
    "zmp_path.png": zmp_path,
    "zmp_time.png": zmp_time,
    "endpoint.png": endpoint,
}


def save_figures(plan: Plan, directory: str | Path, dpi: int = 120, processes: int = 1
                 ) -> list[Path]:
    """Write the four figures of :doc:`/guide/paper` into ``directory``; returns their paths.

    Parameters
    ----------
    plan : Plan
    directory : str or Path
    dpi : int
    processes : int
        1 draws them here; 2 also in a forked copy of this process, half each (about half
        the time on two cores: drawing is most of a short plan's command). The fork is made
        only where it is safe: a POSIX system and no other thread running.

    Raises
    ------
    OutputError
        When the forked process could not draw its figures.
    """
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    figures = dict(FIGURES)
    if plan.task is not None:
        figures["task.png"] = task
    if plan.drive is not None:
        figures["speed.png"] = speed
    if plan.carry is not None:
        figures["carry.png"] = carry
    if plan.measures is not None:
        figures["limits.png"] = limits
    if plan.clearance is not None and len(plan.clearance.names):
        figures["clearance.png"] = clearance
    names = list(figures)

    def draw(which: list[str]) -> None:
        for name in which:
            figures[name](plan).savefig(directory / name, dpi=dpi)

    if processes < 2 or len(names) < 2 or not hasattr(os, "fork") \
            or threading.active_count() > 1:
        draw(names)
        return [directory / name for name in names]
    theirs = names[1::2]
    pid = os.fork()
    if pid == 0:  # the copy: draws its half, says nothing but a traceback, leaves at once
        status = 0
        try:
            draw(theirs)
        except BaseException:  # noqa: BLE001 - reported by the exit status to the parent
            traceback.print_exc()
            status = 1
        finally:
            os._exit(status)
    try:
        draw(names[0::2])
        _, status = os.waitpid(pid, 0)
    except BaseException:  # this half failed or was interrupted: the copy stops and is reaped
        os.kill(pid, signal.SIGKILL)
        os.waitpid(pid, 0)
        raise
    if status != 0:
        raise OutputError(f"{directory}: the figures {', '.join(theirs)} could not be drawn "
                          "(the traceback above)")
    return [directory / name for name in names]


def verification(ver) -> Figure:
    """Predicted ZMP against the CoP measured in MuJoCo, both motions, and the wheel loads.

    Parameters
    ----------
    ver : ballast.sim.Verification
    """
    fig = Figure(figsize=(8.0, 7.0), layout="constrained")
    axs = fig.subplots(3, 1, sharex=True, height_ratios=[2, 1.2, 1.6])
    reg = ver.regions
    t = ver.t
    for k, ax in enumerate(axs[:2]):
        slo, shi = _region_band(ax, reg, k)
        ax.plot(t, ver.zmp_free[:, k], color=_C_FREE, lw=1.2, ls="--",
                label="frozen arm: predicted ZMP")
        ax.plot(t, ver.frozen.cop[:, k], color=_C_FREE, lw=1.8, alpha=0.6,
                label="frozen arm: MuJoCo CoP")
        ax.plot(t, ver.zmp[:, k], color=_C_ZMP, lw=1.2, ls="--",
                label="compensated: predicted ZMP")
        ax.plot(t, ver.compensated.cop[:, k], color=_C_ZMP, lw=1.8, alpha=0.6,
                label="compensated: MuJoCo CoP")
        ax.set_ylabel(f"{'x̄ȳ'[2 * k:2 * k + 2]} [m]")
        ax.set_ylim(slo - 0.3 * (shi - slo), shi + 0.3 * (shi - slo))
        ax.grid(alpha=0.3)
    if ver.push is not None:
        for ax in axs:
            ax.axvspan(ver.push.t_start, ver.push.t_start + ver.push.duration, color="#ffbb78",
                       alpha=0.4, label="push" if ax is axs[0] else None)
    n_wheels = ver.frozen.wheel_load.shape[1]
    colours = [f"C{i}" for i in range(n_wheels)]  # symmetric wheels overlap
    for i in range(n_wheels):
        axs[2].plot(t, ver.frozen.wheel_load[:, i], color=colours[i], lw=1.0, ls="--")
        x, y = ver.support[i]
        axs[2].plot(t, ver.compensated.wheel_load[:, i], color=colours[i], lw=1.6,
                    label=f"wheel ({x:+.2f}, {y:+.2f}) m")
    axs[2].plot([], [], color="k", ls="--", lw=1.0, label="frozen arm")
    axs[2].plot([], [], color="k", lw=1.6, label="compensated")
    axs[2].axhline(0.0, color="k", lw=0.8)
    axs[2].set_ylabel("wheel normal load [N]")
    axs[2].set_xlabel("time [s]")
    axs[2].grid(alpha=0.3)
    axs[2].legend(fontsize=7, ncols=3, loc="upper left")
    handles, labels = axs[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncols=3, fontsize=8)
    s = ver.summary()
    fig.suptitle(f"MuJoCo replay ({ver.scenario_name}): compensated CoP rms "
                 f"{s['compensated']['cop_rms'] * 1e3:.2f} mm, lift-off frozen "
                 f"{'yes' if s['frozen']['lift_off'] else 'no'} / compensated "
                 f"{'yes' if s['compensated']['lift_off'] else 'no'}", fontsize=10)
    return fig
