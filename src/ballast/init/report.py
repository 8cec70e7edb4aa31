"""What ``ballast init`` found and what the user should look at, as lines for a person."""

from __future__ import annotations

from .make import InitResult

__all__ = ["report_lines"]

_LISTED = 6  # names shown per group
_SPANS = 8  # spans shown

_HINTS = {
    "joint_effort": "a joint's effort exceeds its limit: check the posture (a held arm "
                    "stretched out), the limit, or whether the joint is the vehicle's "
                    "(passive_joints)",
    "joint_speed": "a ballast joint moves faster than its limit: a gentler drive "
                   "(max_accel, max_decel, max_jerk) or more ballast joints",
    "joint_accel": "a ballast joint accelerates past its limit: a gentler drive",
    "joint_limit": "the arm needs a posture beyond its joint limits: start it farther from "
                   "them, or a gentler drive",
    "outside_valid": "the ZMP leaves the valid region: a gentler drive, a heavier arm "
                     "(more ballast joints), or a smaller safety_room",
    "prohibitive": "the frozen arm's ZMP is past the prohibitive boundary: the drive is far "
                   "too hard for this robot",
    "not_converged": "the nonlinear loop did not converge: often with joint limits binding; "
                     "see the other spans",
    "collision": "the arm's motion brings two bodies into contact: another posture",
    "clearance": "the arm passes too close to another body: another posture",
    "slip": "the driven wheels slip: a gentler drive or more friction",
    "wheel_load": "a wheel unloads: a gentler drive",
}


def _names(names: list[str]) -> str:
    shown = ", ".join(names[:_LISTED])
    return shown + (f" (+{len(names) - _LISTED})" if len(names) > _LISTED else "")


def report_lines(result: InitResult) -> list[str]:
    """The lines ``ballast init`` prints: the robot found, the plan's verdict with its
    reasons, and what to look at."""
    split, support = result.split, result.support
    out = [f"ballast init: wrote {result.path}",
           f"  URDF       {result.source.path} ({result.source.how})",
           f"  base link  {result.base_link}",
           f"  endpoint   {split.endpoint}: {split.endpoint_reason}",
           f"  ballast    {len(split.ballast)} joints: {', '.join(split.ballast)}"]
    groups: dict[str, list[str]] = {}
    for name, reason in split.held.items():
        groups.setdefault(reason.split(":")[0] if reason.startswith("off the arm") else reason,
                          []).append(name)
    out.append(f"  held       {len(split.held)} joints" + (":" if groups else ""))
    for reason, names in groups.items():
        out.append(f"    {len(names):3d} {reason}: {_names(names)}")
    if support.explicit:
        out.append(f"  support    {len(support.polygon)} contacts: NOTHING touches the ground "
                   f"(lowest shape {support.lowest * 1e3:.1f} mm above it); the footprint of "
                   f"{_names([s for s, _ in support.sources])}")
    else:
        out.append(f"  support    {len(support.polygon)} contacts, the hull of "
                   f"{len(support.sources)} shapes on the ground: "
                   f"{_names([s for s, _ in support.sources])}")
    out.append(f"             inscribed radius {support.inradius * 1e3:.0f} mm: safety room "
               f"{support.safety_room * 1e3:.0f} mm, prohibitive margin "
               f"{support.prohibitive_margin * 1e3:.0f} mm")
    plan = result.plan
    if plan is None:
        out.append(f"checked: the file does NOT load: {result.load_error}")
    else:
        verdict = "feasible" if plan.feasible else "NOT feasible"
        out.append(f"checked by planning it: {verdict}; stability degree "
                   f"{plan.degree_free.min():.2f} with the arm frozen, {plan.degree.min():.2f} "
                   f"planned ({plan.seconds:.1f} s)")
        for span in plan.spans[:_SPANS]:
            out.append(f"  {span.reason} {span.t_start:.2f}-{span.t_end:.2f} s: {span.detail}")
        if result.load_error is not None:  # planned, but on another support than written
            out.append(f"  warning: {result.load_error}")
        if len(plan.spans) > _SPANS:
            out.append(f"  and {len(plan.spans) - _SPANS} more spans")
    out.append("look at:")
    looks = []
    if plan is None:
        looks.append("the posture ([robot.posture]): at this one the robot does not load")
    else:
        for reason in dict.fromkeys(s.reason for s in plan.spans):
            looks.append(f"{reason}: {_HINTS.get(reason, 'see the spans above')}")
    if support.explicit:
        looks.append("[robot.support] contacts: the footprint of the lowest shapes, an upper "
                     "bound of the real support; give the wheels' and casters' contacts")
    else:
        looks.append("[robot.support] driven: which of the contacts transmit traction (the "
                     "friction check); default all")
    if "given" not in split.endpoint_reason:
        looks.append(f"the endpoint ({split.endpoint}) and so the ballast joints: --endpoint "
                     "picks another link")
    looks.append("[robot.posture]: the URDF's zero moved inside the limits, not yet the "
                 "robot's working posture")
    looks.append("[motion]: a moderate drive to start from; give yours, and `ballast estop` "
                 "the file for an unplanned stop")
    out += [f"  - {line}" for line in looks]
    return out
