"""What happens when the stop fires at any moment of a drive (:doc:`/guide/estop`): every trigger and
response, the worst trigger of each, and the hardest deceleration no trigger tips at.

Triggers are spread evenly over the moving part of the drive (its interior: at its ends
the vehicle stands) and snapped to samples; they are independent, so they run on threads
(the kernels release the GIL). ``hardest_decel`` bisects the brake's deceleration, per
response, with every trigger as the oracle: tip-free at the answer, to 0.5 %.
"""

from __future__ import annotations

import os
import threading
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, replace

import numpy as np

from ..collision.check import check_clearance
from ..collision.pairs import build_pairs
from ..planner.result import Plan
from ..spans import mask_spans
from .responses import RESPONSES, EStop, Response, _Context, frozen_response, planned_response, react

__all__ = ["EStopAnalysis", "analyse", "hardest_decel", "respond", "response_plan",
           "trigger_times", "write_estop"]

_PRECISION = 0.005  # relative width of the hardest deceleration's bracket
_DECEL_MAX = 40.0  # [m/s²] searched up to this
_DECEL_MIN = 0.05  # [m/s²] and down to this


def trigger_times(plan: Plan, count: int) -> np.ndarray:
    """(count,) array: trigger times [s] spread over the moving part of the drive (its
    interior), each snapped to a sample."""
    start = float(plan.scenario.solver.rest)
    end = start + float(plan.motion_time)
    times = np.linspace(start, end, count + 2)[1:-1]
    return np.round(times / plan.dt) * plan.dt


def respond(context: _Context, name: str, t_trigger: float, stop: EStop) -> Response:
    """One response (``frozen``, ``reactive`` or ``planned``) to the stop at ``t_trigger``."""
    if name == "frozen":
        return frozen_response(context, t_trigger, stop)
    if name == "planned":
        return planned_response(context, t_trigger, stop)
    return react(context.plan, t_trigger, stop.brake, stop.latency, context)


class _Count:
    """The responses computed so far, for a ``progress(done, total)`` callback (None: not
    counted); ``total`` grows as the deceleration search adds its rounds."""

    def __init__(self, progress, total: int):
        self.progress, self.total, self.done = progress, total, 0
        self.lock = threading.Lock()

    def add(self, jobs: int) -> None:
        self.total += jobs

    def one(self) -> None:
        if self.progress is not None:
            with self.lock:
                self.done += 1
                self.progress(self.done, self.total)


def _run(context: _Context, jobs: list[tuple[str, float]], stop: EStop,
         workers: int | None, count: _Count | None = None) -> list[Response]:
    workers = max(1, workers or os.cpu_count() or 1)
    context.reach  # noqa: B018 - computed once before the threads share it

    def one(job: tuple[str, float]) -> Response:
        response = respond(context, job[0], job[1], stop)
        if count is not None:
            count.one()
        return response

    if workers == 1 or len(jobs) < 4:
        return [one(job) for job in jobs]
    with ThreadPoolExecutor(max_workers=workers) as pool:
        return list(pool.map(one, jobs))


@dataclass(frozen=True)
class EStopAnalysis:
    """Every trigger and response of one stop, their worst, and the hardest decelerations.

    Attributes
    ----------
    stop : EStop
    triggers : (T,) array
        [s]
    rows : list of dict
        ``t_trigger, response, min_degree, max_outside_valid, max_outside_stable, tipped,
        joint_limit`` per trigger and response (estop.csv).
    worst : dict
        Response name → its :class:`Response` at its worst trigger.
    hardest : dict
        Response name → the hardest tip-free deceleration [m/s²] (None: not searched; NaN:
        even the gentlest tips).
    """

    stop: EStop
    triggers: np.ndarray
    rows: list
    worst: dict
    hardest: dict

    @property
    def responses(self) -> tuple[str, ...]:
        return tuple(self.worst)

    @property
    def reactive_tips(self) -> bool:
        return any(r["tipped"] for r in self.rows if r["response"] == "reactive")

    def summary(self) -> dict:
        """The estop.json record (:doc:`/guide/estop`)."""
        out = {"decel": self.stop.decel, "jerk": self.stop.jerk, "latency": self.stop.latency,
               "triggers": len(self.triggers), "responses": {}}
        for name, resp in self.worst.items():
            entry = {"worst_trigger": resp.t_trigger, **resp.measures,
                     "tipped_triggers": sum(r["tipped"] for r in self.rows
                                            if r["response"] == name)}
            if self.hardest.get(name) is not None:
                value = self.hardest[name]
                entry["hardest_decel"] = None if not np.isfinite(value) else float(value)
                entry["hardest_decel_at_cap"] = bool(value >= _DECEL_MAX)  # a lower bound
            out["responses"][name] = entry
        return out


def analyse(plan: Plan, stop: EStop, triggers: int | np.ndarray, *,
            responses: tuple[str, ...] = RESPONSES, find_decel: bool = False,
            workers: int | None = None, progress=None) -> EStopAnalysis:
    """Every trigger time against every response (:doc:`/guide/estop`).

    Parameters
    ----------
    plan : Plan
        The drive's plan (its compensated arm is the drive the stop interrupts).
    stop : EStop
    triggers : int or (T,) array
        How many trigger times over the moving part, or the times [s].
    responses : tuple of str
    find_decel : bool
        Also search each response's hardest tip-free deceleration (:func:`hardest_decel`).
    workers : int, optional
        Threads; default the CPUs.
    progress : callable, optional
        ``progress(responses computed, total)``; the total grows with the deceleration
        search's rounds (:mod:`ballast.output.progress`).
    """
    context = _Context(plan)
    times = trigger_times(plan, triggers) if np.isscalar(triggers) else np.asarray(triggers)
    jobs = [(name, float(t)) for name in responses for t in times]
    count = _Count(progress, len(jobs))
    results = _run(context, jobs, stop, workers, count)
    rows, worst = [], {}
    for (name, _), resp in zip(jobs, results, strict=True):
        rows.append({"t_trigger": resp.t_trigger, "response": name, **resp.measures})
        if name not in worst or resp.measures["min_degree"] < worst[name].measures["min_degree"]:
            worst[name] = resp
    hardest = {name: (hardest_decel(plan, stop, times, name, context=context, workers=workers,
                                    count=count)
                      if find_decel else None) for name in responses}
    return EStopAnalysis(stop, times, rows, worst, hardest)


def _tip_free(context: _Context, stop: EStop, times: np.ndarray, name: str,
              workers: int | None, count: _Count | None = None) -> bool:
    if count is not None:
        count.add(len(times))
    return not any(r.measures["tipped"] for r in _run(context, [(name, float(t)) for t in times],
                                                      stop, workers, count))


def hardest_decel(plan: Plan, stop: EStop, times: np.ndarray, response: str, *,
                  context: _Context | None = None, workers: int | None = None,
                  count: _Count | None = None) -> float:
    """The hardest brake deceleration [m/s²] at which no trigger of ``times`` tips the robot
    with ``response`` (the brake's jerk and latency as ``stop``'s): a bracket grown from
    ``stop.decel`` by factors of 1.5 (up to ``_DECEL_MAX``), then bisected to
    ``_PRECISION``. NaN when even ``_DECEL_MIN`` tips."""
    context = _Context(plan) if context is None else context

    def ok(decel: float) -> bool:
        return _tip_free(context, replace(stop, decel=decel), times, response, workers, count)

    lo, hi = None, None
    d = stop.decel
    if ok(d):
        lo = d
        while hi is None:
            d = min(d * 1.5, _DECEL_MAX)
            if not ok(d):
                hi = d
            elif d >= _DECEL_MAX:
                return _DECEL_MAX
            else:
                lo = d
    else:
        hi = d
        while lo is None:
            d = d / 1.5
            if d < _DECEL_MIN:
                return float("nan")
            if ok(d):
                lo = d
            else:
                hi = d
    while hi - lo > _PRECISION * lo:
        mid = 0.5 * (lo + hi)
        if ok(mid):
            lo = mid
        else:
            hi = mid
    return float(lo)


def response_plan(response: Response, plan: Plan, frozen: Response, stop: EStop) -> Plan:
    """A response as a :class:`Plan` (the plan.csv format: the braked drive's pose, joints,
    ZMPs and degrees): ``zmp_free`` is the frozen arm's on the same braked drive (its samples
    without a ZMP, at the trigger, carry the sample before), ``zmp_target`` the potential
    field's correction; spans where the ZMP leaves the valid and the stable region after the
    trigger, and where a checked pair comes within its margin (:doc:`/guide/collisions`)."""
    motion = response.motion
    robot = plan.model
    kin = robot.forward(response.q)

    def filled(z: np.ndarray) -> np.ndarray:
        ok = np.isfinite(z).all(axis=1)
        return z[np.maximum.accumulate(np.where(ok, np.arange(len(z)), 0))]

    zmp, zmp_free = filled(response.zmp), filled(frozen.zmp)
    after = motion.t >= response.t_trigger + response.left_out * motion.dt
    regions = plan.regions
    spans = tuple(
        mask_spans("outside_valid", after & ~regions.valid.contains(zmp), motion.t,
                   f"{response.response} arm: ZMP outside the valid region")
        + mask_spans("tipped", after & ~regions.stable.contains(zmp), motion.t,
                     f"{response.response} arm: ZMP outside the stable region (it tips)"))
    residual = float(np.linalg.norm(zmp - response.target, axis=1).max())
    check = build_pairs(plan.scenario, robot, plan.scenario.name)  # SPEC §19
    clearance = None if check is None else check_clearance(check, kin, motion)
    if clearance is not None:
        spans = spans + clearance.spans
    return Plan(scenario=plan.scenario, t=motion.t, position=motion.position, yaw=motion.yaw,
                speed=motion.speed, path_accel=motion.path_accel,
                lateral_accel=motion.lateral_accel, joint_names=plan.joint_names, q=response.q,
                endpoint=kin.endpoint, endpoint_free=plan.endpoint_free, model=robot, task=None,
                task_orientation_error=None, zmp_free=zmp_free, zmp_target=response.target,
                zmp=zmp, degree_free=regions.degree(zmp_free), degree=regions.degree(zmp),
                regions=regions, moved_path=np.zeros((0, 2)), moved_path_time=float("nan"),
                history=np.array([residual]), converged=True, stop_reason=response.response,
                tolerance=plan.tolerance, spans=spans,
                motion_time=float(motion.motion_end - motion.motion_start),
                estop={"response": response.response, "t_trigger": response.t_trigger,
                       "decel": stop.decel, "jerk": stop.jerk, "latency": stop.latency,
                       **response.measures}, ground=motion.ground, clearance=clearance)


_CSV_COLUMNS = ("t_trigger", "response", "min_degree", "max_outside_valid", "max_outside_stable",
                "tipped", "joint_limit")


def write_estop(analysis: EStopAnalysis, plan: Plan, directory, *, figures: bool = True,
                at: dict | None = None):
    """Write ``estop.csv``, ``estop.json``, ``figures/estop.png`` and each response at its
    worst trigger as ``worst/<response>/`` (plan.csv, summary.json) into ``directory``;
    with ``at`` (response name → Response, ``--at T``) those as ``<response>/`` instead.
    Everything goes to a sibling staging directory first and replaces ``directory`` whole."""
    import csv
    import json
    import shutil
    import tempfile
    from pathlib import Path

    from ..output.io import _json_ready, _replace_directory, check_replaceable, write_plan

    directory = Path(directory)
    check_replaceable(directory)
    directory.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=f".{directory.name}.", dir=directory.parent))
    try:
        with (staging / "estop.csv").open("w", newline="") as fh:
            writer = csv.writer(fh)
            writer.writerow(_CSV_COLUMNS)
            for row in analysis.rows:
                writer.writerow([f"{row[c]:.9g}" if isinstance(row[c], float) else
                                 str(row[c]).lower() for c in _CSV_COLUMNS])
        (staging / "estop.json").write_text(json.dumps(_json_ready(analysis.summary()),
                                                       indent=2) + "\n")
        chosen = at if at is not None else analysis.worst
        frozen = chosen.get("frozen")
        for name, resp in chosen.items():
            base = frozen if frozen is not None and frozen.t_trigger == resp.t_trigger else \
                frozen_response(_Context(plan), resp.t_trigger, analysis.stop)
            folder = staging / (name if at is not None else Path("worst") / name)
            write_plan(response_plan(resp, plan, base, analysis.stop), folder, figures=False)
        if figures:
            from ..output.plots import estop as estop_figure

            (staging / "figures").mkdir()
            estop_figure(analysis, plan.scenario_name).savefig(staging / "figures" / "estop.png",
                                                              dpi=120)
        _replace_directory(staging, directory)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    return directory
