"""A robot from its URDF (:doc:`/guide/urdf`): rigid bodies, ballast joints, support from geometry.

pinocchio reads the URDF and its collision geometry. Every joint that is not a
ballast joint is locked at its posture (``buildReducedModel``), which merges the
bodies it carried into their parent; what no ballast joint moves ends up on the
root, whose inertia a fixed-base pinocchio model keeps in ``inertias[0]`` (and
leaves out of ``computeTotalMass``): that is the vehicle body. The tree of ballast
joints with their merged inertias becomes a :class:`~ballast.model.tree.RobotModel`,
expressed in O', the frame of ``base_link`` at the initial posture. Mesh files are
read only to find the support polygon, and only when no ``contacts`` are given.
"""

from __future__ import annotations

import difflib
import math

import numpy as np

from ..exceptions import MissingExtraError, ScenarioError
from .geometry import GeometryPart
from .packages import package_roots, resolve_uri
from .passive import passive_joints
from .support import Shape, ground_points, support_polygon
from .tree import HeldJoint, LinkFrame, RobotModel

__all__ = ["collision_shapes", "did_you_mean", "require_pinocchio", "urdf_model"]

_REVOLUTE = ("JointModelRX", "JointModelRY", "JointModelRZ", "JointModelRevoluteUnaligned")
_CONTINUOUS = ("JointModelRUBX", "JointModelRUBY", "JointModelRUBZ",
               "JointModelRevoluteUnboundedUnaligned")
_PRISMATIC = ("JointModelPX", "JointModelPY", "JointModelPZ", "JointModelPrismaticUnaligned")


def require_pinocchio():
    """Import pinocchio, or say which extra to install."""
    try:
        import pinocchio
    except ImportError:  # pragma: no cover - depends on the environment
        raise MissingExtraError("URDF robots need pinocchio: pip install 'ballast[urdf]'") from None
    return pinocchio


def did_you_mean(name: str, options) -> str:
    """`` (did you mean 'X'?)`` with the nearest of ``options`` to ``name``, or ``""``."""
    near = difflib.get_close_matches(name, list(options), n=1)
    return f" (did you mean '{near[0]}'?)" if near else ""


def _kind(joint) -> str:
    short = joint.shortname()
    if short in _REVOLUTE:
        return "revolute"
    if short in _CONTINUOUS:
        return "continuous"
    if short in _PRISMATIC:
        return "prismatic"
    return short.removeprefix("JointModel").lower()


def configuration(pin, model, posture: dict[str, float]) -> np.ndarray:
    """pinocchio's configuration vector (nq,) of a posture: joint name → value, SI ([rad] or
    [m]); a continuous joint's value as its (cos, sin); unlisted joints at pinocchio's
    neutral."""
    q = pin.neutral(model)
    for name, value in posture.items():
        joint = model.joints[model.getJointId(name)]
        if _kind(joint) == "continuous":
            q[joint.idx_q:joint.idx_q + 2] = (math.cos(value), math.sin(value))
        else:
            q[joint.idx_q] = value
    return q


def mesh_vertices(geo) -> np.ndarray:
    """(V, 3) vertices [m] of a coal mesh in its own frame: a BVH model's ``vertices()``, a
    convex shape's ``points()`` (a URDF's mesh may load as either)."""
    points = geo.points() if hasattr(geo, "points") else geo.vertices()
    return np.asarray(points, dtype=float)


def _shapes(pin, geom_model, geom_data, from_root) -> list[Shape]:
    """Collision shapes placed in O' (``from_root``: root frame → O')."""
    out = []
    for i, obj in enumerate(geom_model.geometryObjects):
        placement = from_root * geom_data.oMg[i]
        geo, kind = obj.geometry, type(obj.geometry).__name__
        size, vertices = np.zeros(0), None
        if kind == "Sphere":
            k, size = "sphere", np.array([geo.radius])
        elif kind == "Cylinder":
            k, size = "cylinder", np.array([geo.radius, geo.halfLength])
        elif kind == "Capsule":
            k, size = "capsule", np.array([geo.radius, geo.halfLength])
        elif kind == "Box":
            k, size = "box", np.array(geo.halfSide, dtype=float)
        elif kind.startswith(("BVHModel", "Convex")):
            k, vertices = "mesh", mesh_vertices(geo)
        else:  # planes, cones, height fields...: not a wheel
            continue
        out.append(Shape(obj.name, k, np.array(placement.rotation), np.array(placement.translation),
                         size, vertices))
    return out


def _geometry_parts(pin, full, data, geom, gdata, spec, joint_ids,
                    base) -> tuple[GeometryPart, ...]:
    """Every collision shape of the URDF on its nearest ballast joint's frame (or O'), from
    the full model at the posture (``data``, ``gdata`` placed there; ``base`` the frame of O'),
    and the payload's sphere where it gives a ``radius``."""
    if geom is None:
        return ()
    ballast = {joint_ids[name]: k for k, name in enumerate(spec.ballast_joints)}

    def carrier(j: int) -> int:
        while j > 0 and j not in ballast:
            j = full.parents[j]
        return j

    out = []
    for i, obj in enumerate(geom.geometryObjects):
        geo, kind = obj.geometry, type(obj.geometry).__name__
        size, vertices, faces = np.zeros(0), None, None
        if kind == "Sphere":
            k, size = "sphere", np.array([geo.radius])
        elif kind in ("Cylinder", "Capsule"):
            k, size = kind.lower(), np.array([geo.radius, geo.halfLength])
        elif kind == "Box":
            k, size = "box", np.array(geo.halfSide, dtype=float)
        elif kind.startswith(("BVHModel", "Convex")):
            k, vertices = "mesh", mesh_vertices(geo).copy()
            if kind.startswith("BVHModel"):
                faces = np.array([[t[0], t[1], t[2]] for t in
                                  (geo.tri_indices(f) for f in range(geo.num_tris))], dtype=int)
        else:  # planes, cones, height fields: not a body the arm can reach
            continue
        a = carrier(obj.parentJoint)
        placed = (base if a == 0 else data.oMi[a]).actInv(gdata.oMg[i])
        out.append(GeometryPart(obj.name, full.frames[obj.parentFrame].name,
                                -1 if a == 0 else ballast[a], np.array(placed.rotation),
                                np.array(placed.translation), k, size, vertices, faces))
    payload = spec.payload
    if payload is not None and payload.radius is not None:
        f = full.getFrameId(payload.link, pin.FrameType.BODY)
        a = carrier(full.frames[f].parentJoint)
        point = data.oMf[f].act(np.asarray(payload.offset, dtype=float))
        placed = (base if a == 0 else data.oMi[a]).actInv(point)
        out.append(GeometryPart("payload_sphere", payload.link, -1 if a == 0 else ballast[a],
                                np.eye(3), np.array(placed), "sphere",
                                np.array([payload.radius])))
    return tuple(out)


def _axis(pin, joint) -> np.ndarray:
    """Unit axis of a one-degree-of-freedom joint in its own frame (its motion subspace)."""
    data = joint.createData()
    joint.calc(data, np.concatenate([[1.0], np.zeros(joint.nq - 1)]) if joint.nq == 2
               else np.zeros(joint.nq))
    s = np.asarray(data.S).reshape(6)
    a = s[:3] if np.linalg.norm(s[:3]) > 0.5 else s[3:]
    return a / np.linalg.norm(a)


def collision_shapes(urdf, posture: dict[str, float], base_link: str | None = None):
    """Every collision shape of a URDF placed in O' at a posture, as the default support
    sees them (:func:`~ballast.model.support.ground_points`), and the joint carrying each.

    Parameters
    ----------
    urdf : path
        The URDF file.
    posture : dict
        Joint name → value, SI ([rad] or [m]); unlisted joints are 0.
    base_link : str, optional
        The link whose frame is O'; default the root link.

    Returns
    -------
    shapes : list of Shape
    carrier : dict
        Shape name → the index of the joint that carries it in pinocchio's model of the
        URDF (0: the root).

    Raises
    ------
    ValueError
        The collision geometry does not load (its message says why).
    """
    pin = require_pinocchio()
    full = pin.buildModelFromUrdf(str(urdf))
    q = configuration(pin, full, posture)
    data = full.createData()
    pin.framesForwardKinematics(full, data, q)
    base = full.getFrameId(base_link or full.frames[1].name, pin.FrameType.BODY)
    try:
        geom = pin.buildGeomFromUrdf(full, str(urdf), pin.GeometryType.COLLISION,
                                     package_dirs=[str(r) for r in package_roots()])
    except Exception as exc:  # a mesh that cannot be read, or no collision section at all
        raise ValueError(" ".join(str(exc).split())) from None
    gdata = geom.createData()
    pin.updateGeometryPlacements(full, data, geom, gdata, q)
    shapes = _shapes(pin, geom, gdata, data.oMf[base].inverse())
    return shapes, {obj.name: obj.parentJoint for obj in geom.geometryObjects}


def urdf_model(spec, source: str = "<scenario>") -> RobotModel:
    """Build the rigid-body model of a ``[robot]`` description
    (:func:`ballast.model.build_model` caches it by its content).

    Parameters
    ----------
    spec : RobotSpec
        ``urdf`` already resolved to an absolute path.
    source : str
        The scenario's name in error messages.

    Raises
    ------
    ScenarioError
        One line naming ``source``, the key and what is allowed.
    MissingExtraError
        Without pinocchio.
    """
    return _build(spec, source)


def _build(spec, source: str) -> RobotModel:  # noqa: C901 - one boundary, checked in order
    pin = require_pinocchio()
    path = resolve_uri(spec.urdf)

    def fail(key: str, message: str) -> ScenarioError:
        return ScenarioError(f"{source}: robot.{key}: {message}")

    try:
        full = pin.buildModelFromUrdf(str(path))
    except Exception as exc:  # pinocchio raises ValueError or RuntimeError with urdfdom's text
        text = " ".join(str(exc).split())
        raise fail("urdf", f"{path}: the URDF does not parse: {text}") from None
    data = full.createData()
    joint_ids = {full.names[i]: i for i in range(1, full.njoints)}
    fixed_joints = {f.name for f in full.frames if f.type == pin.FrameType.FIXED_JOINT}
    links = {f.name for f in full.frames if f.type == pin.FrameType.BODY}
    root = full.frames[1].name if full.nframes > 1 else "universe"

    def joint_id(key: str, name: str) -> int:
        if name in joint_ids:
            return joint_ids[name]
        if name in fixed_joints:
            raise fail(key, f"'{name}' is a fixed joint; a ballast joint must be revolute, "
                            "continuous or prismatic")
        raise fail(key, f"no joint '{name}' in {path.name}{did_you_mean(name, joint_ids)}")

    def link_id(key: str, name: str) -> int:
        if name not in links:
            raise fail(key, f"no link '{name}' in {path.name}{did_you_mean(name, links)}")
        return full.getFrameId(name, pin.FrameType.BODY)

    kinds = {}
    for name in spec.ballast_joints:
        j = joint_id("ballast_joints", name)
        kinds[name] = _kind(full.joints[j])
        if kinds[name] not in ("revolute", "continuous", "prismatic"):
            raise fail("ballast_joints", f"'{name}' is a {kinds[name]} joint; a ballast joint "
                                         "must be revolute, continuous or prismatic")

    # -- the posture: SI values, within limits ------------------------------------------
    q_full = pin.neutral(full)
    lower, upper = full.lowerPositionLimit, full.upperPositionLimit
    posture: dict[str, float] = {}
    bounds: dict[str, tuple[float, float]] = {}
    for name, j in joint_ids.items():
        kind, joint = _kind(full.joints[j]), full.joints[j]
        if kind in ("revolute", "prismatic"):
            lo, hi = float(lower[joint.idx_q]), float(upper[joint.idx_q])
            bounds[name] = (lo, hi) if lo < hi else (-math.inf, math.inf)
        else:
            bounds[name] = (-math.inf, math.inf)
    unit = {name: ("m" if _kind(full.joints[j]) == "prismatic" else "deg")
            for name, j in joint_ids.items()}

    def to_si(name: str, value: float) -> float:
        return value if unit[name] == "m" else math.radians(value)

    def shown(name: str, lo: float, hi: float) -> str:
        f = (lambda v: v) if unit[name] == "m" else math.degrees
        return f"[{f(lo):.4g}, {f(hi):.4g}] {unit[name]}"

    for name, (lo_u, hi_u) in spec.position_limits.items():
        joint_id("limits", name)
        lo, hi = to_si(name, lo_u), to_si(name, hi_u)
        ulo, uhi = bounds[name]
        if lo < ulo - 1e-12 or hi > uhi + 1e-12:
            raise fail(f"limits.{name}", f"{shown(name, lo, hi)} is wider than the URDF's "
                                         f"{shown(name, ulo, uhi)}; limits may only tighten")
        bounds[name] = (lo, hi)
    for name, value in spec.posture.items():
        j = joint_id("posture", name)
        kind, joint = _kind(full.joints[j]), full.joints[j]
        if kind not in ("revolute", "continuous", "prismatic"):
            raise fail(f"posture.{name}", f"'{name}' is a {kind} joint; a posture sets revolute, "
                                          "continuous or prismatic joints")
        v = to_si(name, value)
        lo, hi = bounds[name]
        if not lo - 1e-12 <= v <= hi + 1e-12:
            raise fail(f"posture.{name}", f"{value:g} {unit[name]} is outside the limits "
                                          f"{shown(name, lo, hi)}")
        if kind == "continuous":
            q_full[joint.idx_q:joint.idx_q + 2] = (math.cos(v), math.sin(v))
        else:
            q_full[joint.idx_q] = v
    for name, j in joint_ids.items():
        joint = full.joints[j]
        if _kind(joint) == "continuous":
            c, s = q_full[joint.idx_q:joint.idx_q + 2]
            posture[name] = math.atan2(s, c)
        elif joint.nq == 1:
            posture[name] = float(q_full[joint.idx_q])
        lo, hi = bounds.get(name, (-math.inf, math.inf))
        if name in posture and name not in spec.posture and not lo <= posture[name] <= hi:
            raise fail("posture", f"'{name}' is not listed, so it is 0, outside its limits "
                                  f"{shown(name, lo, hi)}; give its initial value")

    # -- O': the base link's frame at the posture ---------------------------------------
    pin.framesForwardKinematics(full, data, q_full)
    base_name = spec.base_link or root
    base_frame = link_id("base_link", base_name)
    from_root = data.oMf[base_frame].inverse()
    moving = {joint_ids[n] for n in spec.ballast_joints}
    j = full.frames[base_frame].parentJoint
    while j > 0:
        if j in moving:
            raise fail("base_link", f"'{base_name}' is moved by ballast joint '{full.names[j]}'; "
                                    "O' must be fixed to the vehicle")
        j = full.parents[j]

    # -- the support: explicit, or from the collision geometry --------------------------
    geom = None
    try:
        geom = pin.buildGeomFromUrdf(full, str(path), pin.GeometryType.COLLISION,
                                     package_dirs=[str(r) for r in package_roots()])
    except Exception as exc:  # a mesh that cannot be read, or no collision section at all
        geom_error = " ".join(str(exc).split())
    else:
        geom_error = ""
    touching: list[str] = []
    if geom is not None:
        gdata = geom.createData()
        pin.updateGeometryPlacements(full, data, geom, gdata, q_full)
        shapes = _shapes(pin, geom, gdata, from_root)
        points, touching = ground_points(shapes)
        for obj in geom.geometryObjects:  # a ballast joint must not move what the robot stands on
            if obj.name not in touching:
                continue
            j = obj.parentJoint
            while j > 0:
                if j in moving:
                    raise fail("ballast_joints", f"'{full.names[j]}' moves '{obj.name}', which "
                                                 "touches the ground: a wheel or caster cannot "
                                                 "be ballast")
                j = full.parents[j]
    if spec.support is not None and spec.support.contacts is not None:
        support = np.asarray(spec.support.contacts, dtype=float)
    elif geom is None:
        raise fail("support", f"cannot be derived: the collision geometry of {path.name} did "
                              f"not load ({geom_error}); give [robot.support] contacts")
    else:
        try:
            support = support_polygon(points)
        except ValueError as exc:
            raise fail("support", f"cannot be derived: {exc} (touching: "
                                  f"{', '.join(touching) or 'none'}); give [robot.support] "
                                  "contacts = [[x, y], ...]") from None

    # -- passive joints: what moves a ground contact, and the scenario's ----------------
    for name in spec.passive_joints:
        if name in fixed_joints:
            raise fail("passive_joints", f"'{name}' is a fixed joint: it has no effort, speed or "
                                         "acceleration to check")
        joint_id("passive_joints", name)
    contacts = [obj.parentJoint for obj in geom.geometryObjects if obj.name in touching] \
        if geom is not None else []
    passive = passive_joints(list(full.names), list(full.parents), contacts, spec.passive_joints)
    for name in spec.rate_limits("effort"):
        joint_id("limits.effort", name)
        if name in passive:
            raise fail(f"limits.effort.{name}", f"'{name}' is passive ({passive[name]}): no "
                                                "effort is checked on it")

    # -- lock everything else, keep the ballast joints ----------------------------------
    lock = [j for name, j in joint_ids.items() if name not in spec.ballast_joints]
    try:
        reduced = pin.buildReducedModel(full, lock, q_full)
    except ValueError as exc:  # pinocchio cannot lock a tree whose frames repeat a name
        raise fail("urdf", f"pinocchio cannot lock the held joints of this URDF ({exc}); "
                           "give its links and joints distinct names") from None
    r_ids = {reduced.names[i]: i for i in range(1, reduced.njoints)}
    order = [r_ids[n] for n in spec.ballast_joints]  # ours → pinocchio's joint index
    index = {rid: k for k, rid in enumerate(order)}

    def in_base(placement, parent_rid: int):
        """A placement relative to joint ``parent_rid``, re-rooted at O' when that is the root."""
        return from_root * placement if parent_rid == 0 else placement

    n = len(order)
    parent = np.array([index.get(reduced.parents[rid], -1) for rid in order], dtype=int)
    rot, pos, axis = np.zeros((n, 3, 3)), np.zeros((n, 3)), np.zeros((n, 3))
    for k, rid in enumerate(order):
        placement = in_base(reduced.jointPlacements[rid], reduced.parents[rid])
        rot[k], pos[k] = placement.rotation, placement.translation
        axis[k] = _axis(pin, reduced.joints[rid])
    prismatic = np.array([kinds[nm] == "prismatic" for nm in spec.ballast_joints])
    limits = np.array([bounds[nm] for nm in spec.ballast_joints], dtype=float)
    q0 = np.array([posture[nm] for nm in spec.ballast_joints], dtype=float)

    # -- bodies: the vehicle (root), one per ballast joint, the payload ------------------
    vehicle = from_root.act(reduced.inertias[0])
    body_joint, masses, coms, inertias, names = [-1], [], [], [], ["vehicle"]
    payload_joint, payload_point = None, None
    if spec.payload is not None:
        link_id("payload.link", spec.payload.link)  # names the key if the link is not there
        frame = reduced.frames[reduced.getFrameId(spec.payload.link, pin.FrameType.BODY)]
        payload_point = frame.placement.act(np.asarray(spec.payload.offset, dtype=float))
        payload_joint = frame.parentJoint
        if payload_joint == 0:  # on the vehicle: part of its body
            vehicle = vehicle + pin.Inertia(spec.payload.mass, from_root.act(payload_point),
                                            np.zeros((3, 3)))
    masses.append(vehicle.mass)
    coms.append(np.array(vehicle.lever))
    inertias.append(np.array(vehicle.inertia))
    for k, rid in enumerate(order):
        body = reduced.inertias[rid]
        if body.mass > 0.0:
            body_joint.append(k)
            masses.append(body.mass)
            coms.append(np.array(body.lever))
            inertias.append(np.array(body.inertia))
            names.append(spec.ballast_joints[k])
    if payload_joint is not None and payload_joint > 0 and spec.payload.mass > 0.0:
        body_joint.append(index[payload_joint])
        masses.append(spec.payload.mass)
        coms.append(np.array(payload_point))
        inertias.append(np.zeros((3, 3)))
        names.append("payload")

    # -- the endpoint: a link's origin, else the payload point, else the last joint's link -
    ep_rotation = np.eye(3)
    if spec.endpoint is not None:
        link_id("endpoint", spec.endpoint)
        frame = reduced.frames[reduced.getFrameId(spec.endpoint, pin.FrameType.BODY)]
        ep_joint, ep_offset = frame.parentJoint, np.array(frame.placement.translation)
        ep_rotation = np.array(frame.placement.rotation)
    elif payload_joint is not None:
        frame = reduced.frames[reduced.getFrameId(spec.payload.link, pin.FrameType.BODY)]
        ep_joint, ep_offset = payload_joint, np.array(payload_point)
        ep_rotation = np.array(frame.placement.rotation)
    else:
        ep_joint, ep_offset = order[-1], np.zeros(3)
    if ep_joint == 0:
        ep_offset = np.array(from_root.act(ep_offset))
        ep_rotation = from_root.rotation @ ep_rotation
    # -- speed, acceleration and effort limits: the URDF's and the tables', the tighter ---
    def rate_limits(kind: str, urdf) -> np.ndarray:
        table = spec.rate_limits(kind)
        out = np.full(len(order), np.inf)
        for k, name in enumerate(spec.ballast_joints):
            if urdf is not None:
                value = float(urdf[full.joints[joint_ids[name]].idx_v])
                out[k] = value if value > 0.0 else np.inf
            if name in table:
                value = table[name] if kinds[name] == "prismatic" or kind == "effort" \
                    else math.radians(table[name])
                out[k] = min(out[k], value)
        return out

    held = _held_joints(pin, full, data, spec, joint_ids, kinds, order, reduced,
                        data.oMf[base_frame], index, passive)
    links = _links(pin, full, data, spec, joint_ids, data.oMf[base_frame])
    geometry = _geometry_parts(pin, full, data, geom, None if geom is None else gdata, spec,
                               joint_ids, data.oMf[base_frame])
    speed_limit = rate_limits("velocity", full.velocityLimit)
    accel_limit = rate_limits("accel", None)
    effort_limit = rate_limits("effort", full.effortLimit)
    return RobotModel(
        joint_names=tuple(spec.ballast_joints),
        parent=parent,
        placement_rotation=rot,
        placement_position=pos,
        axis=axis,
        prismatic=prismatic,
        limits=limits,
        q0=q0,
        body_joint=np.array(body_joint, dtype=int),
        body_mass=np.array(masses, dtype=float),
        body_com=np.array(coms, dtype=float),
        body_inertia=np.array(inertias, dtype=float),
        body_names=tuple(names),
        endpoint_joint=index.get(ep_joint, -1),
        endpoint_offset=ep_offset,
        support=support,
        form="urdf",
        posture=posture,
        endpoint_rotation=ep_rotation,
        speed_limit=speed_limit,
        accel_limit=accel_limit,
        effort_limit=effort_limit,
        held=held,
        passive=passive,
        links=links,
        geometry=geometry,
    )


def _links(pin, full, data, spec, joint_ids, base) -> tuple[LinkFrame, ...]:
    """Every link of the URDF placed in its nearest ballast joint's frame (or O'), from
    the full model at the posture (``data`` placed there; ``base`` the frame of O')."""
    ballast = {joint_ids[name]: k for k, name in enumerate(spec.ballast_joints)}
    out = []
    for i, f in enumerate(full.frames):
        if f.type != pin.FrameType.BODY:
            continue
        a = f.parentJoint
        while a > 0 and a not in ballast:
            a = full.parents[a]
        placed = (base if a == 0 else data.oMi[a]).actInv(data.oMf[i])
        via = full.frames[f.parentFrame]  # the joint's frame (fixed or movable), or universe
        parent = full.frames[via.parentFrame].name if f.parentFrame > 0 else None
        out.append(LinkFrame(name=f.name, parent=parent,
                             fixed=via.type == pin.FrameType.FIXED_JOINT,
                             frame=-1 if a == 0 else ballast[a],
                             position=np.array(placed.translation),
                             rotation=np.array(placed.rotation)))
    return tuple(out)


def _held_joints(pin, full, data, spec, joint_ids, kinds, order, reduced, base, index, passive):
    """The joints held at their posture that carry load (:class:`HeldJoint`), from the full
    model at the posture (``data`` placed there; ``base`` the frame of O' in it); a passive
    joint's (``passive``: name → reason) has no effort limit."""
    table = spec.rate_limits("effort")
    ballast = {joint_ids[name]: k for k, name in enumerate(spec.ballast_joints)}
    payload_joint = None
    if spec.payload is not None and spec.payload.mass > 0.0:
        frame = full.frames[full.getFrameId(spec.payload.link, pin.FrameType.BODY)]
        payload_joint = frame.parentJoint
        payload_point = frame.placement.act(np.asarray(spec.payload.offset, dtype=float))
    ep_link = spec.endpoint or (spec.payload.link if spec.payload is not None else None)
    ep_joint = full.frames[full.getFrameId(ep_link, pin.FrameType.BODY)].parentJoint \
        if ep_link is not None else joint_ids[spec.ballast_joints[-1]]
    out = []
    for name, h in joint_ids.items():
        if h in ballast or _kind(full.joints[h]) not in ("revolute", "continuous", "prismatic"):
            continue
        sub = set(full.subtrees[h])
        beyond = [ballast[j] for j in sub if j in ballast]
        carried = set(sub)
        for j in sub:
            if j in ballast:
                carried -= set(full.subtrees[j])
        a = full.parents[h]
        while a > 0 and a not in ballast:
            a = full.parents[a]
        frame = base if a == 0 else data.oMi[a]
        part = pin.Inertia.Zero()
        for i in carried:
            part += frame.actInv(data.oMi[i].act(full.inertias[i]))
        if payload_joint in carried:
            part += frame.actInv(data.oMi[payload_joint].act(
                pin.Inertia(spec.payload.mass, payload_point, np.zeros((3, 3)))))
        if part.mass <= 0.0 and not beyond and ep_joint not in sub:
            continue  # carries nothing
        placed = frame.actInv(data.oMi[h])
        axis = placed.rotation @ _axis(pin, full.joints[h])
        limit = float(full.effortLimit[full.joints[h].idx_v])
        limit = min(limit if limit > 0.0 else math.inf, table.get(name, math.inf))
        out.append(HeldJoint(name=name, parent=-1 if a == 0 else ballast[a],
                             origin=np.array(placed.translation), axis=axis,
                             prismatic=_kind(full.joints[h]) == "prismatic",
                             mass=float(part.mass), com=np.array(part.lever),
                             inertia=np.array(part.inertia), beyond=tuple(sorted(beyond)),
                             endpoint=ep_joint in sub,
                             effort_limit=math.inf if name in passive else limit,
                             passive=passive.get(name)))
    return tuple(out)
