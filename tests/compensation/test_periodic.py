"""The linear step's periodic solution (eqs. 11–13): the FFT's against closed forms, and
the planner's, by two recursions, against the difference equation it solves and against
the FFT's evaluation of the same solution."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ballast import G
from ballast.compensation.periodic import fft_step, padded_length, periodic_solution, recursive_step
from ballast.stability.zmp import second_derivative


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


@pytest.mark.parametrize("k", [1, 3, 17])
def test_fft_step_on_a_sinusoid_equals_the_closed_form_periodic_solution(k):
    n, dt, z, amp = 2000, 0.002, 0.65, 0.3
    t = np.arange(n) * dt
    omega = 2 * np.pi * k / (n * dt)
    psi = amp * np.sin(omega * t) + 0.4 * amp * np.cos(omega * t)
    x = periodic_solution(psi, z, dt)
    exact = -psi / (G + z * omega**2)
    np.testing.assert_allclose(x, exact, atol=1e-12)


@pytest.mark.parametrize("k", [1, 17, 300])
def test_discrete_fft_step_solves_the_finite_difference_equation_exactly(k):
    n, dt, z = 2000, 0.002, 0.65
    t = np.arange(n) * dt
    psi = np.sin(2 * np.pi * k * t / (n * dt)) + (t > 1.7) * 0.3  # with a step
    x = periodic_solution(psi, z, dt, discrete=True)
    d2 = (np.roll(x, -1) - 2 * x + np.roll(x, 1)) / dt**2  # periodic central difference
    np.testing.assert_allclose(z * d2 - G * x, psi, atol=1e-10)


def test_discrete_and_continuous_symbols_agree_to_omega_dt_squared_over_12():
    n, dt, z, k = 2000, 0.002, 0.65, 17
    t = np.arange(n) * dt
    omega = 2 * np.pi * k / (n * dt)
    psi = np.sin(omega * t)
    xc = periodic_solution(psi, z, dt)
    xd = periodic_solution(psi, z, dt, discrete=True)
    rel = np.abs(xd - xc).max() / np.abs(xc).max()
    predicted = z * omega**2 * (omega * dt) ** 2 / 12 / (G + z * omega**2)
    assert rel == pytest.approx(predicted, rel=0.01)


def test_fft_step_constant_term_is_minus_a0_over_g():
    psi = np.full(256, -1.3)
    np.testing.assert_allclose(periodic_solution(psi, 0.7, 0.01), 1.3 / G, atol=1e-14)


def test_fft_solution_satisfies_the_linear_ode_for_a_smooth_pulse():
    n, dt, z = 4096, 0.001, 0.6
    t = np.arange(n) * dt
    psi = -G * 0.1 - 0.5 * np.exp(-(((t - 2.0) / 0.2) ** 2))
    x = periodic_solution(psi, z, dt)
    residual = z * second_derivative(x, dt) - G * x - psi
    assert np.abs(residual[2:-2]).max() < 1e-5


def test_fft_step_handles_two_columns_independently():
    n, dt = 512, 0.01
    t = np.arange(n) * dt
    psi = np.column_stack([np.sin(2 * np.pi * t / (n * dt)), np.full(n, 2.0)])
    x = periodic_solution(psi, 0.5, dt)
    np.testing.assert_allclose(x[:, 0], periodic_solution(psi[:, 0], 0.5, dt), atol=1e-14)
    np.testing.assert_allclose(x[:, 1], -2.0 / G, atol=1e-14)
