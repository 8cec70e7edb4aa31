"""Level 3 (:doc:`/guide/fastest`): the fastest drive the arm can stabilise, and its frozen-arm baselines.

With ``[motion] fastest = true`` the speed profile along the path is no longer the
limits' own but the fastest jerk-limited one whose compensated plan is feasible. The
profile family is the planner's own rest-to-rest, jerk-limited profile
(:func:`ballast.motion.s_curve`, :func:`ballast.motion.path_profile`), parameterised by
its acceleration, braking and, on a path, lateral-acceleration limits, each at most the
scenario's. Each limit shapes its own stretch of the drive (speeding up, braking,
corners), so the search tightens them one at a time, locally: a bisection per limit with
the planner as the oracle, the others held at their current best, repeated until no limit
moves (the outer iterations). It stops when each limit is known to 0.5 %, so a drive
whose binding stretch is 2 % shorter (its accelerations 4 % higher) is infeasible.

What earlier plans show makes the later ones fewer and cheaper:

- a drive whose frozen-arm ZMP reaches the prohibitive boundary is infeasible whatever
  the arm does (the plan's ``prohibitive`` span): the oracle says so from the frozen ZMP
  alone, about a tenth of a plan;
- that ZMP's distance inside the prohibitive boundary, over the stretch a limit shapes
  (speeding up, braking, cornering), is continuous in that limit, so when the bracket's
  ends straddle its zero a step aims there (false position) rather than at the middle;
  where the arm gives out first, the steps are bisections again;
- each plan's loop starts from the nearest feasible drive's solution (its joints and its
  loop's reference less its target, matched by the motion's phases: :func:`warm_start`),
  which near the limit takes 3 iterations where a cold start takes 12–15; where the search
  closes in (a start within 10 % in every limit), a warm plan that fails is planned again
  cold, so that no verdict there is worse than a cold start's;
- the frozen-arm search does the same with its own margin, the ZMP's least distance inside
  the valid region (linear in the braking, so two or three steps close its bracket).

Baselines, in the same run:

- ``duration_limits``: the limits' own profile;
- ``duration_frozen``: the same search with the arm frozen and its ZMP kept in the valid
  region;
- ``duration_frozen_toppra``: toppra's time-optimal parameterisation of the same path with
  the arm frozen, the ZMP constraint written in TOPP-RA's canonical form
  ``v = a(s) s̈ + b(s) ṡ² + c(s)``, ``F v ≤ g`` (the ZMP of a frozen robot is affine in
  ``(s̈, ṡ²)``), with the speed, acceleration, braking and lateral limits, jerk unlimited:
  a lower bound for any frozen-arm drive.

The time-optimal jerk-limited state-to-state problem that ruckig solves is the one the
planner's own profile already solves in closed form for rest-to-rest drives with speed
caps, so the profile family is that one.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace
from functools import partial

import numpy as np

from ..constants import G
from ..exceptions import MissingExtraError
from ..model import RobotModel, build_model
from ..motion.build import build_motion
from ..motion.path import PlanarPath, waypoint_path
from ..planner.core import keep_better, plan, plan_motion, unbalanced_plan
from ..planner.problem import Setting, Start, build_drive, build_setting, frozen_baseline
from ..planner.result import Plan
from ..scenario import PathMotion, Scenario
from ..stability.build import build_regions

__all__ = ["FastestDrive", "drive_profiles", "frozen_toppra", "plan_fastest"]

_PRECISION = 0.005  # relative bisection width on each limit
_OUTER = 4  # rounds over the limits at most
_TOPPRA_GRID = 400  # path gridpoints of the toppra baseline
_RETRY_WITHIN = 0.1  # a warm plan that fails is planned again cold if its start was this near


@dataclass(frozen=True)
class FastestDrive:
    """How the fastest drive was found, and its baselines (:doc:`/guide/fastest`).

    Attributes
    ----------
    duration, duration_limits, duration_frozen, duration_frozen_toppra : float
        The motion's time, rest excluded [s].
    limits, limits_frozen : dict
        The acceleration, braking and lateral limits [m/s²] of the fastest profile, with
        the arm compensating and frozen.
    outer_iterations, plans : int
        Rounds over the limits, and compensated plans made (limits the frozen ZMP alone
        rejects make none; a cold retry makes a second).
    profiles : dict
        ``name -> (s, v)``: arc length [m] and speed [m/s] of each drive, for the figure.
    binding : list of (float, float)
        Arc-length spans [m] where stability, not the drive, binds (the fastest drive is
        slower than the limits' own).
    seconds : float
        Wall time of the search [s].
    """

    duration: float
    duration_limits: float
    duration_frozen: float
    duration_frozen_toppra: float
    limits: dict
    limits_frozen: dict
    outer_iterations: int
    plans: int
    profiles: dict
    binding: list
    seconds: float

    def summary(self) -> dict:
        return {"duration": self.duration, "duration_limits": self.duration_limits,
                "duration_frozen": self.duration_frozen,
                "duration_frozen_toppra": self.duration_frozen_toppra,
                "fastest": {"limits": self.limits, "limits_frozen": self.limits_frozen,
                            "outer_iterations": self.outer_iterations, "plans": self.plans,
                            "binding": [list(b) for b in self.binding],
                            "seconds": self.seconds}}


def _own_limits(scenario: Scenario) -> dict:
    m = scenario.motion
    out = {"accel": m.max_accel, "decel": m.decel}
    if isinstance(m, PathMotion):
        out["lateral"] = m.lateral_limit
    return out


def _with_limits(scenario: Scenario, limits: dict) -> Scenario:
    """The scenario driven with these limits, as an ordinary (level 1 or 2) plan."""
    update = {"max_accel": limits["accel"], "max_decel": limits["decel"], "fastest": False}
    if "lateral" in limits:
        update["max_lateral_accel"] = limits["lateral"]
    return scenario.model_copy(update={"motion": scenario.motion.model_copy(update=update)})


def _drive(scenario: Scenario) -> tuple[float, np.ndarray, np.ndarray]:
    """The motion's time, rest excluded [s], and its speed [m/s] against arc length [m]."""
    motion = build_motion(scenario)
    s = np.concatenate([[0.0], np.cumsum(motion.speed[1:] * motion.dt)])
    return float(motion.motion_end - motion.motion_start), s, motion.speed


def _key(limits: dict) -> tuple:
    """The search's key of a set of limits: ``((name, value), ...)`` sorted by name."""
    return tuple(sorted(limits.items()))


class _Search:
    """Coordinate-wise bisection of the drive's limits against a feasibility oracle.

    ``oracle(scenario, near) -> (feasible, result, margin, plans)``: ``near`` is the result
    of the feasible limits tried nearest and how far they are (a warm start), or None;
    ``plans`` the plans the oracle made (summed in ``plans``). The result of every feasible
    limits tried is kept (``found``), so that the answer need not be computed again, and
    every verdict (``tried``), so that no limits are planned twice (the first round asks
    again for the scenario's own limits when all but one are already at them).

    ``margin`` is None, or ``{limit: value}``: for each limit a measure continuous in the
    limits, negative where they are certainly infeasible, ≥ 0 where they are feasible, taken
    over the stretch of the drive that the limit shapes (:func:`_stretch_margins`). With it
    a step aims at the straight line's zero through the bracket's ends (false position)
    instead of its middle, every other step at least halving the bracket.
    """

    def __init__(self, scenario: Scenario, oracle, tried=None):
        self.scenario = scenario
        self.oracle = oracle
        self.on_tried = tried  # called after each oracle call (a progress bar's count)
        self.plans = 0
        self.found: dict[tuple, object] = {}
        self.tried: dict[tuple, bool] = {}
        self.margins: dict[tuple, dict] = {}

    def ok(self, limits: dict) -> bool:
        key = _key(limits)
        if key in self.tried:
            return self.tried[key]
        feasible, result, margin, planned = self.oracle(_with_limits(self.scenario, limits),
                                                        self._nearest(key))
        self.plans += planned
        if self.on_tried is not None:
            self.on_tried()
        if feasible:
            self.found[key] = result
        self.tried[key] = feasible
        if margin is not None:
            self.margins[key] = margin
        return feasible

    def _step(self, limits: dict, name: str, lo: float, hi: float, bisect: bool) -> float:
        """The next value of limit ``name`` to try in the bracket [lo (feasible), hi (not)]."""
        m_lo = self.margins.get(_key({**limits, name: lo}), {}).get(name)
        m_hi = self.margins.get(_key({**limits, name: hi}), {}).get(name)
        if bisect or m_lo is None or m_hi is None or not m_lo >= 0.0 > m_hi:
            return 0.5 * (lo + hi)
        root = lo + (hi - lo) * m_lo / (m_lo - m_hi)
        width = _PRECISION * lo
        if root - lo < 0.75 * width:  # just above lo: close the bracket from above
            return min(lo + width, 0.5 * (lo + hi))
        if hi - root < 0.75 * width:  # just below hi: close it from below
            return max(hi - width, 0.5 * (lo + hi))
        return root - 0.5 * width  # just below the zero: then the step above closes it

    def _nearest(self, key: tuple):
        """``(result, gap)``: the result of the feasible limits tried nearest ``key``, and the
        largest relative difference of a limit between them; None if none was feasible."""
        if not self.found:
            return None
        here = np.log([v for _, v in key])
        gap, result = min(((float(np.abs(np.log([v for _, v in k]) - here).max()), r)
                           for k, r in self.found.items()), key=lambda gr: gr[0])
        return result, math.expm1(gap)

    def run(self) -> tuple[dict, int]:
        own = _own_limits(self.scenario)
        if self.ok(own):
            return own, 0
        first = next(iter(own))
        scale = 1.0
        while True:  # a feasible start: every limit scaled down together
            scale *= 0.5
            best = {k: v * scale for k, v in own.items()}
            # the first limit at its own value first: if feasible, so is ``best`` (an easier
            # drive), and the first round need not try it
            if len(own) > 1 and self.ok({**best, first: own[first]}):
                best[first] = own[first]
                break
            if self.ok(best) or scale < 1e-3:
                break
        # What earlier plans showed: ``best`` is feasible, and a limit infeasible with the
        # others at or below their values in ``best`` stays infeasible as they rise (a
        # harder drive), so each limit's smallest infeasible value is kept across rounds.
        upper = dict(own)
        known_bad = dict.fromkeys(own, False)
        rounds = 0
        while rounds < _OUTER:
            rounds += 1
            moved = False
            for name in own:
                lo, hi = best[name], upper[name]
                if hi - lo <= _PRECISION * lo:
                    continue
                if not known_bad[name]:
                    if self.ok({**best, name: hi}):
                        best[name] = hi
                        moved = True
                        continue
                    known_bad[name] = True
                was = None
                while hi - lo > _PRECISION * lo:  # lo feasible, hi not
                    # false position at most every other step unless it halved the bracket
                    halved = was is None or hi - lo <= 0.5 * was
                    was = hi - lo
                    mid = self._step(best, name, lo, hi, bisect=not halved)
                    if self.ok({**best, name: mid}):
                        lo = mid
                    else:
                        hi = mid
                moved |= lo > best[name] * (1 + _PRECISION)
                best[name], upper[name] = lo, hi
            if not moved:
                break
        return best, rounds


def _stretch_margins(distance: np.ndarray, motion) -> dict[str, float]:
    """The least of ``distance`` (N,) over the stretch each limit shapes: speeding up
    (``accel``), braking (``decel``), cornering (``lateral``); +inf where a stretch is empty.
    The frozen arm's ZMP follows the drive's acceleration sample by sample, so a limit's
    stretch is where it binds."""
    def least(mask: np.ndarray) -> float:
        return float(distance[mask].min()) if mask.any() else math.inf

    return {"accel": least(motion.path_accel > 0.0), "decel": least(motion.path_accel < 0.0),
            "lateral": least(np.abs(motion.lateral_accel) > 0.0)}


def _frozen_feasible(setting: Setting, scenario: Scenario, near=None
                     ) -> tuple[bool, None, dict, int]:
    """The frozen arm's ZMP stays in the valid region along the whole drive (no tolerance:
    the same constraint as toppra's, so that its optimum bounds this search's), and per
    limit its least distance inside that region [m] (negative outside): the margins."""
    drive = build_drive(scenario, setting)
    zmp = frozen_baseline(setting, drive).zmp
    distance = setting.regions.valid.inside_distance(zmp)
    return bool(distance.min() >= 0.0), None, _stretch_margins(distance, drive.motion), 0


def _arm_feasible(setting: Setting, scenario: Scenario, near: tuple[Plan, float] | None = None
                  ) -> tuple[bool, Plan | None, dict, int]:
    """The compensated plan of the drive, and whether it is feasible.

    A drive whose frozen-arm ZMP reaches the prohibitive boundary is infeasible whatever the
    arm does (the plan's ``prohibitive`` span, from the same un-corrected ZMP and the same
    test): that is known from the frozen ZMP alone, at about a tenth of a plan's cost, and
    no plan is made. Otherwise the plan's loop starts from ``near``'s solution, a feasible
    neighbouring drive's (:func:`warm_start`; ``near`` is ``(plan, gap)``, the gap the
    largest relative difference of a limit). If that plan fails though its start was within
    ``_RETRY_WITHIN``, where the answer is being closed in on, it is planned again cold: the
    warm start can miss what a cold one meets. Each plan is never worse than doing nothing
    (:func:`~ballast.planner.core.keep_better`).
    """
    started = time.perf_counter()
    setting = replace(setting, scenario=scenario)  # the same robot; this drive's description
    drive = build_drive(scenario, setting)
    baseline = frozen_baseline(setting, drive)  # levels 1 and 2: the frozen arm
    distance = setting.regions.prohibitive.inside_distance(baseline.zmp)
    margins = _stretch_margins(distance, drive.motion)  # the prohibitive test's: > 0 to pass
    if distance.min() <= 0.0:
        return False, None, {k: v if v > 0.0 else min(v, -1e-12) for k, v in margins.items()}, 0
    nothing = partial(unbalanced_plan, setting, drive, baseline)
    start = None if near is None else warm_start(near[0], drive.motion)
    p = keep_better(plan_motion(setting, drive, baseline=baseline, start=start), nothing)
    planned = 1
    if start is not None and not p.feasible and near[1] <= _RETRY_WITHIN:
        planned += 1
        p = keep_better(plan_motion(setting, drive, baseline=baseline), nothing)
    return p.feasible, replace(p, seconds=time.perf_counter() - started), margins, planned


def warm_start(near: Plan, motion) -> Start | None:
    """A neighbouring drive's solution on ``motion``'s samples: its joints (N, n) [rad] and
    its loop's reference less its target (N, 2) [m], as the loop's :class:`Start`.

    The two drives share the path and the rest before and after; their motions differ in
    length. A sample is matched to ``near``'s at the same time in the rest before, at the
    same fraction of the motion, and at the same time after the motion's end.
    """
    if near.zmp_reference is None:
        return None
    start, end = motion.motion_start, motion.motion_end
    near_end = start + near.motion_time
    t = motion.t
    fraction = (t - start) / (end - start)
    tau = np.where(t <= start, t, np.where(t <= end, start + fraction * near.motion_time,
                                           near_end + (t - end)))
    tau = np.clip(tau, near.t[0], near.t[-1])
    # linear interpolation of every column at once: the bracketing samples and weights
    i = np.clip(np.searchsorted(near.t, tau, side="right") - 1, 0, len(near.t) - 2)
    w = ((tau - near.t[i]) / (near.t[i + 1] - near.t[i]))[:, None]

    def at(values: np.ndarray) -> np.ndarray:
        return values[i] * (1.0 - w) + values[i + 1] * w

    return Start(at(near.q), at(near.zmp_reference - near.zmp_target))


def plan_fastest(scenario: Scenario, progress=None) -> Plan:
    """Level 3: plan the fastest drive the compensated arm can stabilise (:doc:`/guide/fastest`).

    Parameters
    ----------
    scenario : Scenario
    progress : callable, optional
        ``progress(drives tried, None)`` over both searches, the ballast arm's and the frozen
        arm's (their count is not known ahead; :mod:`ballast.output.progress`).

    Returns
    -------
    Plan
        The plan of the fastest feasible profile, with ``plan.drive`` (a :class:`FastestDrive`)
        recording the search and the baselines. If not even a slow drive is feasible, the
        plan of the slowest one tried, with its spans.
    """
    started = time.perf_counter()
    setting = build_setting(scenario)  # the robot once; each drive is built anew
    tried = [0]

    def one_more() -> None:
        tried[0] += 1
        if progress is not None:
            progress(tried[0], None)

    search = _Search(scenario, partial(_arm_feasible, setting), one_more)
    limits, rounds = search.run()
    best = _with_limits(scenario, limits)
    cached = search.found.get(_key(limits))  # the search planned it already
    result = cached if cached is not None else plan(best)
    frozen_limits, _ = _Search(scenario, partial(_frozen_feasible, setting), one_more).run()
    profiles = drive_profiles(scenario, limits, frozen_limits)
    t_own, s_own, v_own = profiles["limits"]
    t_fast, s_fast, v_fast = profiles["fastest (ballast arm)"]
    drive = FastestDrive(
        duration=t_fast, duration_limits=t_own,
        duration_frozen=profiles["frozen arm"][0],
        duration_frozen_toppra=profiles["frozen arm, toppra (jerk unlimited)"][0],
        limits={k: float(v) for k, v in limits.items()},
        limits_frozen={k: float(v) for k, v in frozen_limits.items()},
        outer_iterations=rounds, plans=search.plans + (cached is None),
        profiles={name: (s_arc, v) for name, (_, s_arc, v) in profiles.items()},
        binding=_binding_spans(s_own, v_own, s_fast, v_fast),
        seconds=time.perf_counter() - started)
    return replace(result, drive=drive)


def drive_profiles(scenario: Scenario, limits: dict, limits_frozen: dict, toppra: bool = True
                   ) -> dict[str, tuple[float, np.ndarray, np.ndarray]]:
    """The drives :doc:`/guide/fastest` compares: ``{name: (duration [s], arc length (K,) [m], speed
    (K,) [m/s])}`` for the limits' own profile, the fastest with the ballast arm
    (``limits``), the fastest with the arm frozen (``limits_frozen``) and toppra's frozen-arm
    optimum (jerk unlimited).

    Parameters
    ----------
    scenario : Scenario
        With ``[motion] fastest = true``.
    limits, limits_frozen : dict
        ``{"accel": …, "decel": …[, "lateral": …]}`` [m/s²], as ``summary.json``'s
        ``fastest.limits`` and ``fastest.limits_frozen``.
    toppra : bool
        Include toppra's optimum (extra ``fastest``).
    """
    out = {"limits": _drive(_with_limits(scenario, _own_limits(scenario))),
           "fastest (ballast arm)": _drive(_with_limits(scenario, limits)),
           "frozen arm": _drive(_with_limits(scenario, limits_frozen))}
    if toppra:
        t_toppra, _, s_toppra, v_toppra, _ = frozen_toppra(scenario)
        out["frozen arm, toppra (jerk unlimited)"] = (t_toppra, s_toppra, v_toppra)
    return out


def _binding_spans(s_own, v_own, s_fast, v_fast) -> list[tuple[float, float]]:
    """Arc-length spans where the fastest drive is slower than the limits' own [m]."""
    grid = np.linspace(0.0, min(s_own[-1], s_fast[-1]), 500)
    slower = np.interp(grid, s_fast, v_fast) < np.interp(grid, s_own, v_own) - 1e-3
    m = np.concatenate([[False], slower, [False]])
    edges = np.flatnonzero(np.diff(m.astype(np.int8)))
    return [(float(grid[a]), float(grid[b - 1])) for a, b in zip(edges[::2], edges[1::2],
                                                                 strict=True)]


# -- the toppra baseline ---------------------------------------------------------------------
def require_toppra():
    try:
        import toppra
    except ImportError:  # pragma: no cover - depends on the environment
        raise MissingExtraError("the frozen-arm time-optimal baseline needs toppra: "
                                "pip install 'ballast[fastest]'") from None
    return toppra


def _geometry(scenario: Scenario) -> tuple[PlanarPath | None, float]:
    m = scenario.motion
    if isinstance(m, PathMotion):
        path = waypoint_path(m.waypoints, m.corner_radius)
        return path, path.length
    return None, math.dist(m.start, m.goal)


def zmp_coefficients(model: RobotModel, scenario: Scenario, s: np.ndarray):
    """The frozen robot's ZMP in O' along the path, affine in ``(s̈, ṡ²)``.

    With the vehicle's tangent ``T(s)``, normal ``N``, path curvature ``κ``, heading
    ``ψ(s)`` (the tangent's, or a holonomic base's fixed or profiled yaw), each particle
    ``r̄`` of the frozen robot accelerates in O' by
    ``R(ψ)ᵀ (T s̈ + κ N ṡ²) + α ẑ × r̄ − ω² r̄_xy`` with ``ω² = ψ'² ṡ²`` and
    ``α = ψ' s̈ + ψ'' ṡ²``; the bodies' spin adds ``L̇ = I ẑ α + ω² ẑ × I ẑ``.

    Returns
    -------
    a, b, c : (G, 2) arrays
        ``zmp = a s̈ + b ṡ² + c`` [m per m/s², m per m²/s², m].
    """
    path, length = _geometry(scenario)
    m = scenario.motion
    if path is None:
        theta = math.atan2(m.goal[1] - m.start[1], m.goal[0] - m.start[0])
        tangent_dir = np.full(len(s), theta)
        kappa = np.zeros(len(s))
    else:
        _, tangent_dir, kappa = path.evaluate(s)
    if m.yaw is None:  # facing along the path
        psi, dpsi, ddpsi = tangent_dir, kappa, np.gradient(kappa, s)
    else:
        y0 = math.radians(m.yaw)
        y1 = y0 if m.yaw_end is None else math.radians(m.yaw_end)
        psi = y0 + (y1 - y0) * s / length
        dpsi, ddpsi = np.full(len(s), (y1 - y0) / length), np.zeros(len(s))
    rel = tangent_dir - psi  # the tangent in O'
    t_bar = np.column_stack([np.cos(rel), np.sin(rel)])
    n_bar = np.column_stack([-np.sin(rel), np.cos(rel)])
    frozen = model.frozen()
    p = frozen.particles[0]  # (B, 3) in O'
    mass, total = model.masses, model.total_mass
    mz = mass @ p[:, 2]
    moment = (mass * p[:, 2]) @ p[:, :2]  # Σ m z r̄_xy (2,)
    inertia = np.zeros((3, 3))
    inertia += model.body_inertia[0]
    for k in range(1, len(mass)):
        r = frozen.rotations[0, model.body_joint[k]]
        inertia += r @ model.body_inertia[k] @ r.T
    iz = inertia[:, 2]  # I ẑ
    z_cross_iz = np.array([-iz[1], iz[0], 0.0])  # ẑ × I ẑ
    static = (mass @ p[:, :2]) / total
    c = np.broadcast_to(static, (len(s), 2)).copy()

    def zmp_of(acc_bar: np.ndarray, alpha: np.ndarray, omega2: np.ndarray) -> np.ndarray:
        """ZMP change for a vehicle acceleration (G, 2), yaw acceleration and rate² (G,)."""
        # Σ m z a_i,x = mz a_x − α Σ m z y − ω² Σ m z x ; likewise in y
        ax = mz * acc_bar[:, 0] - alpha * moment[1] - omega2 * moment[0]
        ay = mz * acc_bar[:, 1] + alpha * moment[0] - omega2 * moment[1]
        ldot = np.outer(alpha, iz) + np.outer(omega2, z_cross_iz)
        return np.column_stack([-ax - ldot[:, 1], -ay + ldot[:, 0]]) / (total * G)

    a = zmp_of(t_bar, dpsi, np.zeros(len(s)))
    b = zmp_of(kappa[:, None] * n_bar, ddpsi, dpsi**2)
    return a, b, c


def frozen_toppra(scenario: Scenario) -> tuple[float, np.ndarray, np.ndarray, np.ndarray,
                                                np.ndarray]:
    """toppra's time-optimal drive along the scenario's path with the arm frozen, its ZMP
    in the valid region, and the speed, acceleration, braking and lateral limits.

    Returns
    -------
    duration : float
        [s]
    t, s, v, a : (K,) arrays
        Time [s], arc length [m], speed [m/s] and acceleration [m/s²] of its profile.
    """
    toppra = require_toppra()
    import toppra.constraint as constraint

    model = build_model(scenario)
    regions = build_regions(scenario, model)
    path, length = _geometry(scenario)
    m = scenario.motion
    grid = np.linspace(0.0, length, _TOPPRA_GRID + 1)
    a, b, c = zmp_coefficients(model, scenario, grid)
    kappa = np.zeros_like(grid) if path is None else path.evaluate(grid)[2]
    lateral = m.lateral_limit if isinstance(m, PathMotion) else math.inf
    normals, offsets = regions.valid.normals, regions.valid.offsets

    class _ZmpAndLateral(constraint.LinearConstraint):
        """v = [zmp_x, zmp_y, κ ṡ²]: the ZMP in the valid region, |κ| ṡ² ≤ a_lat."""

        def __init__(self):
            super().__init__()
            self.identical = True

        def compute_constraint_params(self, path_, gridpoints, *args, **kwargs):
            aa = np.column_stack([np.interp(gridpoints, grid, a[:, 0]),
                                  np.interp(gridpoints, grid, a[:, 1]), 0 * gridpoints])
            bb = np.column_stack([np.interp(gridpoints, grid, b[:, 0]),
                                  np.interp(gridpoints, grid, b[:, 1]),
                                  np.abs(np.interp(gridpoints, grid, kappa))])
            cc = np.column_stack([np.interp(gridpoints, grid, c[:, 0]),
                                  np.interp(gridpoints, grid, c[:, 1]), 0 * gridpoints])
            f = np.zeros((len(normals) + 1, 3))
            f[:len(normals), :2] = normals
            f[-1, 2] = 1.0
            g = np.concatenate([offsets, [lateral if math.isfinite(lateral) else 1e9]])
            return aa, bb, cc, f, g, None, None

    geometric = toppra.SplineInterpolator(grid, grid[:, None])  # s itself, unit speed
    limits = [constraint.JointVelocityConstraint(np.array([[-m.max_speed, m.max_speed]])),
              constraint.JointAccelerationConstraint(np.array([[-m.decel, m.max_accel]])),
              _ZmpAndLateral()]
    algo = toppra.algorithm.TOPPRA(limits, geometric, gridpoints=grid,
                                   parametrizer="ParametrizeConstAccel")
    traj = algo.compute_trajectory(0.0, 0.0)
    if traj is None:
        zero = np.zeros_like(grid)
        return math.inf, zero, grid, zero, zero
    t = np.linspace(0.0, traj.duration, 2001)
    return float(traj.duration), t, traj(t)[:, 0], traj(t, 1)[:, 0], traj(t, 2)[:, 0]
