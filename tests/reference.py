"""An independent re-computation of a plan's physics, for tests.

It shares no code with ballast: kinematics from scipy's Rotation, accelerations
from ``np.gradient`` twice, and eqs. 1–3 written out again. It reads only the
scenario's TOML text and plan.csv's columns.
"""

from __future__ import annotations

import tomllib

import numpy as np
from scipy.spatial.transform import Rotation

G = 9.80665  # [m/s²]


def particles_vehicle(scenario: dict, q: np.ndarray):
    """Masses (P,) and particle positions (N, P, 3) in O' for joint angles (N, n) [rad]."""
    n = q.shape[0]
    origin = np.tile(np.asarray(scenario["arm"]["base"], float), (n, 1))
    rot = Rotation.identity(n)
    masses = [scenario["vehicle"]["mass"]]
    pts = [np.tile(np.asarray(scenario["vehicle"]["com"], float), (n, 1))]
    for j, joint in enumerate(scenario["arm"]["joints"]):
        axis = np.asarray(joint["axis"], float)
        axis /= np.linalg.norm(axis)
        rot = rot * Rotation.from_rotvec(q[:, j : j + 1] * axis)
        pts.append(origin + rot.apply(np.asarray(joint["com"], float)))
        masses.append(joint["mass"])
        origin = origin + rot.apply(np.asarray(joint["link"], float))
    pts.append(origin)
    masses.append(scenario.get("payload", {}).get("mass", 0.0))
    return np.asarray(masses, float), np.stack(pts, axis=1)


def zmp_from_columns(scenario_toml: str, cols: dict[str, np.ndarray], stencil: str = "gradient"):
    """Endpoint (N, 3) and ZMP (N, 2) in O', recomputed from plan.csv columns.

    ``stencil``: "gradient" takes ``np.gradient`` twice (a 5-point-wide stencil, one-sided
    at the ends); "central" the 3-point ``(p[i+1] - 2 p[i] + p[i-1]) / dt**2`` (ends copied).
    On a motion with jerk steps the two differ by about ``dt**2 * d4p / 4``.
    """
    sc = tomllib.loads(scenario_toml)
    names = [j["name"] for j in sc["arm"]["joints"]]
    q = np.column_stack([cols[f"q_{n}"] for n in names])
    masses, p_bar = particles_vehicle(sc, q)
    yaw = cols["yaw"]
    n, n_p = p_bar.shape[:2]
    if "pitch" in cols:  # SPEC §18: O' on the support plane, R = Rz Ry Rx
        return p_bar[:, -1], _zmp_on_plane(masses, p_bar, cols, stencil)
    world_rot = Rotation.from_euler("z", yaw[:, None])
    p = np.stack([world_rot.apply(p_bar[:, i]) for i in range(n_p)], axis=1)
    p[..., 0] += cols["x"][:, None]
    p[..., 1] += cols["y"][:, None]
    t = cols["t"]
    if stencil == "gradient":
        acc = np.gradient(np.gradient(p, t, axis=0), t, axis=0)
    else:
        acc = np.empty_like(p)
        acc[1:-1] = (p[2:] - 2 * p[1:-1] + p[:-2]) / np.diff(t)[:-1, None, None] ** 2
        acc[0], acc[-1] = acc[1], acc[-2]
    fz = masses * (acc[..., 2] + G)
    num_x = (fz * p[..., 0] - masses * acc[..., 0] * p[..., 2]).sum(1)
    num_y = (fz * p[..., 1] - masses * acc[..., 1] * p[..., 2]).sum(1)
    den = fz.sum(1)
    if "f_x" in cols:  # an endpoint force f, moment τ (world) at the endpoint, SPEC §3
        e = p[:, -1]
        f = np.column_stack([cols["f_x"], cols["f_y"], cols["f_z"]])
        tau = np.column_stack([cols["tau_x"], cols["tau_y"], cols["tau_z"]])
        num_x = num_x - e[:, 0] * f[:, 2] + e[:, 2] * f[:, 0] + tau[:, 1]
        num_y = num_y - e[:, 1] * f[:, 2] + e[:, 2] * f[:, 1] - tau[:, 0]
        den = den - f[:, 2]
    zx, zy = num_x / den, num_y / den
    d = np.column_stack([zx - cols["x"], zy - cols["y"], np.zeros(n)])
    zmp_bar = world_rot.inv().apply(d)[:, :2]
    return p_bar[:, -1], zmp_bar


def _accelerations(p: np.ndarray, t: np.ndarray, stencil: str) -> np.ndarray:
    if stencil == "gradient":
        return np.gradient(np.gradient(p, t, axis=0), t, axis=0)
    acc = np.empty_like(p)
    acc[1:-1] = (p[2:] - 2 * p[1:-1] + p[:-2]) / np.diff(t)[:-1, None, None] ** 2
    acc[0], acc[-1] = acc[1], acc[-2]
    return acc


def _zmp_on_plane(masses, p_bar, cols, stencil):
    """The ZMP (N, 2) in O' on a tilted support plane: world positions o + R p̄ with
    R = Rz(yaw) Ry(pitch) Rx(roll) from scipy, o = (x, y, ground_z); the ground's force
    F = Σ m (p̈ + g ẑ) − f and moment about o, M = Σ m (p − o) × (p̈ + g ẑ) − (p_e − o) × f − τ;
    the point o + u e1 + v e2 where M has no part in the plane: u = −e2·M / n·F,
    v = e1·M / n·F."""
    rot = Rotation.from_euler("ZYX", np.column_stack([cols["yaw"], cols["pitch"], cols["roll"]]))
    o = np.column_stack([cols["x"], cols["y"], cols["ground_z"]])
    n_p = p_bar.shape[1]
    p = np.stack([rot.apply(p_bar[:, i]) for i in range(n_p)], axis=1) + o[:, None, :]
    a = _accelerations(p, cols["t"], stencil)
    a[..., 2] += G
    f_i = masses[None, :, None] * a
    force = f_i.sum(axis=1)
    moment = np.cross(p - o[:, None, :], f_i).sum(axis=1)
    if "f_x" in cols:
        f = np.column_stack([cols["f_x"], cols["f_y"], cols["f_z"]])
        tau = np.column_stack([cols["tau_x"], cols["tau_y"], cols["tau_z"]])
        moment = moment - np.cross(p[:, -1] - o, f) - tau
        force = force - f
    axes = rot.as_matrix()
    e1, e2, nrm = axes[:, :, 0], axes[:, :, 1], axes[:, :, 2]
    den = np.einsum("ni,ni->n", nrm, force)
    return np.column_stack([-np.einsum("ni,ni->n", e2, moment) / den,
                            np.einsum("ni,ni->n", e1, moment) / den])
