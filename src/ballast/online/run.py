"""``ballast online``: a scenario's drive through the stabiliser, and its comparisons (:doc:`/guide/online`).

One run makes, on the same executed drive:

- the controller's executed motion (the online stabiliser, or preview control in its place),
  cycle by cycle, revealing the drive ``H`` ahead as announced;
- the frozen arm (the arm doing nothing);
- the other controller, with the same horizon and rate;
- the offline plan (the oracle, which knows the whole drive).

Each is measured the same way on its own ZMP by the full model: the minimum stability
degree, the largest excursion outside the valid region [m], and whether the ZMP left the
support polygon (``tipped``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from functools import partial

import numpy as np

from ..exceptions import LeavesGroundError, NumericalError, ScenarioError
from ..motion.announced import Announcements
from ..motion.trajectory import read_announced
from ..output.progress import stage
from ..planner.core import keep_better, plan_motion, unbalanced_plan
from ..planner.problem import Drive, Setting, Start, build_drive, build_setting
from ..planner.result import Plan
from ..scenario import Scenario
from .loop import OnlineRun, Plant, run_loop
from .stabiliser import CONTROLLERS

__all__ = ["OnlineResult", "announcements_of", "cycle_seconds", "executed_plan", "measures",
           "online_parameters", "run_online"]


def measures(plan: Plan) -> dict:
    """``min_degree``, ``max_outside_valid`` [m] and ``tipped`` of a plan's ZMP (all samples)."""
    outside = np.maximum(-plan.regions.valid.signed_distance(plan.zmp), 0.0)
    degree = float(plan.degree.min())
    return {"min_degree": degree, "max_outside_valid": float(outside.max()),
            "tipped": bool(degree < 0.0)}


def cycle_seconds(seconds: np.ndarray) -> dict:
    """The cycles' wall times [s]: median, 99th percentile and largest."""
    return {"p50": float(np.percentile(seconds, 50)), "p99": float(np.percentile(seconds, 99)),
            "max": float(seconds.max())}


def online_parameters(scenario: Scenario, horizon: float | None, rate: float | None
                      ) -> tuple[float, float]:
    """The horizon [s] and rate [Hz]: the flags over ``[online]`` over its defaults, checked
    against the plan's ``dt``.

    Raises
    ------
    ScenarioError
        One line naming the flag (and key) and what is allowed.
    """
    spec = scenario.online
    dt = float(scenario.solver.dt)
    h = (spec.horizon if spec is not None else 1.6) if horizon is None else float(horizon)
    r = (spec.rate if spec is not None else 100.0) if rate is None else float(rate)
    if not np.isfinite(h) or h < 2 * dt - 1e-12:
        raise ScenarioError(f"{scenario.name}: --horizon (online.horizon): must be at least "
                            f"2 samples, >= {2 * dt:g} s (dt = {dt:g} s), got {h:g}")
    if not np.isfinite(r) or r <= 0.0 or r > 1.0 / dt * (1 + 1e-9):
        raise ScenarioError(f"{scenario.name}: --rate (online.rate): must be > 0 and at most "
                            f"1/dt = {1.0 / dt:g} Hz, got {r:g}")
    return h, r


def announcements_of(scenario: Scenario, drive: Drive) -> Announcements:
    """The scenario's announcements (``[online] announced``, ``reveal``) of its drive."""
    spec = scenario.online
    if spec is None or spec.announced is None:
        return Announcements.of(drive.motion)
    try:
        samples = read_announced(spec.announced)
    except ValueError as exc:
        raise ScenarioError(f"{scenario.name}: online.announced: {exc}") from None
    return Announcements.of(drive.motion, samples, spec.reveal, name=scenario.name)


@dataclass(frozen=True)
class OnlineResult:
    """One ``ballast online`` run.

    Attributes
    ----------
    controller : str
    horizon, rate : float
        [s], [Hz]
    plan : Plan
        The executed motion (its ZMP by the full model, from its joints).
    run : OnlineRun
        Per-cycle wall times and predictions.
    compare : dict
        ``frozen``, the other controller and ``offline``: each a :class:`Plan`, or for the
        other controller a str saying why its motion has no ZMP (its arm thrown about so
        hard that the ground would have to pull: preview control at short horizons).
    other_run : OnlineRun or None
        The other controller's loop.
    announcements : Announcements
        What was announced when (``reveal`` in the summary when it differs).
    plant : Plant or None
        The controller's plant where ``plant_for`` made one (MuJoCo's, to verify).
    """

    controller: str
    horizon: float
    rate: float
    plan: Plan
    run: OnlineRun
    compare: dict = field(default_factory=dict)
    other_run: OnlineRun | None = None
    announcements: Announcements | None = None
    plant: Plant | None = None

    def summary(self) -> dict:
        """``online.json`` (:doc:`/guide/online`)."""
        out = {"scenario": self.plan.scenario.name, "controller": self.controller,
               "horizon": self.horizon, "rate": self.rate, "cycles": int(len(self.run.seconds)),
               "cycle_seconds": cycle_seconds(self.run.seconds)} | measures(self.plan)
        a = self.announcements
        if a is not None and a.announced is not None:
            out["reveal"] = a.reveal
        compare = {}
        for name, p in self.compare.items():
            compare[name] = measures(p) if isinstance(p, Plan) else \
                {"min_degree": None, "max_outside_valid": None, "tipped": True, "failed": p}
            if name in CONTROLLERS and self.other_run is not None:
                compare[name]["cycle_seconds"] = cycle_seconds(self.other_run.seconds)
        out["compare"] = compare
        return out


def executed_plan(setting: Setting, drive: Drive, q: np.ndarray) -> Plan:
    """The executed motion ``q`` (N, n) as a plan: its ZMP by the full model, the frozen arm's
    and its correction beside it, the physical limits checked."""
    return plan_motion(setting, drive, start=Start(q), balance=False)


def run_online(scenario: Scenario, *, horizon: float | None = None, rate: float | None = None,
               controller: str = "online",
               plant_for: Callable[[Setting, Drive], Plant] | None = None,
               compare: bool = True, progress=None) -> OnlineResult:
    """Run a scenario's drive through the online stabiliser (or preview control), and the
    comparisons (see the module's text).

    Parameters
    ----------
    scenario : Scenario
        Levels 1 and 2 (a given drive).
    horizon, rate : float, optional
        [s], [Hz]; default ``[online]``'s (1.6 s, 100 Hz).
    controller : str
        ``"online"`` or ``"preview"``.
    plant_for : callable, optional
        ``plant_for(setting, drive)`` makes the controller's plant (MuJoCo's:
        ``partial(MujocoPlant, scenario)``); default the ideal plant (the joints executed as
        commanded). The comparisons run on the ideal plant.
    compare : bool
        Also make the frozen arm, the other controller and the offline plan.
    progress : callable, optional
        ``progress(cycles run, cycles)`` over the controller's run and the other's
        (:mod:`ballast.output.progress`).

    Raises
    ------
    ScenarioError
        A level-3 scenario, a bad horizon or rate, an announced drive that disagrees.
    """
    if controller not in CONTROLLERS:
        raise ScenarioError(f"{scenario.name}: --controller: must be one of "
                            f"{', '.join(CONTROLLERS)}, got {controller!r}")
    if scenario.level == 3:
        raise ScenarioError(f"{scenario.name}: task.frame: a world task derives its own drive "
                            "(level 3); ballast online runs a given drive (levels 1 and 2)")
    h, r = online_parameters(scenario, horizon, rate)
    setting = build_setting(scenario)
    drive = build_drive(scenario, setting)
    announcements = announcements_of(scenario, drive)
    loop = partial(run_loop, setting, drive, announcements, horizon=h, rate=r)
    plant = None if plant_for is None else plant_for(setting, drive)
    runs = 2 if compare else 1
    run = loop(controller=controller, plant=plant, progress=stage(progress, 0, runs))
    try:
        executed = executed_plan(setting, drive, run.q)
    except NumericalError as exc:
        raise LeavesGroundError(f"{scenario.name}: the {controller} controller's executed "
                                f"motion at H = {h:g} s, {r:g} Hz has no ZMP ({exc}): its arm "
                                "was thrown about; a longer horizon keeps it balanced") from None
    others: dict = {}
    other_run = None
    if compare:
        other = CONTROLLERS[1 - CONTROLLERS.index(controller)]
        others["frozen"] = unbalanced_plan(setting, drive)
        other_run = loop(controller=other, progress=stage(progress, 1, runs))
        try:
            others[other] = executed_plan(setting, drive, other_run.q)
        except NumericalError as exc:  # its arm thrown about: the ground cannot hold it
            others[other] = f"its motion has no ZMP: {exc}"

        others["offline"] = keep_better(plan_motion(setting, drive),
                                        partial(unbalanced_plan, setting, drive))
    return OnlineResult(controller=controller, horizon=h, rate=r, plan=executed, run=run,
                        compare=others, other_run=other_run, announcements=announcements,
                        plant=plant)

