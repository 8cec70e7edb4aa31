"""Kajita's preview control (ICRA 2003) of the cart-table model: the online baseline.

The moving mass's linearised ZMP equation per axis, ``p = x − (z_a / g) ẍ = −ψ / g``, is the
cart-table model. Kajita's servo (Katayama's preview control, 1985) drives the mass's jerk
``u`` with

.. math:: u_k = −G_i \\sum_{i \\le k} e_i − G_x \\mathbf{x}_k − \\sum_{j=1}^{L} G_d(j)\\, p^{ref}_{k+j},
          \\qquad e_i = p_i − p^{ref}_i

(``Qe = 1, Qx = 0, R = 10⁻⁶``, the preview ``L`` samples long), the infinite-horizon LQ
answer with the reference known ``L`` samples ahead and assumed to hold its last value
beyond. ballast's online loop (:mod:`ballast.online.stabiliser`) can run it in the finite-
horizon step's place (``controller = "preview"``): each cycle it is simulated from the
mass's measured state and the servo's integral over the horizon, inside the same nonlinear
loop. The benchmarks' peer (``benchmarks/peers.py``) is the same servo run once from rest.

The closed loop is diagonalised, so that each simulation is four first-order recursions
(``scipy.signal.lfilter``) and one FFT correlation: no Python loop over samples.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import scipy.linalg
import scipy.signal

from ..constants import G

__all__ = ["PreviewGains", "PreviewState", "preview_from_state", "preview_gains"]

QE, R = 1.0, 1e-6  # Kajita's weights: the ZMP error, the jerk


@dataclass(frozen=True)
class PreviewGains:
    """Gains of the preview servo for one height and step.

    Attributes
    ----------
    gi : float
        Integral gain on the ZMP error.
    gx : (3,) array
        State feedback on (x, ẋ, ẍ).
    gd : (L,) array
        Preview gains on ``p_ref[k+1 … k+L]``.
    a, b, c : arrays
        The cart-table model: ``x_{k+1} = a x_k + b u_k``, ``p_k = c x_k``.
    """

    gi: float
    gx: np.ndarray
    gd: np.ndarray
    a: np.ndarray
    b: np.ndarray
    c: np.ndarray


@lru_cache(maxsize=64)
def preview_gains(height: float, dt: float, preview: float = 1.6) -> PreviewGains:
    """The preview servo of the cart-table model at height ``height`` [m], step ``dt`` [s],
    looking ``preview`` [s] ahead (a discrete Riccati equation, once per (z, dt, L))."""
    a = np.array([[1.0, dt, dt**2 / 2], [0.0, 1.0, dt], [0.0, 0.0, 1.0]])
    b = np.array([[dt**3 / 6], [dt**2 / 2], [dt]])
    c = np.array([[1.0, 0.0, -height / G]])
    at = np.block([[np.eye(1), c @ a], [np.zeros((3, 1)), a]])  # incremental: [e; Δx]
    bt = np.vstack([c @ b, b])
    it = np.array([[1.0], [0.0], [0.0], [0.0]])
    p = scipy.linalg.solve_discrete_are(at, bt, it @ it.T * QE, np.array([[R]]))
    s = (R + bt.T @ p @ bt).item()
    k = (bt.T @ p @ at) / s  # (1, 4)
    gi, gx = float(k[0, 0]), k[0, 1:].copy()
    ac = at - bt @ k
    steps = max(1, int(round(preview / dt)))
    gd = np.empty(steps)
    gd[0] = -gi
    x = -ac.T @ p @ it
    for j in range(1, steps):  # the gain design, once per (z, dt, L): not the solve
        gd[j] = (bt.T @ x).item() / s
        x = ac.T @ x
    return PreviewGains(gi=gi, gx=gx, gd=gd, a=a, b=b, c=c)


@lru_cache(maxsize=64)
def _closed_loop_modes(height: float, dt: float, preview: float):
    """The servo in closed loop, diagonalised: ξ_{k+1} = Φ ξ_k + Γ [r_k, w_k].

    State ξ_k = [s_{k−1}; x_k, ẋ_k, ẍ_k] with s_k = s_{k−1} + c x_k − r_k and
    u_k = −G_i s_k − G_x x_k − w_k. Returns the eigenvalues λ (4,), the eigenvectors V (4, 4),
    V⁻¹ (4, 4) and V⁻¹Γ (4, 2): each mode is a first-order recursion.
    """
    g = preview_gains(height, dt, preview)
    a, b, c = g.a, g.b, g.c
    phi = np.block([[np.eye(1), c], [-b * g.gi, a - b @ (g.gi * c + g.gx[None, :])]])
    gam = np.block([[-np.ones((1, 1)), np.zeros((1, 1))], [b * g.gi, -b]])
    lam, v = np.linalg.eig(phi)
    v_inv = np.linalg.inv(v)
    return lam, v, v_inv, v_inv @ gam


@dataclass(frozen=True)
class PreviewState:
    """The servo's state at a cycle's start, per axis.

    Attributes
    ----------
    integral : (2,) array
        ``s_{k−1}``, the sum of the ZMP errors so far [m].
    accel : (2,) array
        The mass's acceleration ẍ at the cycle [m/s²] (the servo's own state: the arm's
        measured angles and rates do not give it).
    """

    integral: np.ndarray
    accel: np.ndarray

    @classmethod
    def at_rest(cls) -> PreviewState:
        return cls(np.zeros(2), np.zeros(2))


def _axis(p_ref: np.ndarray, height: float, dt: float, preview: float, x: float,
          xd: float, state: tuple[float, float]) -> np.ndarray:
    """One axis from sample 1 on: ξ (4, L) with ξ[:, 0] the state at sample 1."""
    g = preview_gains(height, dt, preview)
    lam, v, v_inv, gam = _closed_loop_modes(height, dt, preview)
    ref = p_ref[1:]  # samples 1 … L
    offset = ref[0]  # the servo is shift-invariant: work in deviations from it
    dev = ref - offset
    ext = np.concatenate([dev[1:], np.full(len(g.gd), dev[-1])])  # held beyond the horizon
    w = scipy.signal.correlate(ext, g.gd, mode="valid", method="fft")[: len(dev)]
    drive = gam @ np.vstack([dev, w])  # (4, L)
    xi0 = np.array([state[0], x - offset, xd, state[1]])
    eta0 = v_inv @ xi0
    eta = np.empty((4, len(dev)), dtype=complex)
    for mode in range(4):  # η_{k+1} = λ η_k + d_k from η_0
        eta[mode] = scipy.signal.lfilter([0.0, 1.0], [1.0, -lam[mode]], drive[mode],
                                         zi=np.array([eta0[mode]]))[0]
    xi = (v @ eta).real
    xi[1] += offset
    return xi


def preview_from_state(psi: np.ndarray, height: np.ndarray, dt: float, start: np.ndarray,
                       state: PreviewState, preview: float) -> tuple[np.ndarray, np.ndarray]:
    """The mass's positions on a horizon under preview control from a given state.

    Parameters
    ----------
    psi : (L + 1, 2) array
        The linearised equation's forcing: the ZMP reference is ``−ψ / g`` [m].
    height : (2,) array
        z_a per axis [m].
    dt : float
        [s]
    start : (2, 2) array
        The mass's state at the cycle: row 0 its position [m], row 1 its rate [m/s].
    state : PreviewState
    preview : float
        [s] how far the servo looks ahead (its gains' length).

    Returns
    -------
    x : (L + 1, 2) array
        [m]: row 1 is ``start[0]``, row 0 ``x_2 − 2 dt ẋ_1`` (as the finite-horizon
        step's).
    xi : (L, 2, 4) array
        The servo's state (s, x, ẋ, ẍ) at samples 1 … L, per axis.
    """
    p_ref = -np.asarray(psi, dtype=float) / G
    height = np.broadcast_to(np.asarray(height, dtype=float), (2,))
    x = np.empty_like(p_ref)
    xi = np.empty((len(p_ref) - 1, 2, 4))
    for j in range(2):
        out = _axis(p_ref[:, j], float(height[j]), dt, preview, float(start[0, j]),
                    float(start[1, j]), (float(state.integral[j]), float(state.accel[j])))
        x[1:, j] = out[1]
        xi[:, j, :] = out.T
    x[0] = x[2] - 2.0 * dt * start[1] if len(x) > 2 else x[1] - dt * start[1]
    return x, xi
