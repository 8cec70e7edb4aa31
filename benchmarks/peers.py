"""Peers for the linear step of the compensation: ``(ψ (N, k), z_a, dt) -> x (N, k)``.

All solve the linearised ZMP equation of the arm's moving mass, ``z ẍ − g x = ψ``,
that is the cart-table model with ZMP ``p = x − (z / g) ẍ = −ψ / g``. Each can run
once ("one-shot") or inside ballast's nonlinear loop (``compensate(...,
linear_step=peer)``). They are written here from their papers' equations.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import scipy.linalg
import scipy.signal

from ballast import G
from ballast.compensation.periodic import fft_step

__all__ = ["banded_exact", "fft_step", "osqp_mpc", "preview_control"]


# -- exact linear solution: the two-point boundary problem, a tridiagonal solve --------------
def _per_column(solve):
    """Lift a solver of one column with a scalar height to (N, k) inputs and k heights."""
    def lifted(psi, height, dt):
        psi = np.asarray(psi, dtype=float)
        cols = psi.reshape(psi.shape[0], -1)
        heights = np.broadcast_to(np.asarray(height, dtype=float), (cols.shape[1],))
        out = np.column_stack([solve(cols[:, j], float(heights[j]), dt, j)
                               for j in range(cols.shape[1])])
        return out.reshape(psi.shape)
    lifted.__name__, lifted.__doc__ = solve.__name__, solve.__doc__
    return lifted


@_per_column
def banded_exact(psi: np.ndarray, height: float, dt: float, column: int = 0) -> np.ndarray:
    """Solve ``z (x[i+1] − 2 x[i] + x[i−1]) / dt² − g x[i] = ψ[i]`` with ``x`` at rest at both
    ends (``x = −ψ / g``): the exact discrete linear solution, O(N) by a banded solve."""
    n = psi.shape[0]
    c = height / dt**2
    ab = np.zeros((3, n))
    ab[0, 2:] = c  # super-diagonal
    ab[1, :] = -2 * c - G
    ab[2, :-2] = c  # sub-diagonal
    ab[1, 0] = ab[1, -1] = 1.0  # Dirichlet rows
    ab[0, 1] = 0.0
    ab[2, -2] = 0.0
    rhs = psi.copy()
    rhs[0] = -psi[0] / G
    rhs[-1] = -psi[-1] / G
    return scipy.linalg.solve_banded((1, 1), ab, rhs)


# -- Kajita et al. 2003: preview control of the cart-table model -----------------------------
@dataclass(frozen=True)
class PreviewGains:
    """Gains of the preview servo (Katayama 1985, as used by Kajita et al. 2003)."""

    gi: float  # integral gain on the ZMP error
    gx: np.ndarray  # (3,) state feedback
    gd: np.ndarray  # (L,) preview gains on p_ref[k+1 .. k+L]
    a: np.ndarray
    b: np.ndarray
    c: np.ndarray


@lru_cache(maxsize=16)
def preview_gains(height: float, dt: float, preview: float = 1.6, qe: float = 1.0,
                  r: float = 1e-6) -> PreviewGains:
    """Design the preview servo for the cart-table model (Qe = 1, Qx = 0, R = 1e-6, 1.6 s)."""
    a = np.array([[1.0, dt, dt**2 / 2], [0.0, 1.0, dt], [0.0, 0.0, 1.0]])
    b = np.array([[dt**3 / 6], [dt**2 / 2], [dt]])
    c = np.array([[1.0, 0.0, -height / G]])
    # augmented (incremental) system: [e_k; Δx_k]
    at = np.block([[np.eye(1), c @ a], [np.zeros((3, 1)), a]])
    bt = np.vstack([c @ b, b])
    it = np.array([[1.0], [0.0], [0.0], [0.0]])
    qt = it @ it.T * qe
    p = scipy.linalg.solve_discrete_are(at, bt, qt, np.array([[r]]))
    s = (r + bt.T @ p @ bt).item()
    k = (bt.T @ p @ at) / s  # (1, 4)
    gi, gx = float(k[0, 0]), k[0, 1:].copy()
    ac = at - bt @ k
    steps = int(round(preview / dt))
    gd = np.empty(steps)
    gd[0] = -gi
    x = -ac.T @ p @ it
    for j in range(1, steps):  # gain design, once per (z, dt): not the solve
        gd[j] = (bt.T @ x).item() / s
        x = ac.T @ x
    return PreviewGains(gi=gi, gx=gx, gd=gd, a=a, b=b, c=c)


@lru_cache(maxsize=16)
def _closed_loop_modes(height: float, dt: float):
    """The servo in closed loop, diagonalised: ξ_{k+1} = Φ ξ_k + Γ [r_k, w_k], x_k = c ξ_k.

    State ξ_k = [s_{k−1}; x_k], with s_k = s_{k−1} + C x_k − r_k and
    u_k = −Gi s_k − Gx x_k − w_k. Returns eigenvalues λ (4,), the input map V⁻¹Γ (4, 2)
    and the output map c V (4,): each mode is then a first-order recursion.
    """
    g = preview_gains(height, dt)
    a, b, c = g.a, g.b, g.c
    phi = np.block([[np.eye(1), c], [-b * g.gi, a - b @ (g.gi * c + g.gx[None, :])]])
    gam = np.block([[-np.ones((1, 1)), np.zeros((1, 1))], [b * g.gi, -b]])
    lam, v = np.linalg.eig(phi)
    return lam, np.linalg.solve(v, gam), v[1, :]


@_per_column
def preview_control(psi: np.ndarray, height: float, dt: float, column: int = 0) -> np.ndarray:
    """Kajita et al. 2003 preview control: the cart trajectory that tracks ``p = −ψ / g``.

    ``u_k = −Gi Σ_{i≤k} e_i − Gx x_k − Σ_{j=1}^{L} Gd(j) p_ref[k+j]``, simulated causally from
    rest (as deviations from the first sample) with the future reference held at its last
    value. The preview sum is an FFT correlation and the closed loop a linear filter, so
    the solve is O(N log N) with no Python loop over samples.
    """
    g = preview_gains(height, dt)
    lam, gam, out_map = _closed_loop_modes(height, dt)
    p_ref = -psi / G
    dev = p_ref - p_ref[0]
    ext = np.concatenate([dev[1:], np.full(len(g.gd), dev[-1])])
    w = scipy.signal.correlate(ext, g.gd, mode="valid", method="fft")[: len(dev)]
    drive = gam @ np.vstack([dev, w])  # (4, N): input of each mode
    x = np.zeros(len(dev), dtype=complex)
    for mode in range(len(lam)):  # 4 modes, each a C-level recursion over the samples
        # η_{k+1} = λ η_k + drive_k, η_0 = 0: the output at k sees inputs up to k − 1
        eta = scipy.signal.lfilter([0.0, 1.0], [1.0, -lam[mode]], drive[mode])
        x += out_map[mode] * eta
    return p_ref[0] + x.real


# -- a constrained peer: the whole horizon as one QP (OSQP) ---------------------------------
def osqp_mpc(psi: np.ndarray, height, dt: float, *, bounds=None,
             r: float = 1e-6) -> np.ndarray:
    """Minimise Σ (p_k − p_ref,k)² + R Σ u_k² over the cart-table dynamics, with the ZMP kept
    inside ``bounds = [(lo, hi), ...]`` per column [m] (scalars or (N,) arrays): a QP over
    the whole horizon, solved by OSQP.

    The receding-horizon MPC of the ZMP literature solves this problem piecewise; over the
    whole horizon it is its best case (no truncation of the preview).
    """

    psi = np.asarray(psi, dtype=float)
    cols = psi.reshape(psi.shape[0], -1)
    heights = np.broadcast_to(np.asarray(height, dtype=float), (cols.shape[1],))
    out = np.empty_like(cols)
    for j in range(cols.shape[1]):
        lo, hi = (-np.inf, np.inf) if bounds is None else bounds[j]
        out[:, j] = _osqp_column(cols[:, j], float(heights[j]), dt, lo, hi, r)
    return out.reshape(psi.shape)


def _osqp_column(psi, height, dt, lo, hi, r):
    import osqp
    import scipy.sparse as sp

    n = psi.shape[0]
    a = sp.csr_matrix(np.array([[1.0, dt, dt**2 / 2], [0.0, 1.0, dt], [0.0, 0.0, 1.0]]))
    # input v_k = u_k dt (the acceleration increment): better scaled than the jerk itself
    b = np.array([dt**2 / 6, dt / 2, 1.0])
    cz = np.array([1.0, 0.0, -height / G])
    nx = 3 * n
    # variables: states x_0..x_{n-1} (3n), inputs u_0..u_{n-2} (n-1)
    dyn = sp.hstack([sp.kron(sp.eye(n - 1, n, 1), sp.eye(3)) - sp.kron(sp.eye(n - 1, n), a),
                     -sp.kron(sp.eye(n - 1), sp.csr_matrix(b[:, None]))])
    init = sp.hstack([sp.eye(3, nx), sp.csr_matrix((3, n - 1))])
    zmp_rows = sp.hstack([sp.kron(sp.eye(n), sp.csr_matrix(cz[None, :])), sp.csr_matrix((n, n - 1))])
    cost_x = sp.kron(sp.eye(n), sp.csr_matrix(np.outer(cz, cz)))
    p_mat = sp.block_diag([cost_x, r / dt**2 * sp.eye(n - 1)], format="csc")
    a_mat = sp.vstack([dyn, init, zmp_rows], format="csc")
    p_ref = -psi / G
    q_vec = np.concatenate([-(np.kron(p_ref, cz)), np.zeros(n - 1)])
    lo, hi = np.broadcast_to(lo, (n,)), np.broadcast_to(hi, (n,))
    x0 = np.array([p_ref[0], 0.0, 0.0])
    lower = np.concatenate([np.zeros(3 * (n - 1)), x0, lo])
    upper = np.concatenate([np.zeros(3 * (n - 1)), x0, hi])
    solver = osqp.OSQP()
    solver.setup(p_mat, q_vec, a_mat, lower, upper, verbose=False, eps_abs=1e-8,
                 eps_rel=1e-8, max_iter=100000, polish=True)
    res = solver.solve()
    if os.environ.get("BALLAST_BENCH_DEBUG"):
        print("osqp", res.info.status, res.info.iter)
    return res.x[:nx:3]
