"""What each number of ``summary.json``, ``verify.json`` and ``estop.json`` is called, its
unit and its digits: the one table that the terminal (``ballast plan``'s rich table) and
the report's pages both read, so that they cannot disagree.

Values are stored in SI (m, s, N, rad); a :class:`Quantity` says how a person reads one:
``0.00013336909612768`` m as ``0.133 mm``, ``5.084133938999969`` s as ``5.08 s``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["LABELS", "Quantity", "format_pair", "format_time", "format_value", "label",
           "quantity", "with_prefix"]


@dataclass(frozen=True)
class Quantity:
    """How one number is shown.

    Attributes
    ----------
    label : str
        Its name, spelled out.
    unit : str
        The unit shown ("mm", "N", "deg", "s", "ms", …; "" for a pure number).
    scale : float
        Shown value = stored (SI) value × scale.
    digits : int
        Decimals shown (-1: three significant digits with the unit's SI prefix that puts
        the shown value in [1, 1000): ``4.42e-06`` rad as ``4.42 µrad``).
    """

    label: str
    unit: str = ""
    scale: float = 1.0
    digits: int = 3


_MM = dict(unit="mm", scale=1e3, digits=3)
_DEG = dict(unit="deg", scale=180.0 / math.pi, digits=3)
_S = dict(unit="s", digits=3)
_MS = dict(unit="ms", scale=1e3, digits=1)
_N = dict(unit="N", digits=1)
_NUMBER = dict(digits=3)

LABELS: dict[str, Quantity] = {
    # summary.json
    "scenario": Quantity("scenario"),
    "level": Quantity("level (1 the drive given, 2 and an endpoint task, 3 the drive derived)", digits=0),
    "robot_form": Quantity("robot model"),
    "samples": Quantity("samples", digits=0),
    "dt": Quantity("time step", unit="ms", scale=1e3, digits=3),
    "duration": Quantity("vehicle's motion", **_S),
    "horizon": Quantity("horizon, rest included", **_S),
    "feasible": Quantity("feasible"),
    "converged": Quantity("nonlinear loop converged"),
    "stop_reason": Quantity("why the loop stopped"),
    "iterations": Quantity("nonlinear loop iterations", digits=0),
    "residual": Quantity("ZMP − corrected target, max (residual)", **_MM),
    "tolerance": Quantity("residual tolerance", **_MM),
    "min_degree_free": Quantity("min stability degree, frozen arm", **_NUMBER),
    "min_degree": Quantity("min stability degree, compensated", **_NUMBER),
    "min_degree_rigid": Quantity("min stability degree, rigid carry", **_NUMBER),
    "feasible_rigid": Quantity("rigid carry feasible"),
    "seconds": Quantity("planning time", **_MS),
    "zmp_free_peak_x": Quantity("frozen-arm ZMP peak x̄", **_MM),
    "zmp_free_peak_time": Quantity("frozen-arm ZMP peak at", **_S),
    "zmp_free_max_abs_y": Quantity("frozen-arm ZMP |ȳ| max", **_MM),
    "zmp_max_abs_x": Quantity("compensated ZMP |x̄| max", **_MM),
    "zmp_max_abs_y": Quantity("compensated ZMP |ȳ| max", **_MM),
    "safety_room": Quantity("safety room", **_MM),
    "prohibitive_margin": Quantity("prohibitive margin", **_MM),
    "start_offset": Quantity("endpoint's offset from the frozen posture, first sample", **_MM),
    "end_offset": Quantity("endpoint's offset from the frozen posture, last sample", **_MM),
    "task_error": Quantity("endpoint − task, max", **_MM),
    "task_orientation_error": Quantity("endpoint's orientation − task's, max", **_DEG),
    "max_required_friction": Quantity("max required friction coefficient", **_NUMBER),
    "friction": Quantity("friction coefficient μ", **_NUMBER),
    "min_wheel_load": Quantity("lightest wheel load, compensated", **_N),
    "min_wheel_load_free": Quantity("lightest wheel load, frozen arm", **_N),
    "min_force_angle": Quantity("min Force-Angle measure, compensated", unit="N m", digits=2),
    "min_force_angle_free": Quantity("min Force-Angle measure, frozen arm", unit="N m",
                                     digits=2),
    "duration_limits": Quantity("drive time, the limits' own profile", **_S),
    "duration_frozen": Quantity("drive time, fastest with the arm frozen", **_S),
    "duration_frozen_toppra": Quantity("drive time, time-optimal arm frozen (toppra)", **_S),
    # verify.json, per motion (frozen., compensated.)
    "cop_rms": Quantity("CoP − predicted ZMP, rms", **_MM),
    "cop_max": Quantity("CoP − predicted ZMP, max", **_MM),
    "cop_rms_before_lift_off": Quantity("CoP − predicted ZMP, rms before lift-off", **_MM),
    "predicted_lift_off_time": Quantity("predicted lift-off at", **_S),
    "airborne_samples": Quantity("samples with a wheel off the ground", digits=0),
    "lift_off": Quantity("a wheel lifts off"),
    "lift_off_time": Quantity("lift-off at", **_S),
    "tipped": Quantity("tipped"),
    "max_tilt": Quantity("max pitch or roll", **_DEG),
    "joint_tracking_rms": Quantity("joint tracking error, rms (a prismatic joint's in m)",
                                   unit="rad", digits=-1),
    "task_tracking.max": Quantity("endpoint − task in MuJoCo, max", **_MM),
    "task_tracking.rms": Quantity("endpoint − task in MuJoCo, rms", **_MM),
    # estop.json, per response
    "worst_trigger": Quantity("worst trigger time", **_S),
    "max_outside_valid": Quantity("ZMP outside the valid region, max", **_MM),
    "max_outside_stable": Quantity("ZMP outside the support polygon, max", **_MM),
    "tipped_triggers": Quantity("trigger times that tip", digits=0),
    "joint_limit": Quantity("a joint reaches its limit"),
    "hardest_decel": Quantity("hardest tip-free deceleration", unit="m/s²", digits=2),
    "hardest_decel_at_cap": Quantity("hardest deceleration is the search's cap"),
    "decel": Quantity("e-stop deceleration", unit="m/s²", digits=2),
    "jerk": Quantity("e-stop jerk", unit="m/s³", digits=1),
    "latency": Quantity("e-stop latency", **_MS),
    "triggers": Quantity("trigger times tried", digits=0),
}


def quantity(key: str) -> Quantity:
    """The :class:`Quantity` of ``key``: its full name (``frozen.cop_rms``) or its last part
    (``cop_rms``); an unknown key is shown as it is, three decimals."""
    if key in LABELS:
        return LABELS[key]
    prefix, _, last = key.rpartition(".")
    if last not in LABELS:
        return Quantity(key)
    q = LABELS[last]
    if not prefix:
        return q
    owner = {"frozen": "frozen arm", "compensated": "compensated"}.get(prefix, prefix)
    return Quantity(f"{owner}: {q.label}", q.unit, q.scale, q.digits)


def label(key: str) -> str:
    """The name of ``key`` spelled out."""
    return quantity(key).label


def format_value(key: str, value) -> str:
    """``value`` (SI) as a person reads it: ``"0.133 mm"``, ``"yes"``, ``"—"`` (None or not
    finite), with the unit of ``key``."""
    if value is None:
        return "—"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if not isinstance(value, int | float):
        return str(value)
    if not math.isfinite(value):
        return "—"
    q = quantity(key)
    if q.unit == "ms" and abs(value) >= 1.0:  # a time of a second or more reads in s
        q = Quantity(q.label, "s", 1.0, 2)
    shown = value * q.scale
    if q.digits < 0:
        return with_prefix(shown, q.unit)
    text = f"{shown:.{q.digits}f}"
    return f"{text} {q.unit}" if q.unit else text


_PREFIXES = {9: "G", 6: "M", 3: "k", 0: "", -3: "m", -6: "µ", -9: "n", -12: "p"}


def with_prefix(value: float, unit: str = "") -> str:
    """``value`` [unit] to three significant digits, with the SI prefix that puts the
    shown number in [1, 1000): ``with_prefix(4.42e-06, "rad")`` is ``"4.42 µrad"``,
    ``with_prefix(0.0, "m")`` is ``"0 m"``. Beyond the prefixes (below 1e-12 or from
    1e12) the number is shown in scientific notation with the bare unit."""
    if not math.isfinite(value):
        return "—"
    rounded = float(f"{value:.3g}") + 0.0  # rounded first: 0.9996e-3 is 1.00 mrad; -0.0 is 0
    if rounded == 0.0:
        return f"0 {unit}".rstrip()
    exponent = 3 * (math.floor(math.log10(abs(rounded))) // 3)
    if exponent not in _PREFIXES:
        return f"{value:.2e} {unit}".rstrip()
    shown = f"{rounded / 10.0**exponent:#.3g}".rstrip(".")
    return f"{shown} {_PREFIXES[exponent]}{unit}".rstrip()


def format_time(seconds: float, dt: float) -> str:
    """A time [s] on a grid of step ``dt`` [s] with the decimals the step resolves, the
    fewest d ≤ 9 for which ``dt`` is a whole number of 10^-d s: ``format_time(5.08, 0.01)``
    is ``"5.08"``, ``format_time(0.75, 0.25)`` ``"0.75"``; a step that is not positive and
    finite gets three decimals."""
    decimals = 3
    if math.isfinite(dt) and dt > 0.0:
        steps = [dt * 10**d for d in range(10)]
        decimals = next((d for d, x in enumerate(steps)
                         if round(x) >= 1 and abs(x - round(x)) < 1e-6 * x), 9)
    return f"{seconds:.{decimals}f}"


def format_pair(summary: dict, free_key: str, key: str) -> tuple[str, str]:
    """(label, text) of a quantity frozen and compensated on one line:
    ``("lightest wheel load", "125.0 N frozen → 176.6 N compensated")``."""
    name = label(key).removesuffix(", compensated")
    if summary.get(free_key) is None:
        return name, format_value(key, summary.get(key))
    return name, (f"{format_value(free_key, summary[free_key])} frozen → "
                  f"{format_value(key, summary.get(key))} compensated")
