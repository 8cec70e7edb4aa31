"""The online stabiliser's linear step: eqs. 9–10 over a finite horizon from a given state.

The paper's periodic solution (:mod:`ballast.compensation.periodic`) wraps around its
horizon: the arm moves before the vehicle does, and the last sample joins the first. On
line, the past is fixed and the future ends at ``t + H``. Per axis, the moving mass's
positions ``x_0 … x_L`` on the horizon's samples (step ``dt``, ``x_1`` at the cycle) start from the
arm's measured mass: ``x_1`` and its rate ``ẋ_1 = (x_2 − x_0) / (2 dt)`` are given, and
``x_2 … x_L`` minimise

.. math:: \\sum_{i=1}^{L-1} \\left(\\frac{m_a}{M g}\\right)^2
          \\left(z_a \\ddot x_i - g x_i - ψ_i\\right)^2 + ρ^2 \\ddot x_i^2
          + w_T^2 \\left(x_L + \\frac{\\dot x_L}{ω} - \\bar x\\right)^2,
   \\qquad \\ddot x_i = \\frac{x_{i+1} - 2 x_i + x_{i-1}}{dt^2}, \\; ω = \\sqrt{g / z_a}

- the first term is the ZMP's error by the linear model, in metres (``ψ`` carries the
  reference: the corrected target less what the linear model leaves out);
- the second a small price on the mass's acceleration (``ρ`` [m per m/s²]: an arm does
  not throw its mass about for a fraction of a millimetre);
- the third is the unstable mode, handled: the mass's divergent component of motion (its
  capture point, Englsberger 2015) must end the horizon on ``x̄ = −ψ_L / g``, the place
  where the mass balances the horizon's last sample at rest. Beyond ``t + H`` the drive is
  assumed to go on as it is at ``t + H`` and the target to hold: from a capture point on
  ``x̄`` the mass can then stay balanced without diverging. Without it, a least-squares
  fit of the horizon alone would leave the mass running away just past its end
  (``e^{ω t}``), which the next cycles could not catch.

With the mass's acceleration at t_k given as well (the stabiliser carries it from the
previous cycle, as a preview servo carries its state), ``x_0`` and ``x_2`` are given too and
the sum runs from i = 2: the ZMP at t_k is then where the previous cycle took it.

This is the finite-horizon LQ problem of Kajita's preview control (a tracking cost and an
input price) written as one least-squares problem over the horizon, as Wieber's linear
MPC does, with a terminal condition on the divergent mode instead of an infinite tail.
Its normal equations are banded (half-bandwidth 2): O(L) per axis.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg

from ..constants import G

__all__ = ["ACCEL_PRICE", "TERMINAL_WEIGHT", "finite_horizon_step"]

ACCEL_PRICE = 1e-4  # ρ [m per m/s²]: 1 m/s² of the mass costs as much as 0.1 mm of ZMP
TERMINAL_WEIGHT = 10.0  # w_T per metre of the mass's capture point, relative to 1 m of ZMP


def _rows(stencil: np.ndarray, b: np.ndarray, x1: np.ndarray, v1: np.ndarray, dt: float
          ) -> tuple[np.ndarray, np.ndarray]:
    """Per axis, the rows ``stencil · (x_{i−1}, x_i, x_{i+1}) = b_i``, i = 1 … L − 1, on the
    unknowns ``u = x_2 … x_L``: coefficients (A, L − 1, 3) on ``u_{i−3}, u_{i−2}, u_{i−1}``
    and their right-hand sides (A, L − 1), from ``stencil`` (A, 3), ``b`` (A, L − 1) and the
    given state ``x1``, ``v1`` (A,) folded in (``x_0 = x_2 − 2 dt v_1``: the rate at t_k is
    the central difference there)."""
    axes, rows = b.shape
    coef = np.repeat(stencil[:, None, :], rows, axis=1)
    rhs = np.array(b, dtype=float)
    # i = 1: x_0 → x_2 − 2 dt v_1, x_1 given, x_2 = u_0
    rhs[:, 0] -= stencil[:, 1] * x1 - stencil[:, 0] * 2.0 * dt * v1
    coef[:, 0, :2] = 0.0
    coef[:, 0, 2] = stencil[:, 0] + stencil[:, 2]
    if rows > 1:  # i = 2: x_1 given
        rhs[:, 1] -= stencil[:, 0] * x1
        coef[:, 1, 0] = 0.0
    return coef, rhs


def _add_normal(coef: np.ndarray, rhs: np.ndarray, bands: np.ndarray, aty: np.ndarray) -> None:
    """Add rows to the normal equations: ``coef`` (A, R, 3), per axis row r on ``u_{r−2},
    u_{r−1}, u_r`` (R ≤ m), ``rhs`` (A, R); ``bands[:, d, p]`` (A, 3, m) is the entry
    (p, p + d), ``aty`` (A, m) Aᵀb. Unknown p is met by row ``p + 2 − a`` in its slot a:
    every band is three shifted products of the rows."""
    axes, m = aty.shape
    count = rhs.shape[1]
    full = np.zeros((axes, m + 2, 3))
    full[:, :count] = coef
    b = np.zeros((axes, m + 2))
    b[:, :count] = rhs
    for a in range(3):
        r = slice(2 - a, m + 2 - a)  # the row meeting p in slot a
        f = full[:, r, a]
        aty += f * b[:, r]
        bands[:, 0] += f * f
        if a < 2:
            bands[:, 1] += f * full[:, r, a + 1]
    bands[:, 2] += full[:, 2:, 0] * full[:, 2:, 2]


def _rows_from(stencil: np.ndarray, b: np.ndarray, x1: np.ndarray, x2: np.ndarray
               ) -> tuple[np.ndarray, np.ndarray]:
    """As :func:`_rows` with ``x_0, x_1, x_2`` all given (the acceleration at t_k too): the
    rows i = 2 … L − 1 on the unknowns ``u = x_3 … x_L``, ``b`` (A, L − 2); row i = 1 is
    constant and left out."""
    axes, rows = b.shape
    coef = np.repeat(stencil[:, None, :], rows, axis=1)
    rhs = np.array(b, dtype=float)
    rhs[:, 0] -= stencil[:, 0] * x1 + stencil[:, 1] * x2  # i = 2: x_1, x_2 given
    coef[:, 0, :2] = 0.0
    if rows > 1:  # i = 3: x_2 given
        rhs[:, 1] -= stencil[:, 0] * x2
        coef[:, 1, 0] = 0.0
    return coef, rhs


def _solve(bands: np.ndarray, aty: np.ndarray) -> np.ndarray:
    """Both axes' banded normal equations, ``bands`` (2, 3, m), ``aty`` (2, m), in one
    solve (block-diagonal: the blocks' bands meet nothing across); (m, 2)."""
    m = aty.shape[1]
    upper = np.zeros((3, 2, m))  # solveh_banded's upper form: row 2 the diagonal
    upper[2] = bands[:, 0]
    upper[1, :, 1:] = bands[:, 1, :-1]
    upper[0, :, 2:] = bands[:, 2, :-2]
    return scipy.linalg.solveh_banded(upper.reshape(3, 2 * m), aty.reshape(2 * m),
                                      check_finite=False).reshape(2, m).T


def _terminal(bands, aty, psi_last, height, dt, lever, known_last) -> None:
    """The capture point at the end, ``x_L + (x_L − x_{L−1}) / (dt ω) = x̄``; with one
    unknown, ``x_{L−1}`` is ``known_last`` (2,)."""
    k = 1.0 / (dt * np.sqrt(G / height))  # (2,)
    wt = TERMINAL_WEIGHT * lever
    target = wt * (-psi_last / G)  # (2,)
    if aty.shape[1] > 1:
        row = wt * np.column_stack([-k, 1.0 + k])  # (2, 2) on x_{L−1}, x_L
        aty[:, -2:] += row * target[:, None]
        bands[:, 0, -2:] += row**2
        bands[:, 1, -2] += row[:, 0] * row[:, 1]
    else:
        aty[:, -1] += wt * (1.0 + k) * (target + wt * k * known_last)
        bands[:, 0, -1] += (wt * (1.0 + k))**2


def finite_horizon_step(psi: np.ndarray, height: np.ndarray, dt: float, start: np.ndarray,
                        lever: float, accel: np.ndarray | None = None) -> np.ndarray:
    """The moving mass's positions on a horizon from a given state (see the module's text).

    Parameters
    ----------
    psi : (L + 1, 2) array
        The linearised equation's forcing per axis [m/s² · m]: ``z ẍ − g x = ψ``.
    height : (2,) array
        z_a per axis [m].
    dt : float
        [s]
    start : (2, 2) array
        The mass's given state at the cycle: row 0 its position [m], row 1 its rate [m/s].
    lever : float
        m_a / M: the ZMP's shift per metre of the moving mass.
    accel : (2,) array, optional
        The mass's acceleration at the cycle [m/s²], where it is a state (the previous
        cycle's, carried): then ``x_0`` and ``x_2`` are given as well,
        ``x_1 ∓ dt ẋ_1 + dt² ẍ_1 / 2``, and ``x_3 … x_L`` minimise the same sum from i = 2.

    Returns
    -------
    (L + 1, 2) array
        [m]: row 1 is ``start[0]``, row 0 ``x_2 − 2 dt ẋ_1`` (the rate's central
        difference).
    """
    psi = np.asarray(psi, dtype=float)
    height = np.broadcast_to(np.asarray(height, dtype=float), (2,))
    x1, v1 = np.asarray(start[0], dtype=float), np.asarray(start[1], dtype=float)
    n = len(psi)
    w = lever / G  # [m of ZMP per (m/s²)] of the linear equation's residual
    c = height / dt**2
    zmp_stencil = w * np.column_stack([c, -2.0 * c - G, c])
    price_stencil = np.tile(ACCEL_PRICE / dt**2 * np.array([1.0, -2.0, 1.0]), (2, 1))
    if accel is not None:
        a1 = np.asarray(accel, dtype=float)
        x0, x2 = x1 - dt * v1 + 0.5 * dt**2 * a1, x1 + dt * v1 + 0.5 * dt**2 * a1
        if n < 4:
            return np.vstack([x0, x1, x2])[:n]
        m = n - 3  # unknowns x_3 … x_L per axis
        bands, aty = np.zeros((2, 3, m)), np.zeros((2, m))
        _add_normal(*_rows_from(zmp_stencil, w * psi[2:-1].T, x1, x2), bands, aty)
        _add_normal(*_rows_from(price_stencil, np.zeros((2, n - 3)), x1, x2), bands, aty)
        _terminal(bands, aty, psi[-1], height, dt, lever, x2)
        return np.vstack([x0, x1, x2, _solve(bands, aty)])
    if n < 3:
        return np.vstack([x1 - v1 * dt, x1])[:n]
    m = n - 2  # unknowns x_2 … x_L per axis
    bands, aty = np.zeros((2, 3, m)), np.zeros((2, m))
    _add_normal(*_rows(zmp_stencil, w * psi[1:-1].T, x1, v1, dt), bands, aty)
    _add_normal(*_rows(price_stencil, np.zeros((2, n - 2)), x1, v1, dt), bands, aty)
    _terminal(bands, aty, psi[-1], height, dt, lever, x1)
    u = _solve(bands, aty)
    return np.vstack([u[0] - 2.0 * dt * v1, x1, u])
