"""The periodic solution of the linearised ZMP equation (paper eqs. 11–13, :doc:`/explanation/how-it-works`).

Holding the moving mass's height ``z`` constant, each horizontal axis obeys
``z ẍ − g x = ψ(t)`` (eqs. 9–10, :mod:`ballast.compensation`). Over the padded horizon
taken as one period ``T``, each Fourier coefficient solves on its own (eq. 13, with the
paper's misprint of ``a_0, b_0`` for ``a_k, b_k`` fixed):

.. math::

    X_k = -\\frac{\\Psi_k}{g + z \\omega_k^2}, \\qquad \\omega_k = 2\\pi k / T

With the symbol of the central second difference, ``ω_k² → (2 sin(ω_k dt / 2) / dt)²``,
this is the exact periodic solution of ``z (x[i+1] − 2 x[i] + x[i−1]) / dt² − g x[i] =
ψ[i]``: :func:`periodic_solution` evaluates it by the FFT. The same periodic solution
factors into two first-order recursions, one backward and one forward in time
(:func:`recursive_step`, the planner's linear step): O(N), no transform, and the
same numbers to rounding.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import scipy.fft
from numba import njit

from ..constants import G

__all__ = ["fft_step", "padded_length", "periodic_solution", "recursive_step"]


def periodic_solution(psi: np.ndarray, height: float, dt: float, *,
                      discrete: bool = False) -> np.ndarray:
    """Periodic solution of ``z ẍ − g x = ψ(t)`` over the sampled horizon (eqs. 11–13).

    Parameters
    ----------
    psi : (N,) or (N, k) array
        Forcing ψ [m], one period sampled at step ``dt``; axis 0 is time.
    height : float or (k,) array
        z_a [m], the constant height of the moving mass; one per column of ``psi``
        if an array.
    dt : float
        [s]
    discrete : bool
        False: the paper's eq. 13, ``X_k = −Ψ_k / (g + z ω_k²)``, the sampled solution
        of the continuous equation. True: ``ω_k²`` becomes ``(2 sin(ω_k dt / 2) / dt)²``,
        the Fourier symbol of the central second difference, so that the solution
        satisfies ``z (x[i+1] − 2 x[i] + x[i−1]) / dt² − g x[i] = ψ[i]`` exactly: the
        same equation the nonlinear loop evaluates, also across steps in ψ, where the
        continuous symbol rings. For smooth ψ the two differ by ``(ω dt)² / 12``.

    Returns
    -------
    array, same shape as ``psi``
        x [m].
    """
    n = psi.shape[0]
    heights = tuple(float(h) for h in np.atleast_1d(height))
    gain = _gain(n, heights, float(dt), discrete)  # (n//2 + 1, len(heights))
    if psi.ndim == 1:
        gain = gain[:, 0]
    return scipy.fft.irfft(scipy.fft.rfft(psi, axis=0) * gain, n=n, axis=0)


@lru_cache(maxsize=32)
def _gain(n: int, heights: tuple[float, ...], dt: float, discrete: bool) -> np.ndarray:
    """(n//2 + 1, k) array: −1 / (g + z ω_k²) of eq. 13 per height (cached for the loop)."""
    omega = 2.0 * np.pi * scipy.fft.rfftfreq(n, dt)  # [rad/s]
    if discrete:
        omega = 2.0 * np.sin(omega * dt / 2.0) / dt
    gain = -1.0 / (G + np.asarray(heights)[None, :] * omega[:, None] ** 2)
    gain.flags.writeable = False
    return gain


def padded_length(n: int) -> int:
    """The smallest FFT-friendly period >= ``n`` samples (extra samples are rest)."""
    return scipy.fft.next_fast_len(n, real=True)


def fft_step(psi: np.ndarray, height: float, dt: float) -> np.ndarray:
    """ballast's linear step: the periodic solution with the discrete symbol, over a period
    padded with rest to an FFT-friendly length. ψ (N, k) [m] → x (N, k) [m]."""
    n = psi.shape[0]
    period = padded_length(n)
    if period > n:  # ψ is at its rest value at both ends: padding with it is exact
        psi = np.pad(psi, ((0, period - n),) + ((0, 0),) * (psi.ndim - 1), mode="edge")
    return periodic_solution(psi, height, dt, discrete=True)[:n]


def recursive_step(psi: np.ndarray, height, dt: float) -> np.ndarray:
    """ballast's linear step: :func:`fft_step`'s periodic solution by two recursions.

    Dividing the difference equation by ``c = z / dt²`` gives ``x[i+1] − (2 + g/c) x[i] +
    x[i−1] = ψ[i] / c``, whose operator factors as

    .. math:: E + E^{-1} - (r + 1/r) = -\\frac{1}{r} (1 - r E)(1 - r E^{-1}), \\qquad
              r + \\frac{1}{r} = 2 + \\frac{g\\,dt^2}{z}, \\quad 0 < r < 1

    (``E`` the shift to the next sample). So ``u[i] = −(r / c) ψ[i] + r u[i+1]`` backward,
    then ``x[i] = u[i] + r x[i−1]`` forward, each periodic: a pass from zero plus the
    periodic part, ``y = y⁰ + r^{k+1} y⁰_{end} / (1 − r^P)`` (``k`` samples from the
    start of the pass, ``P`` the period). The period is :func:`padded_length`'s, padded
    with rest, like the FFT's, so the two agree to rounding.

    Parameters
    ----------
    psi : (N,) or (N, k) array
        ψ [m].
    height : float or (k,) array
        z_a [m], per column if an array.
    dt : float
        [s]

    Returns
    -------
    array, same shape as ``psi``
        x [m].
    """
    psi = np.asarray(psi, dtype=float)
    cols = psi.reshape(psi.shape[0], -1)
    n, k = cols.shape
    heights = np.broadcast_to(np.asarray(height, dtype=float), (k,))
    a = G * dt**2 / heights  # g / c
    r = 1.0 + a / 2.0 - np.sqrt(a + a * a / 4.0)  # the root inside the unit circle
    gain = -r * dt**2 / heights
    period = padded_length(n)
    parts = []
    for j in range(0, k, 2):  # columns in pairs: two independent recursions per loop
        pair = cols[:, j:j + 2] if j + 1 < k else np.column_stack([cols[:, j], cols[:, j]])
        out = np.empty((period, 2))  # the whole period; the caller's horizon is out[:n]
        last = min(j + 1, k - 1)
        _recursive_kernel(np.ascontiguousarray(pair), r[j], r[last], gain[j], gain[last], out)
        parts.append(out[:n, :min(2, k - j)])
    x = parts[0] if len(parts) == 1 else np.concatenate(parts, axis=1)
    return x.reshape(psi.shape)


@njit(cache=True, nogil=True, fastmath={"contract"})
def _recursive_kernel(psi, r0, r1, b0, b1, out):  # pragma: no cover (jit)
    """The periodic ``x`` of :func:`recursive_step` for the two columns of ``psi`` (N, 2)
    (roots ``r``, gains ``b = −r dt² / z``), into ``out`` (P, 2), the whole period (its
    samples past N hold ψ's last value). The two columns' recursions are interleaved
    (independent chains), with fused multiply-adds (LLVM's ``contract``; no other
    fast-math)."""
    n, period = psi.shape[0], out.shape[0]
    w0, w1 = 1.0 / (1.0 - r0**period), 1.0 / (1.0 - r1**period)
    # backward: u[i] = b ψ[i] + r u[i+1], from zero ...
    a0 = a1 = s0 = s1 = 0.0
    for i in range(period - 1, -1, -1):
        m = min(i, n - 1)
        a0 = b0 * psi[m, 0] + r0 * a0
        a1 = b1 * psi[m, 1] + r1 * a1
        out[i, 0], out[i, 1] = a0, a1
        s0, s1 = max(s0, abs(a0)), max(s1, abs(a1))
    _add_periodic_part(out, a0 * w0, a1 * w1, r0, r1, s0, s1, True)
    # forward: x[i] = u[i] + r x[i−1], from zero ...
    a0 = a1 = s0 = s1 = 0.0
    for i in range(period):
        a0 = out[i, 0] + r0 * a0
        a1 = out[i, 1] + r1 * a1
        out[i, 0], out[i, 1] = a0, a1
        s0, s1 = max(s0, abs(a0)), max(s1, abs(a1))
    _add_periodic_part(out, a0 * w0, a1 * w1, r0, r1, s0, s1, False)


@njit(cache=True, nogil=True)
def _add_periodic_part(u, c0, c1, r0, r1, s0, s1, backward):  # pragma: no cover (jit)
    """... plus the periodic part: ``r^(k+1) c`` at ``k`` samples from the pass's start,
    where ``c`` is the periodic solution's value at its end; stops once below every
    sample's rounding (``1e-18`` of the pass's largest value)."""
    period = u.shape[0]
    for k in range(period):
        i = period - 1 - k if backward else k
        c0 *= r0
        c1 *= r1
        if abs(c0) <= 1e-18 * s0 and abs(c1) <= 1e-18 * s1:
            break
        u[i, 0] += c0
        u[i, 1] += c1
