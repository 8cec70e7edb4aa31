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


# -- the optimal-control peer (benchmarks/optimum.py: CasADi + IPOPT) -------------------------
def _scenario_dict(name: str) -> dict:
    import tomllib
    from importlib import resources

    return tomllib.loads(resources.files("ballast.scenario").joinpath(
        "builtin", f"{name}.toml").read_text())


def test_the_casadi_particle_zmp_is_ballasts_and_the_level_1_optimum_beats_its_plan():
    """The transcription's ZMP of ballast's own plan equals ballast's kernel (1e-9 m); the
    least-∫q̈² arm motion keeps the ZMP in the valid region and moves the arm less than
    ballast's plan by that measure (which is feasible for it to the loop's tolerance)."""
    pytest.importorskip("casadi")
    from optimum import arm_motion_measures, level_1

    import ballast
    from ballast.stability.zmp import robot_zmp

    data = _scenario_dict("emergency-stop")
    data["solver"]["dt"] = 0.005
    plan = ballast.plan(ballast.scenario_from_dict(data))
    v = plan.regions.valid
    pose = np.column_stack([plan.position, plan.yaw])
    opt = level_1(data, plan.t, pose, v.normals, v.offsets, plan.q)
    assert opt.status in ("Solve_Succeeded", "Solved_To_Acceptable_Level")
    model = plan.model
    ours = robot_zmp(model, model.forward(opt.q), plan.position, plan.yaw, 0.005)
    np.testing.assert_allclose(opt.zmp[1:-1], ours[1:-1], atol=1e-9)
    assert plan.regions.valid.contains(ours[1:-1], tol=1e-7).all()
    q0 = plan.q[0]
    assert arm_motion_measures(plan.t, opt.q, q0)["int_qdd2"] < \
        arm_motion_measures(plan.t, plan.q, q0)["int_qdd2"]


def test_the_fastest_frozen_arm_drive_is_the_quasi_static_bang_bang():
    """With the arm frozen and no jerk or speed limit that binds, the ZMP x̄ = x_c − z_c a / g
    bounds the acceleration and the braking; the least time of a rest-to-rest drive of D is
    then the bang-bang T = √(2 D (a + b) / (a b)) at a = min(a_max, g (x_c − x_lo) / z_c),
    b = min(b_max, g (x_hi − x_c) / z_c), within two of the transcription's 10 ms steps."""
    pytest.importorskip("casadi")
    from optimum import fastest

    import ballast

    data = _scenario_dict("paper-fast")
    data["motion"] |= {"goal": [2.0, 0.0], "max_speed": 100.0}
    data["solver"]["rest"] = 0.2
    sc = ballast.scenario_from_dict(data)  # the robot and its regions
    data["motion"]["max_jerk"] = 1e5  # for the transcription only: no jerk limit binds
    model = ballast.build_model(sc)
    from ballast.stability.build import build_regions

    v = build_regions(sc, model).valid
    p = model.frozen().particles[0]
    c = model.body_mass @ p / model.total_mass  # the whole robot's centre of mass
    span = []
    for n, b in zip(v.normals, v.offsets, strict=True):  # the region along x̄ at ȳ = y_c
        if abs(n[0]) > 1e-12:
            span.append((np.sign(n[0]), (b - n[1] * c[1]) / n[0]))
    x_hi = min(x for s, x in span if s > 0)
    x_lo = max(x for s, x in span if s < 0)
    a = min(data["motion"]["max_accel"], G * (c[0] - x_lo) / c[2])
    b = min(data["motion"]["max_decel"], G * (x_hi - c[0]) / c[2])
    expected = np.sqrt(2 * 2.0 * (a + b) / (a * b))
    opt = fastest(data, v.normals, v.offsets, arm=False)
    assert opt.status == "Solve_Succeeded"
    assert opt.duration == pytest.approx(expected, abs=0.02)
