"""The FFT step of the compensation (eqs. 11–13) against closed forms."""

import numpy as np
import pytest

from ballast import G
from ballast.compensation.periodic import periodic_solution
from ballast.stability.zmp import second_derivative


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
