"""The model interface: a vehicle and its ballast joints as a tree of rigid bodies.

Both robot forms build one :class:`RobotModel`: a particle scenario (:doc:`/explanation/paper-robot`) is the
special case whose bodies have no rotational inertia, a URDF (:doc:`/guide/urdf`) gives rigid
bodies with the file's inertias. Everything downstream (the planner, the
compensation, the regions, the plots, the simulation) sees only this class.

Frames. Everything is in the vehicle frame O' (the paper's barred quantities). Joint
``j`` hangs from joint ``parent[j]`` (or from O' itself, ``-1``) through a fixed
placement ``(R_j, p_j)``, then moves about (revolute) or along (prismatic) its unit
``axis_j``, given in its own frame:

.. math::

    R^{O'}_j = R^{O'}_{parent} R_j \\, \\mathrm{Rot}(a_j, q_j), \\qquad
    o_j = o_{parent} + R^{O'}_{parent} p_j \\; (+ R^{O'}_{parent} R_j a_j q_j
    \\text{ if prismatic})

Bodies. Body 0 is the vehicle: every body that no ballast joint moves, merged into
one (its mass, centre of mass and inertia in O'). Every other body is attached to one
joint, with its mass, its centre of mass and its inertia about that centre in the
joint's frame. A particle is a body of zero inertia. The *moving mass* of the
compensation (eqs. 9–13) is every body but the vehicle.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numba import njit

from ..constants import G

__all__ = ["HeldJoint", "Kinematics", "LinkFrame", "RobotModel", "cross"]

_FRAME_BLOCK = 512  # samples whose joint frames a light forward pass keeps at a time


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a × b`` along the last axis (faster than np.cross on small trailing axes)."""
    ax, ay, az = a[..., 0], a[..., 1], a[..., 2]
    bx, by, bz = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx], axis=-1)


def _cross_matrix(axis: np.ndarray) -> np.ndarray:
    """(3, 3) array K with ``K v = axis × v``."""
    x, y, z = axis
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


@njit(cache=True, nogil=True)
def _forward_kernel(q, order, parent, placement_position, placement_rotation, axis_in_parent,
                    basis, prismatic, body_joint, body_com, endpoint_joint, endpoint_offset,
                    particles, endpoint, origins, axes, rotations):  # pragma: no cover (jit)
    """The module's frame equations into preallocated sample-major arrays.

    Revolute: ``R_j = R_parent P_j (I + sin q K_j + (1 − cos q) K_j²)`` (Rodrigues, with
    ``basis[j] = [P, P K, P K²]``), ``o_j = o_parent + R_parent p_j``. Prismatic:
    ``R_j = R_parent P_j``, ``o_j = o_parent + R_parent p_j + (R_parent P_j a_j) q_j``.
    Bodies: ``c_b = o_j + R_j c_b^{(j)}``; body 0, the vehicle, is at its own centre of mass.

    ``origins``, ``axes``, ``rotations`` are (N, n, ...) to keep every joint frame, or
    (0, n, ...) to keep only the bodies and the endpoint (the frames then live in a
    small block of samples at a time, in cache, not in memory fresh from the system).
    """
    n_samples, n = q.shape
    keep = origins.shape[0] == n_samples
    size = max(n_samples if keep else _FRAME_BLOCK, 1)
    if keep:
        o_buf, a_buf, r_buf = origins, axes, rotations
    else:
        o_buf, a_buf, r_buf = np.empty((size, n, 3)), np.empty((size, n, 3)), np.empty((size, n, 3, 3))
    local = np.empty((3, 3))
    for start in range(0, n_samples, size):
        stop = min(start + size, n_samples)
        for k in range(n):  # joints outer; no array views in the loops (each is a refcount)
            j = order[k]
            p = parent[j]
            for i in range(start, stop):
                f = i - start if not keep else i  # the sample's row in the frame buffers
                if prismatic[j]:
                    for r in range(3):
                        for c in range(3):
                            local[r, c] = placement_rotation[j, r, c]
                else:
                    sq, vq = np.sin(q[i, j]), 1.0 - np.cos(q[i, j])
                    for r in range(3):
                        for c in range(3):
                            local[r, c] = (basis[j, 0, r, c] + sq * basis[j, 1, r, c]
                                           + vq * basis[j, 2, r, c])
                if p < 0:
                    for r in range(3):
                        o_buf[f, j, r] = placement_position[j, r]
                        a_buf[f, j, r] = axis_in_parent[j, r]
                        for c in range(3):
                            r_buf[f, j, r, c] = local[r, c]
                else:
                    for r in range(3):
                        o = o_buf[f, p, r]
                        a = 0.0
                        for c in range(3):
                            o += r_buf[f, p, r, c] * placement_position[j, c]
                            a += r_buf[f, p, r, c] * axis_in_parent[j, c]
                            r_buf[f, j, r, c] = (r_buf[f, p, r, 0] * local[0, c]
                                                 + r_buf[f, p, r, 1] * local[1, c]
                                                 + r_buf[f, p, r, 2] * local[2, c])
                        o_buf[f, j, r] = o
                        a_buf[f, j, r] = a
                if prismatic[j]:
                    for r in range(3):
                        o_buf[f, j, r] += a_buf[f, j, r] * q[i, j]
        for i in range(start, stop):
            f = i - start if not keep else i
            for r in range(3):
                particles[i, 0, r] = body_com[0, r]
            for b in range(1, body_joint.shape[0]):
                j = body_joint[b]
                for r in range(3):
                    particles[i, b, r] = (o_buf[f, j, r] + r_buf[f, j, r, 0] * body_com[b, 0]
                                          + r_buf[f, j, r, 1] * body_com[b, 1]
                                          + r_buf[f, j, r, 2] * body_com[b, 2])
            for r in range(3):
                if endpoint_joint < 0:
                    endpoint[i, r] = endpoint_offset[r]
                else:
                    j = endpoint_joint
                    endpoint[i, r] = (o_buf[f, j, r] + r_buf[f, j, r, 0] * endpoint_offset[0]
                                      + r_buf[f, j, r, 1] * endpoint_offset[1]
                                      + r_buf[f, j, r, 2] * endpoint_offset[2])


@njit(cache=True, nogil=True)
def _weighted_mean(points, weights):  # pragma: no cover (jit)
    """(N, 3) array ``Σ_b w_b p_b`` of points (N, B, 3) with weights (B,)."""
    n, n_b = points.shape[0], points.shape[1]
    out = np.zeros((n, 3))
    for i in range(n):
        for b in range(n_b):
            for r in range(3):
                out[i, r] += weights[b] * points[i, b, r]
    return out


@njit(cache=True, nogil=True)
def _com_jacobian_kernel(weights, prismatic, particles, axes, origins):  # pragma: no cover (jit)
    """(N, 3, n) array: per sample and joint ``j``, with ``w[j, b]`` the mass of body ``b``
    over the arm's if joint ``j`` moves it (else 0), ``W_j = Σ_b w[j, b]``:
    ``a_j × (Σ_b w[j, b] c_b − W_j o_j)`` (revolute) or ``W_j a_j`` (prismatic)."""
    n_samples, n, n_b = particles.shape[0], weights.shape[0], weights.shape[1]
    out = np.empty((n_samples, 3, n))
    for i in range(n_samples):
        for j in range(n):
            total = mx = my = mz = 0.0
            for b in range(n_b):
                w = weights[j, b]
                if w != 0.0:
                    total += w
                    mx += w * particles[i, b, 0]
                    my += w * particles[i, b, 1]
                    mz += w * particles[i, b, 2]
            ax, ay, az = axes[i, j, 0], axes[i, j, 1], axes[i, j, 2]
            if prismatic[j]:
                out[i, 0, j], out[i, 1, j], out[i, 2, j] = total * ax, total * ay, total * az
                continue
            rx = mx - total * origins[i, j, 0]
            ry = my - total * origins[i, j, 1]
            rz = mz - total * origins[i, j, 2]
            out[i, 0, j] = ay * rz - az * ry
            out[i, 1, j] = az * rx - ax * rz
            out[i, 2, j] = ax * ry - ay * rx
    return out


@njit(cache=True, nogil=True)
def _angular_momentum_kernel(qd, axes, rotations, ancestors, prismatic, body_joint,
                             inertia, rate):  # pragma: no cover (jit)
    """(N, 3) array ``Σ_b R_b I_b R_bᵀ (ω_b + ω̄_v)`` in O' axes: ``ω_b``, body ``b``'s rate
    relative to O', is ``Σ a_k q̇_k`` over the revolute joints ``k`` at or above its joint
    (``ancestors[j, k]``); body 0, the vehicle, has ``R = I`` and only the vehicle's rate
    ``ω̄_v`` (``rate``, (N, 3))."""
    n_samples, n = qd.shape
    out = np.zeros((n_samples, 3))
    w = np.empty(3)
    v = np.empty(3)
    for i in range(n_samples):
        for r in range(3):
            out[i, r] = inertia[0, r, 0] * rate[i, 0] + inertia[0, r, 1] * rate[i, 1] \
                + inertia[0, r, 2] * rate[i, 2]
        for b in range(1, body_joint.shape[0]):
            if inertia[b, 0, 0] == 0.0 and inertia[b, 1, 1] == 0.0 and inertia[b, 2, 2] == 0.0:
                continue  # a particle (a non-zero inertia has a non-zero diagonal)
            j = body_joint[b]
            w[0], w[1], w[2] = rate[i, 0], rate[i, 1], rate[i, 2]
            for k in range(n):
                if ancestors[j, k] and not prismatic[k]:
                    for r in range(3):
                        w[r] += axes[i, k, r] * qd[i, k]
            for c in range(3):  # v = I Rᵀ ω
                v[c] = 0.0
            for m in range(3):
                t = rotations[i, j, 0, m] * w[0] + rotations[i, j, 1, m] * w[1] \
                    + rotations[i, j, 2, m] * w[2]  # (Rᵀ ω)_m
                for c in range(3):
                    v[c] += inertia[b, c, m] * t
            for r in range(3):  # R v
                out[i, r] += (rotations[i, j, r, 0] * v[0] + rotations[i, j, r, 1] * v[1]
                              + rotations[i, j, r, 2] * v[2])
    return out


@dataclass(frozen=True)
class HeldJoint:
    """A URDF joint held at its posture (not a ballast joint) that carries load: what its
    effort needs (:doc:`/guide/limits`).

    Attributes
    ----------
    name : str
    parent : int
        The nearest ballast joint above it (its frame carries it), -1 for the vehicle (O').
    origin, axis : (3,) arrays
        The joint's origin [m] and unit axis in that frame.
    prismatic : bool
    mass : float
        [kg] of the links beyond it that no ballast joint beyond it moves.
    com : (3,) array
        Their centre of mass in the parent's frame [m].
    inertia : (3, 3) array
        Their inertia about that centre, in the parent's frame [kg m²].
    beyond : tuple of int
        The ballast joints beyond it (all their bodies load it).
    endpoint : bool
        The endpoint is beyond it (its external force loads it).
    effort_limit : float
        [N m] or [N]; inf where none, and for a passive joint.
    passive : str or None
        Why the joint belongs to the vehicle and its effort is not checked
        (``RobotModel.passive``); None for a held actuated joint.
    """

    name: str
    parent: int
    origin: np.ndarray
    axis: np.ndarray
    prismatic: bool
    mass: float
    com: np.ndarray
    inertia: np.ndarray
    beyond: tuple
    endpoint: bool
    effort_limit: float
    passive: str | None = None


@dataclass(frozen=True, eq=False)
class LinkFrame:
    """A link of the robot's description (a URDF's, or the one generated for particles),
    placed in the frame of the ballast joint that moves it: what ``/tf`` publishes.

    Attributes
    ----------
    name : str
    parent : str or None
        The link it hangs from in the description (None: the description's root).
    fixed : bool
        Its joint to ``parent`` is fixed (``/tf_static``); a movable joint, a ballast
        joint or one held at its posture, goes to ``/tf``.
    frame : int
        The nearest ballast joint above it, -1 for the vehicle (O').
    position : (3,) array
        Its origin in that joint's frame [m].
    rotation : (3, 3) array
        Its orientation in that frame.
    """

    name: str
    parent: str | None
    fixed: bool
    frame: int
    position: np.ndarray
    rotation: np.ndarray


@dataclass(frozen=True, eq=False)
class Kinematics:
    """Forward kinematics of a joint trajectory, in O'.

    Attributes
    ----------
    q : (N, n) array
        Joint values [rad] or [m].
    particles : (N, B, 3) array
        Every body's centre of mass [m]; body 0 is the vehicle.
    endpoint : (N, 3) array
        The endpoint [m].
    frames : tuple of three arrays, or None
        ``(joint_origins, joint_axes, rotations)``; None after a light pass
        (``RobotModel.forward(q, frames=False)``), which the properties below then
        complete with a full pass of ``model`` on first use.
    model : RobotModel or None
        Only for a light pass.
    """

    q: np.ndarray
    particles: np.ndarray
    endpoint: np.ndarray
    frames: tuple | None = field(default=None, repr=False)
    model: RobotModel | None = field(default=None, repr=False)

    def __reduce__(self):  # a held posture (broadcast views) pickles as its one sample
        frames = None if self.frames is None else tuple(map(_compact, self.frames))
        return (_kinematics, (_compact(self.q), _compact(self.particles),
                              _compact(self.endpoint), frames, self.model))

    def _frames(self) -> tuple:
        if self.frames is None:
            object.__setattr__(self, "frames", self.model.forward(self.q).frames)
        return self.frames

    @property
    def joint_origins(self) -> np.ndarray:
        """(N, n, 3) array: a point on each joint's axis [m]."""
        return self._frames()[0]

    @property
    def joint_axes(self) -> np.ndarray:
        """(N, n, 3) array: each joint's unit axis."""
        return self._frames()[1]

    @property
    def rotations(self) -> np.ndarray:
        """(N, n, 3, 3) array: each joint frame's orientation in O'."""
        return self._frames()[2]


def _compact(a: np.ndarray):
    """An array, or ``(its first row, length)`` if it repeats one row (a stride-0 view)."""
    if a.ndim and a.shape[0] > 1 and a.strides[0] == 0:
        return (np.ascontiguousarray(a[:1]), a.shape[0])
    return a


def _expand(a):
    if isinstance(a, tuple):
        row, n = a
        return np.broadcast_to(row, (n, *row.shape[1:]))
    return a


def _kinematics(q, particles, endpoint, frames, model) -> Kinematics:
    return Kinematics(_expand(q), _expand(particles), _expand(endpoint),
                      None if frames is None else tuple(map(_expand, frames)), model)


@dataclass(frozen=True, eq=False)
class RobotModel:
    """A vehicle with ballast joints carrying rigid bodies (read-only; built once).

    Attributes
    ----------
    joint_names : tuple of str
        The ballast joints, in the scenario's order.
    parent : (n,) int array
        Parent joint of each joint, -1 for O' (any order: the tree is walked parents first).
    placement_rotation : (n, 3, 3) array
        Fixed rotation of each joint frame in its parent's frame.
    placement_position : (n, 3) array
        Fixed position of each joint frame in its parent's frame [m].
    axis : (n, 3) array
        Unit joint axis in the joint's own frame.
    prismatic : (n,) bool array
        True for a prismatic joint [m], False for a revolute one [rad].
    limits : (n, 2) array
        Lower and upper joint limits [rad] or [m].
    q0 : (n,) array
        Initial posture [rad] or [m].
    body_joint : (B,) int array
        The joint each body is attached to; -1 (body 0 only) for the vehicle.
    body_mass : (B,) array
        [kg]
    body_com : (B, 3) array
        Centre of mass in the joint's frame (O' for the vehicle) [m].
    body_inertia : (B, 3, 3) array
        Inertia about the centre of mass, in the joint's frame [kg m²].
    body_names : tuple of str
    endpoint_joint : int
        The joint that carries the endpoint (-1: fixed to the vehicle).
    endpoint_offset : (3,) array
        The endpoint in that joint's frame [m].
    endpoint_rotation : (3, 3) array
        The endpoint frame's orientation in that joint's frame (a URDF link's).
    support : (K, 2) array
        Wheel contacts in O' [m]; their convex hull is the stable region.
    form : str
        ``"particles"`` or ``"urdf"``.
    posture : dict
        Every joint's initial value in SI units (the summary's ``posture``).
    speed_limit, accel_limit, effort_limit : (n,) arrays
        Each ballast joint's limits [rad/s, rad/s², N m] or [m/s, m/s², N]; inf where none.
    held : tuple of HeldJoint
        A URDF's joints held at their posture that carry load (their efforts, :doc:`/guide/limits`).
    passive : dict
        A URDF's passive joints, name → reason (``"moves a ground contact"`` or
        ``"scenario"``): the vehicle's wheels, casters and suspension, no effort, speed or
        acceleration check applies to them (:mod:`ballast.model.passive`).
    links : tuple of LinkFrame
        Every link of the robot's description, for ``/tf`` (:doc:`/guide/bags`).
    geometry : tuple of GeometryPart
        The collision shapes (:doc:`/guide/collisions`, :mod:`ballast.model.geometry`).
    """

    joint_names: tuple[str, ...]
    parent: np.ndarray
    placement_rotation: np.ndarray
    placement_position: np.ndarray
    axis: np.ndarray
    prismatic: np.ndarray
    limits: np.ndarray
    q0: np.ndarray
    body_joint: np.ndarray
    body_mass: np.ndarray
    body_com: np.ndarray
    body_inertia: np.ndarray
    body_names: tuple[str, ...]
    endpoint_joint: int
    endpoint_offset: np.ndarray
    support: np.ndarray
    form: str = "particles"
    posture: dict = field(default_factory=dict)
    endpoint_rotation: np.ndarray = field(default_factory=lambda: np.eye(3))
    speed_limit: np.ndarray | None = None
    accel_limit: np.ndarray | None = None
    effort_limit: np.ndarray | None = None
    held: tuple = ()
    passive: dict = field(default_factory=dict)
    links: tuple = ()
    geometry: tuple = ()

    def __post_init__(self) -> None:
        n = len(self.joint_names)
        for name in ("speed_limit", "accel_limit", "effort_limit"):
            if getattr(self, name) is None:
                object.__setattr__(self, name, np.full(n, np.inf))
        assert self.body_joint[0] == -1 and np.all(self.body_joint[1:] >= 0), "body 0 is the vehicle"
        order: list[int] = []  # joints with their parents first
        while len(order) < n:
            ready = [j for j in range(n) if j not in order
                     and (self.parent[j] < 0 or self.parent[j] in order)]
            assert ready, "the joints form a tree"
            order += ready
        for arr in (self.parent, self.placement_rotation, self.placement_position, self.axis,
                    self.prismatic, self.limits, self.q0, self.body_joint, self.body_mass,
                    self.body_com, self.body_inertia, self.endpoint_offset, self.support,
                    self.endpoint_rotation, self.speed_limit, self.accel_limit,
                    self.effort_limit):
            arr.flags.writeable = False
        # moves[j, b]: joint j moves body b (b hangs from j or from one of its descendants)
        ancestors = np.zeros((n, n), dtype=bool)  # ancestors[j, k]: k is j or above j
        for j in order:
            ancestors[j, j] = True
            if self.parent[j] >= 0:
                ancestors[j] |= ancestors[self.parent[j]]
        moves = np.zeros((n, len(self.body_mass)), dtype=bool)
        moves[:, 1:] = ancestors[self.body_joint[1:]].T
        object.__setattr__(self, "_moves", moves)
        object.__setattr__(self, "_ancestors", ancestors)
        # the joints that move the endpoint
        object.__setattr__(self, "_moves_endpoint", ancestors[self.endpoint_joint].copy()
                           if self.endpoint_joint >= 0 else np.zeros(n, dtype=bool))
        # per joint, the arm's mass fraction of each body it moves; per body, of the arm
        arm = self.body_mass[1:].sum()
        object.__setattr__(self, "_moved_weights", moves * self.body_mass[None, :] / arm)
        weights = self.body_mass / arm
        weights[0] = 0.0  # the vehicle is not part of the moving mass
        object.__setattr__(self, "_arm_weights", weights)
        # Rodrigues' terms after each placement, P Rot(a, q) = P + sin q P K + (1 − cos q) P K²
        kx = np.array([_cross_matrix(a) for a in self.axis]).reshape(n, 3, 3)
        rot = np.ascontiguousarray(self.placement_rotation, dtype=float)
        basis = np.stack([rot, rot @ kx, rot @ kx @ kx], axis=1)  # (n, 3, 3, 3)
        object.__setattr__(self, "_kernel_model", (  # _forward_kernel's model arguments
            np.array(order, dtype=np.int64), self.parent.astype(np.int64),
            np.ascontiguousarray(self.placement_position, dtype=float), rot,
            np.einsum("jrc,jc->jr", rot, self.axis).reshape(n, 3), basis,
            self.prismatic.astype(np.bool_), self.body_joint.astype(np.int64),
            np.ascontiguousarray(self.body_com, dtype=float), int(self.endpoint_joint),
            np.ascontiguousarray(self.endpoint_offset, dtype=float)))

    # -- masses -------------------------------------------------------------------------
    @property
    def n_joints(self) -> int:
        return len(self.joint_names)

    @property
    def masses(self) -> np.ndarray:
        """(B,) array: body masses [kg], the vehicle first."""
        return self.body_mass

    @property
    def total_mass(self) -> float:
        """M [kg]."""
        return float(self.body_mass.sum())

    @property
    def arm_mass(self) -> float:
        """m_a [kg]: every body the ballast joints move."""
        return float(self.body_mass[1:].sum())

    @property
    def vehicle_mass(self) -> float:
        """[kg] the bodies no ballast joint moves."""
        return float(self.body_mass[0])

    @property
    def vehicle_com(self) -> np.ndarray:
        """(3,) array: their centre of mass in O' [m]."""
        return self.body_com[0]

    @property
    def has_inertia(self) -> bool:
        """Whether any body has rotational inertia (False for particles)."""
        return bool(np.abs(self.body_inertia).max() > 0.0)

    # -- kinematics ---------------------------------------------------------------------
    def forward(self, q: np.ndarray, frames: bool = True) -> Kinematics:
        """Forward kinematics of a whole trajectory at once (:func:`_forward_kernel`).

        Parameters
        ----------
        q : (N, n) array
            Joint values [rad] or [m].
        frames : bool
            False: a light pass that keeps only the bodies and the endpoint (the joint
            frames are computed again if asked for): for callers that need the ZMP only.

        Returns
        -------
        Kinematics
        """
        q = np.require(q, np.float64, ("C", "W"))  # one compiled signature (q0 is read-only)
        n_samples, n = q.shape[0], self.n_joints
        particles = np.empty((n_samples, len(self.body_mass), 3))
        endpoint = np.empty((n_samples, 3))
        rows = n_samples if frames else 0
        kept = (np.empty((rows, n, 3)), np.empty((rows, n, 3)), np.empty((rows, n, 3, 3)))
        _forward_kernel(q, *self._kernel_model, particles, endpoint, *kept)
        if frames:
            return Kinematics(q, particles, endpoint, kept)
        return Kinematics(q, particles, endpoint, None, self)

    def frozen(self, n_samples: int = 1) -> Kinematics:
        """Forward kinematics of the initial posture held for ``n_samples`` (read-only views)."""
        one = self.forward(self.q0[None, :])
        if n_samples == 1:
            return one

        def held(a: np.ndarray) -> np.ndarray:
            return np.broadcast_to(a, (n_samples, *a.shape[1:]))

        return Kinematics(held(one.q), held(one.particles), held(one.endpoint),
                          tuple(held(a) for a in one.frames))

    def link_poses(self, kin: Kinematics) -> tuple[np.ndarray, np.ndarray]:
        """Every link of :attr:`links` in O' along a trajectory.

        Returns
        -------
        position : (N, L, 3) array
            [m]
        rotation : (N, L, 3, 3) array
        """
        n_samples = kin.q.shape[0]
        frame = np.array([link.frame for link in self.links], dtype=int)
        offset = np.array([link.position for link in self.links], dtype=float).reshape(-1, 3)
        turn = np.array([link.rotation for link in self.links], dtype=float).reshape(-1, 3, 3)
        on_joint = frame >= 0
        origin = np.zeros((n_samples, len(frame), 3))
        rot = np.broadcast_to(np.eye(3), (n_samples, len(frame), 3, 3)).copy()
        if np.any(on_joint):
            origin[:, on_joint] = kin.joint_origins[:, frame[on_joint]]
            rot[:, on_joint] = kin.rotations[:, frame[on_joint]]
        position = origin + np.einsum("nlrc,lc->nlr", rot, offset)
        return position, rot @ turn

    def com(self, q: np.ndarray) -> np.ndarray:
        """(N, 3) array: the whole robot's centre of mass in O' [m] for joint values (N, n)."""
        p = self.forward(q).particles
        return np.einsum("p,npk->nk", self.body_mass, p) / self.total_mass

    def arm_com(self, kin: Kinematics) -> np.ndarray:
        """(N, 3) array: centre of mass of the moving bodies [m]."""
        return _weighted_mean(kin.particles, self._arm_weights)

    def arm_com_jacobian(self, kin: Kinematics) -> np.ndarray:
        """Jacobian of the moving bodies' centre of mass with respect to the joints.

        Column ``j`` is ``a_j × (c_j − o_j) M_j / m_a`` for a revolute joint and
        ``a_j M_j / m_a`` for a prismatic one, with ``M_j`` and ``c_j`` the mass and
        centre of mass of every body joint ``j`` moves.

        Returns
        -------
        (N, 3, n) array
            [m/rad] or [m/m]
        """
        return _com_jacobian_kernel(self._moved_weights, self.prismatic,
                                    kin.particles, kin.joint_axes, kin.joint_origins)

    def endpoint_jacobian(self, kin: Kinematics) -> np.ndarray:
        """Jacobian of the endpoint's position and of its orientation (rotation vector rate)
        with respect to the joints.

        Returns
        -------
        (N, 6, n) array
            Rows 0–2: ``a_k × (p − o_k)`` (revolute) or ``a_k`` (prismatic) [m/rad, m/m];
            rows 3–5: ``a_k`` (revolute) or 0 [rad/rad]; columns of joints that do not move
            the endpoint are 0.
        """
        n_samples = kin.q.shape[0]
        linear = self.point_jacobian(kin, np.arange(n_samples),
                                     np.full(n_samples, self.endpoint_joint), kin.endpoint)
        angular = kin.joint_axes * ((~self.prismatic) & self._moves_endpoint)[None, :, None]
        return np.concatenate([linear, np.swapaxes(angular, 1, 2)], axis=1)

    def point_jacobian(self, kin: Kinematics, sample: np.ndarray, frame: np.ndarray,
                       point: np.ndarray) -> np.ndarray:
        """Jacobian of points fixed to joint frames, at given samples.

        Parameters
        ----------
        kin : Kinematics
        sample : (M,) int array
            The sample of each point.
        frame : (M,) int array
            The joint whose frame carries it (-1 or less: fixed to O', a zero row).
        point : (M, 3) array
            Where it is in O' [m].

        Returns
        -------
        (M, 3, n) array
            Column ``k``: ``a_k × (p − o_k)`` (revolute) or ``a_k`` (prismatic) [m/rad,
            m/m] where joint ``k`` moves the frame, else 0.
        """
        axes, origins = kin.joint_axes[sample], kin.joint_origins[sample]  # (M, n, 3)
        moves = np.zeros((len(frame), self.n_joints), dtype=bool)
        on = frame >= 0
        moves[on] = self._ancestors[frame[on]]
        linear = np.where(self.prismatic[None, :, None], axes,
                          cross(axes, point[:, None, :] - origins))
        return np.swapaxes(linear * moves[:, :, None], 1, 2)

    def endpoint_orientation(self, kin: Kinematics) -> np.ndarray:
        """(N, 3, 3) array: the endpoint frame's orientation in O'."""
        if self.endpoint_joint < 0:
            return np.broadcast_to(self.endpoint_rotation, (kin.q.shape[0], 3, 3))
        rot = kin.rotations[:, self.endpoint_joint]
        return (rot.reshape(-1, 3) @ self.endpoint_rotation).reshape(-1, 3, 3)

    def angular_momentum_matrix(self, kin: Kinematics) -> np.ndarray:
        """H (N, 3, n) with ``L = H q̇``: the bodies' angular momentum about their own centres
        of mass per joint rate, on a vehicle at rest [kg m²/rad] (zero for prismatic joints).

        .. math:: H_{:, k} = \\sum_{b \\text{ moved by } k} R_b I_b R_b^T a_k
        """
        n_samples, n = kin.q.shape[0], self.n_joints
        h = np.zeros((n_samples, 3, n))
        for b in range(1, len(self.body_mass)):
            inertia = self.body_inertia[b]
            if not np.any(inertia):
                continue
            rot = kin.rotations[:, self.body_joint[b]]
            world = rot @ inertia @ np.swapaxes(rot, 1, 2)  # (N, 3, 3) in O' axes
            cols = self._moves[:, b] & ~self.prismatic
            h[:, :, cols] += world @ np.swapaxes(kin.joint_axes[:, cols], 1, 2)
        return h

    def angular_momentum(self, kin: Kinematics, dt: float, vehicle_rate: np.ndarray
                         ) -> np.ndarray | None:
        """Σ of every body's angular momentum about its own centre of mass, in O' axes.

        .. math:: L = \\sum_b R_b I_b R_b^T (\\omega_b + \\bar\\omega_v)

        with ``ω_b`` the angular velocity of body ``b`` relative to O' (from the joint
        rates, central differences of ``q``) and ``ω̄_v`` the vehicle's own angular velocity
        in O' axes (on level ground ``(0, 0, ψ̇)``; on terrain it pitches and rolls too).

        Parameters
        ----------
        kin : Kinematics
            Of a trajectory sampled at ``dt`` [s].
        dt : float
        vehicle_rate : (N, 3) array
            ``ω̄_v`` [rad/s] (:attr:`ballast.motion.VehicleMotion.angular_velocity`).

        Returns
        -------
        (N, 3) array or None
            [kg m²/s]; None when no body has inertia (particles).
        """
        if not self.has_inertia:
            return None
        n_samples = kin.q.shape[0]
        rate = np.ascontiguousarray(vehicle_rate, dtype=float).reshape(-1, 3)
        if kin.q.strides[0] == 0:  # a held posture (``frozen``): only the vehicle turns it
            one = Kinematics(np.array(kin.q[:1]), np.array(kin.particles[:1]),
                             np.array(kin.endpoint[:1]),
                             tuple(np.array(a[:1]) for a in kin._frames()))
            locked = np.column_stack([self.angular_momentum(one, dt, np.eye(3)[k:k + 1])[0]
                                      for k in range(3)])  # (3, 3): L per rad/s about x, y, z
            return rate @ locked.T
        qd = np.gradient(kin.q, dt, axis=0) if n_samples > 2 else np.zeros_like(kin.q)
        return _angular_momentum_kernel(qd, kin.joint_axes, kin.rotations, self._ancestors,
                                        self.prismatic, self.body_joint, self.body_inertia,
                                        rate)

    def safety_room(self, safety_room: float | None, disturbance_accel: float | None) -> float:
        """Safety room r [m] (:doc:`/explanation/how-it-works`).

        Either given, or ``r = a_d Σ m_i z_i / (M g)``: the quasi-static ZMP shift of a
        disturbance that accelerates the robot horizontally by ``a_d`` [m/s²], at the
        initial posture. With neither, the paper's 0.1 m.
        """
        if safety_room is not None:
            return float(safety_room)
        if disturbance_accel is None:
            return 0.1
        z = self.frozen().particles[0, :, 2]
        return float(disturbance_accel * (self.body_mass @ z) / (self.total_mass * G))
