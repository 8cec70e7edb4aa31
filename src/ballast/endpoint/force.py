"""The endpoint's force (:doc:`/guide/forces`; the general ZMP of :doc:`/explanation/how-it-works`).

``[force]`` gives what the environment exerts ON the robot at its endpoint: a force
``f`` [N] and a moment ``τ`` [N m], constant or a time series, in one of three frames:

- ``world``: O-XYZ (a cart's rolling resistance along a corridor, say);
- ``vehicle``: O', turning with the vehicle's heading;
- ``endpoint``: the endpoint link's frame, turning with the hand.

A time series (``t, fx, fy, fz[, tx, ty, tz]``) counts ``t`` from the start of the motion
(the vehicle's at levels 1–2, the endpoint's at level 3) and is held at its ends; between
its samples it is interpolated linearly (the force enters the ZMP algebraically, never
differentiated, so a step stays a step).

With the endpoint at ``p_e`` in the world, the ZMP's numerator gains
``(−x_e f_z + z_e f_x + τ_y, −y_e f_z + z_e f_y − τ_x)`` and its denominator ``−f_z``
(:mod:`ballast.stability.zmp`): :func:`zmp_terms`.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..motion.trajectory import read_time_series

__all__ = ["EndpointForce", "FORCE_COLUMNS", "build_force", "read_force_file", "zmp_terms"]

FORCE_COLUMNS = ("t", "fx", "fy", "fz")
MOMENT_COLUMNS = ("tx", "ty", "tz")


def read_force_file(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """Read and check a force file: ``t`` (M,) [s] and ``f, τ`` (M, 6) [N, N m].

    The moment columns ``tx, ty, tz`` are optional, all three or none.

    Raises
    ------
    ValueError
        One line saying what is wrong with the file.
    """
    path = Path(path)
    header: list[str] = []
    if path.is_file():
        try:
            with path.open(newline="") as fh:
                header = [h.strip() for h in next(csv.reader(fh), [])]
        except (OSError, UnicodeDecodeError):
            header = []
    given = [c for c in MOMENT_COLUMNS if c in header]
    if given and len(given) < 3:
        raise ValueError(f"file: {path.name} names {', '.join(given)} but not all of tx, ty, tz "
                         "[N m]; give the moment's three columns or none")
    columns = FORCE_COLUMNS + (MOMENT_COLUMNS if given else ())
    data = read_time_series(path, columns, "s, N, N, N" + (", N m, N m, N m" if given else ""))
    values = np.zeros((len(data), 6))
    values[:, :data.shape[1] - 1] = data[:, 1:]
    return data[:, 0], values


@dataclass(frozen=True)
class EndpointForce:
    """The force and moment on the endpoint at every sample, in their own frame.

    Attributes
    ----------
    frame : str
        ``"world"``, ``"vehicle"`` or ``"endpoint"``.
    force, moment : (N, 3) arrays
        [N], [N m] in ``frame``.
    """

    frame: str
    force: np.ndarray
    moment: np.ndarray

    def at(self, rows: np.ndarray) -> EndpointForce:
        """The force on some of its samples: ``rows`` indices (M,) (repeats allowed) or a slice."""
        return EndpointForce(self.frame, self.force[rows], self.moment[rows])

    def world(self, rotation: np.ndarray, endpoint_rotation: np.ndarray | None = None
              ) -> tuple[np.ndarray, np.ndarray]:
        """The force and moment in O-XYZ, (N, 3) each [N], [N m].

        Parameters
        ----------
        rotation : (N, 3, 3) array
            O's axes in the world (:attr:`ballast.motion.VehicleMotion.rotation`; on level
            ground a turn by the heading).
        endpoint_rotation : (N, 3, 3) array, optional
            The endpoint frame's orientation in O' (needed for ``frame = "endpoint"``).
        """
        if self.frame == "world":
            return self.force, self.moment
        f, tau = self.force, self.moment
        if self.frame == "endpoint":
            f = np.einsum("nij,nj->ni", endpoint_rotation, f)
            tau = np.einsum("nij,nj->ni", endpoint_rotation, tau)
        return np.einsum("nij,nj->ni", rotation, f), np.einsum("nij,nj->ni", rotation, tau)


def build_force(spec, t: np.ndarray, motion_start: float) -> EndpointForce | None:
    """The ``[force]`` description sampled at the plan's times ``t`` (N,) [s]; None without one.

    Parameters
    ----------
    spec : ForceSpec or None
    t : (N,) array
        Sample times [s], rest included.
    motion_start : float
        The time series' ``t = 0`` [s].
    """
    if spec is None:
        return None
    n = len(t)
    if spec.file is None:
        force = np.broadcast_to(np.asarray(spec.value, dtype=float), (n, 3))
        moment = np.broadcast_to(np.asarray(spec.moment or (0.0, 0.0, 0.0), dtype=float), (n, 3))
        return EndpointForce(spec.frame, force, moment)
    t_file, values = read_force_file(spec.file)
    local = t - motion_start
    sampled = np.column_stack([np.interp(local, t_file, values[:, k]) for k in range(6)])
    return EndpointForce(spec.frame, sampled[:, :3], sampled[:, 3:])


def zmp_terms(endpoint_world: np.ndarray, force: np.ndarray, moment: np.ndarray
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The force's terms in the ZMP's general form (:doc:`/explanation/how-it-works`), all in O-XYZ.

    Parameters
    ----------
    endpoint_world : (N, 3) array
        Where the force acts [m].
    force, moment : (N, 3) arrays
        [N], [N m] on the robot.

    Returns
    -------
    num_x, num_y, den : (N,) arrays
        ``−x_e f_z + z_e f_x + τ_y`` and ``−y_e f_z + z_e f_y − τ_x`` [N m], and ``−f_z`` [N].
    """
    x, y, z = endpoint_world[:, 0], endpoint_world[:, 1], endpoint_world[:, 2]
    fx, fy, fz = force[:, 0], force[:, 1], force[:, 2]
    return (-x * fz + z * fx + moment[:, 1], -y * fz + z * fy - moment[:, 0], -fz)
