"""The robot as it looks, for the report's 3D view: triangle meshes rigid in the frames
that ballast's kinematics poses.

- URDF robots: each link's ``<visual>`` meshes (STL, DAE, OBJ, read with ``trimesh``;
  DAE needs ``pycollada``) and primitives (box, cylinder, sphere), decimated
  (``fast-simplification``) to a face budget so that the page stays small. Where a
  link's visual cannot be read its ``<collision>`` shapes are used.
- Particle robots: a sphere per body sized by its mass (a density of 1000 kg/m³) and a
  cylinder along each link, from a joint to the next.

A part hangs from a :attr:`RobotModel.links` entry (URDF) or from a joint frame
(particles, ``-1`` the vehicle); :func:`pose_parts` places every part's vertices along a
trajectory. Where no part can be built (trimesh missing, nothing readable),
:func:`robot_parts` returns an empty list and the page draws sticks.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass

import numpy as np

__all__ = ["Part", "pose_parts", "robot_parts"]

DENSITY = 1000.0  # [kg/m³] of a particle's sphere
MOVING_FACES = 3000  # faces at most of the parts that move with the arm (sent every frame)
STATIC_FACES = 8000  # faces at most of the parts on the vehicle (sent once)
MIN_FACES = 24  # a part keeps at least this many faces when decimated


@dataclass(frozen=True)
class Part:
    """A rigid triangle mesh.

    Attributes
    ----------
    frame : int
        URDF: index into ``model.links``; particles: joint index (-1: the vehicle).
    vertices : (V, 3) array
        [m] in that frame.
    faces : (F, 3) int array
    color : str
        CSS colour.
    moving : bool
        It moves with the ballast joints (else it is fixed on the vehicle, in O').
    """

    frame: int
    vertices: np.ndarray
    faces: np.ndarray
    color: str
    moving: bool


def _trimesh():
    try:
        import trimesh
    except ImportError:
        return None
    return trimesh


def _rpy(rpy) -> np.ndarray:
    """URDF's roll-pitch-yaw: R = Rz(y) Ry(p) Rx(r)."""
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = (math.cos(r), math.sin(r), math.cos(p), math.sin(p),
                              math.cos(y), math.sin(y))
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def _numbers(text: str | None, default) -> list[float]:
    return [float(v) for v in text.split()] if text else list(default)


def _color(element, materials: dict) -> str:
    mat = element.find("material")
    rgba = None
    if mat is not None:
        c = mat.find("color")
        rgba = _numbers(c.get("rgba"), ()) if c is not None else materials.get(mat.get("name"))
    if not rgba or len(rgba) < 3:
        return "#9aa5b1"
    return "#" + "".join(f"{int(255 * min(max(v, 0.0), 1.0)):02x}" for v in rgba[:3])


def _geometry(trimesh, element, base_dir):
    """The mesh of a ``<visual>`` or ``<collision>``'s geometry, in its link's frame."""
    from ..model.packages import resolve_uri

    origin = element.find("origin")
    xyz = _numbers(origin.get("xyz") if origin is not None else None, (0, 0, 0))
    rpy = _numbers(origin.get("rpy") if origin is not None else None, (0, 0, 0))
    geom = element.find("geometry")
    if geom is None or len(geom) == 0:
        return None
    shape = geom[0]
    if shape.tag == "mesh":
        mesh = trimesh.load(resolve_uri(shape.get("filename"), base_dir), force="mesh")
        if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
            raise ValueError("no triangles")
        mesh.apply_scale(_numbers(shape.get("scale"), (1, 1, 1)))
    elif shape.tag == "box":
        mesh = trimesh.creation.box(extents=_numbers(shape.get("size"), ()))
    elif shape.tag == "cylinder":
        mesh = trimesh.creation.cylinder(radius=float(shape.get("radius")),
                                         height=float(shape.get("length")), sections=16)
    elif shape.tag == "sphere":
        mesh = trimesh.creation.icosphere(subdivisions=2, radius=float(shape.get("radius")))
    else:
        return None
    transform = np.eye(4)
    transform[:3, :3], transform[:3, 3] = _rpy(rpy), xyz
    mesh.apply_transform(transform)
    return mesh


def _urdf_parts(trimesh, model, urdf_path) -> list[tuple[int, object, str, bool]]:
    root = ET.parse(urdf_path).getroot()
    materials = {}
    for mat in root.findall("material"):
        c = mat.find("color")
        if c is not None and mat.get("name"):
            materials[mat.get("name")] = _numbers(c.get("rgba"), ())
    links = {link.get("name"): link for link in root.findall("link")}
    parts = []
    for index, frame in enumerate(model.links):
        link = links.get(frame.name)
        if link is None:
            continue
        for kind in ("visual", "collision"):  # the collision shapes where a visual fails
            meshes = []
            try:
                for element in link.findall(kind):
                    mesh = _geometry(trimesh, element, urdf_path.parent)
                    if mesh is not None:
                        meshes.append((mesh, _color(element, materials)))
            except Exception:  # noqa: BLE001 - any unreadable file: the next kind of shape
                continue
            if meshes:
                parts += [(index, mesh, color, frame.frame >= 0) for mesh, color in meshes]
                break
    return parts


def _particle_parts(trimesh, model) -> list[tuple[int, object, str, bool]]:
    parts = []
    for b in range(1, len(model.body_mass)):
        mass = float(model.body_mass[b])
        if mass <= 0.0:
            continue
        radius = (3.0 * mass / (4.0 * math.pi * DENSITY)) ** (1.0 / 3.0)
        sphere = trimesh.creation.icosphere(subdivisions=2, radius=radius)
        sphere.apply_translation(model.body_com[b])
        parts.append((int(model.body_joint[b]), sphere, "#4c78a8", True))
    ends = [(j, np.asarray(model.placement_position[c], dtype=float))
            for c in range(model.n_joints) for j in [int(model.parent[c])] if j >= 0]
    if model.endpoint_joint >= 0:
        ends.append((int(model.endpoint_joint), np.asarray(model.endpoint_offset, dtype=float)))
    for j, end in ends:
        length = float(np.linalg.norm(end))
        if length < 1e-6:
            continue
        rod = trimesh.creation.cylinder(radius=0.02, segment=[np.zeros(3), end], sections=12)
        parts.append((j, rod, "#7f7f7f", True))
    lo, hi = model.support.min(axis=0), model.support.max(axis=0)  # the vehicle, a slab
    height = float(min(max(2.0 * model.vehicle_com[2], 0.1), 0.6))
    slab = trimesh.creation.box(extents=[*(0.9 * (hi - lo)), height - 0.04])
    slab.apply_translation([*(0.5 * (hi + lo)), 0.04 + (height - 0.04) / 2])
    parts.append((-1, slab, "#c7c7c7", False))
    for c in range(model.n_joints):  # the column from the vehicle to the first joint
        if model.parent[c] < 0 and np.linalg.norm(model.placement_position[c][:2]) < 1.0:
            top = np.asarray(model.placement_position[c], dtype=float)
            rod = trimesh.creation.cylinder(radius=0.03, segment=[top * [1, 1, 0], top],
                                            sections=12)
            parts.append((-1, rod, "#7f7f7f", False))
    return parts


def _decimate(mesh, faces: int):
    """``mesh`` with about ``faces`` faces: quadric decimation, again while it stops short
    (an open or non-manifold mesh stalls at 1.5–2× the count asked for); where it stalls
    above twice the count, the mesh's convex hull, decimated (a link's outline)."""
    for attempt in range(5):
        if len(mesh.faces) <= 1.2 * faces:
            break
        try:
            smaller = mesh.simplify_quadric_decimation(face_count=faces, aggression=7)
        except Exception:  # noqa: BLE001 - fast-simplification missing: keep the mesh whole
            break
        if len(smaller.faces) >= len(mesh.faces) or (attempt >= 1 and len(smaller.faces)
                                                      > 2 * faces):
            try:
                mesh = mesh.convex_hull
            except Exception:  # noqa: BLE001 - a flat or degenerate mesh: keep what it is
                break
            continue
        mesh = smaller
    return mesh


def robot_parts(model, urdf_path=None) -> list[Part]:
    """The robot's parts, decimated to :data:`MOVING_FACES` and :data:`STATIC_FACES`.

    Parameters
    ----------
    model : RobotModel
    urdf_path : Path, optional
        The URDF of a URDF robot (its visuals); None for a particle robot.
    """
    trimesh = _trimesh()
    if trimesh is None:
        return []
    raw = _urdf_parts(trimesh, model, urdf_path) if urdf_path is not None else \
        _particle_parts(trimesh, model)
    out = []
    for moving, budget in ((True, MOVING_FACES), (False, STATIC_FACES)):
        group = [p for p in raw if p[3] == moving]
        total = sum(len(p[1].faces) for p in group)
        for frame, mesh, color, _ in group:
            share = max(MIN_FACES, int(budget * len(mesh.faces) / max(total, 1)))
            mesh = _decimate(mesh, share)
            mesh.merge_vertices()  # shared corners: each vertex sent once per frame
            out.append(Part(frame, np.asarray(mesh.vertices, dtype=float),
                            np.asarray(mesh.faces, dtype=np.int64), color, moving))
    return out


def pose_parts(model, kin, parts: list[Part], urdf: bool) -> np.ndarray:
    """(N, V, 3) array: every part's vertices in O' along a trajectory, concatenated in the
    order of ``parts`` [m].

    Parameters
    ----------
    kin : Kinematics
        At N samples.
    urdf : bool
        The parts hang from ``model.links`` (True) or from joint frames (False).
    """
    n = kin.q.shape[0]
    if urdf:
        position, rotation = model.link_poses(kin)
    else:
        position = np.concatenate([np.zeros((n, 1, 3)), kin.joint_origins], axis=1)
        rotation = np.concatenate([np.broadcast_to(np.eye(3), (n, 1, 3, 3)), kin.rotations],
                                  axis=1)
    out = []
    for part in parts:
        k = part.frame if urdf else part.frame + 1
        out.append(position[:, k, None, :] + np.einsum("nrc,vc->nvr", rotation[:, k],
                                                       part.vertices))
    return np.concatenate(out, axis=1) if out else np.zeros((n, 0, 3))
