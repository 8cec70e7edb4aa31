"""The benchmark peers are right: checked against their defining recursions and each other."""

import sys
from pathlib import Path

import numpy as np
import pytest

from ballast import G

sys.path.insert(0, str(Path(__file__).parents[1] / "benchmarks"))
from peers import banded_exact, fft_step, preview_control, preview_gains  # noqa: E402

Z, DT = 0.63, 0.001


@pytest.fixture()
def pulse():
    t = np.arange(6000) * DT
    pref = 0.2 + 0.05 * ((t > 2.0) & (t < 4.0))
    return t, -G * pref[:, None]


def test_preview_control_equals_its_control_law_stepped_sample_by_sample(pulse):
    t, psi = pulse
    x = preview_control(psi, Z, DT)[:, 0]
    pref = -psi[:, 0] / G - (-psi[0, 0] / G)  # deviations: the servo starts at rest
    g = preview_gains(Z, DT)
    xs, s, ref = np.zeros(3), 0.0, np.concatenate([pref, np.full(len(g.gd), pref[-1])])
    loop = np.empty(len(t))
    for k in range(len(t)):  # u_k = −Gi Σ e − Gx x_k − Σ Gd(j) p_ref(k+j), Kajita et al. 2003
        loop[k] = xs[0]
        s += (g.c @ xs).item() - pref[k]
        u = -g.gi * s - g.gx @ xs - g.gd @ ref[k + 1:k + 1 + len(g.gd)]
        xs = g.a @ xs + g.b[:, 0] * u
    np.testing.assert_allclose(x, loop + (-psi[0, 0] / G), atol=1e-12)


def test_preview_control_tracks_the_cart_table_zmp_to_a_few_mm(pulse):
    t, psi = pulse
    x = preview_control(psi, Z, DT)[:, 0]
    p = x - Z / G * np.gradient(np.gradient(x, DT), DT)
    far = (np.abs(t - 2.0) > 0.05) & (np.abs(t - 4.0) > 0.05)
    assert np.abs(p - (-psi[:, 0] / G))[far].max() < 5e-3


def test_banded_and_fft_solve_the_same_discrete_equation_for_rest_to_rest_inputs(pulse):
    _, psi = pulse
    xb = banded_exact(psi, Z, DT)
    xf = fft_step(psi, Z, DT)
    # they differ only by the periodic wrap-around of the non-causal response, which has
    # decayed by exp(−2 s / τ) over the 2 s of rest, τ = √(z/g)
    wrap = 0.05 * np.exp(-2.0 / np.sqrt(Z / G))
    assert np.abs(xb - xf).max() < 3 * wrap
    d2 = (xb[2:] - 2 * xb[1:-1] + xb[:-2]) / DT**2
    np.testing.assert_allclose(Z * d2 - G * xb[1:-1], psi[1:-1], atol=1e-9)
