"""The planner's linear step, eq. 13's periodic solution by two recursions, against the
difference equation it solves and against the FFT's evaluation of the same solution."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ballast import G
from ballast.compensation.periodic import fft_step, padded_length, periodic_solution, recursive_step


def _forcing(n: int, dt: float, seed: int, columns: int = 2) -> np.ndarray:
    """A braking-like ψ with rest at both ends (different values: the period wraps a step)."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) * dt
    bumps = [a * np.exp(-(((t - c) / w) ** 2)) for a, c, w in zip(
        rng.uniform(-2, 2, columns), rng.uniform(0.4, 0.6, columns) * t[-1],
        rng.uniform(0.05, 0.3, columns), strict=True)]
    return np.column_stack(bumps) - G * rng.uniform(0.0, 0.2, columns)


@pytest.mark.parametrize("n", [1000, 4751, 12000])
def test_recursion_solves_the_periodic_difference_equation_exactly(n):
    dt, z = 0.001, np.array([0.77, 0.6])
    psi = _forcing(n, dt, n)
    period = padded_length(n)
    x = recursive_step(psi, z, dt)
    # over the padded period (rest past N), z (x[i+1] − 2 x[i] + x[i−1]) / dt² − g x[i] = ψ[i]
    full = np.vstack([psi, np.repeat(psi[-1:], period - n, axis=0)])
    x_full = periodic_solution(full, z, dt, discrete=True)
    np.testing.assert_allclose(x, x_full[:n], rtol=0, atol=1e-13)
    d2 = (np.roll(x_full, -1, 0) - 2 * x_full + np.roll(x_full, 1, 0)) / dt**2
    np.testing.assert_allclose(z * d2 - G * x_full, full, rtol=0, atol=1e-8)


@settings(max_examples=60, deadline=None)
@given(n=st.integers(8, 3000), dt=st.sampled_from([1e-4, 1e-3, 5e-3, 0.02]),
       z=st.floats(0.05, 2.0), seed=st.integers(0, 2**31), columns=st.integers(1, 3))
def test_recursion_equals_the_fft_for_any_length_step_height_and_columns(n, dt, z, seed,
                                                                         columns):
    psi = _forcing(n, dt, seed, columns)
    heights = np.linspace(z, 1.3 * z, columns)
    a, b = recursive_step(psi, heights, dt), fft_step(psi, heights, dt)
    assert a.shape == psi.shape
    np.testing.assert_allclose(a, b, rtol=0, atol=1e-12 * max(1.0, np.abs(b).max()))


def test_one_column_and_a_constant_forcing():
    psi = np.full(300, -1.3)
    np.testing.assert_allclose(recursive_step(psi, 0.7, 0.01), 1.3 / G, atol=1e-14)
    col = _forcing(500, 0.002, 7)[:, 0]
    np.testing.assert_allclose(recursive_step(col, 0.5, 0.002), fft_step(col, 0.5, 0.002),
                               atol=1e-14)


def test_a_slow_decay_wraps_around_the_period():
    """dt · sqrt(g / z) small (r close to 1) over a short period: the periodic part is
    most of the answer, and the recursion still equals the FFT."""
    n, dt, z = 64, 1e-3, 2.0
    psi = _forcing(n, dt, 3)
    np.testing.assert_allclose(recursive_step(psi, z, dt), fft_step(psi, z, dt), atol=1e-13)
