"""ZMP of a particle system (eqs. 1–3): analytic cases."""

import numpy as np
import pytest

from ballast import G
from ballast.frames import vehicle_to_world, world_to_vehicle
from ballast.model import build_model
from ballast.stability.zmp import second_derivative, zmp_of_particles, zmp_vehicle_frame


def test_static_robot_zmp_is_the_ground_projection_of_its_com():
    import ballast

    robot = build_model(ballast.load_scenario("paper"))
    rng = np.random.default_rng(0)
    q = rng.uniform(robot.limits[:, 0], robot.limits[:, 1], size=(50, robot.n_joints))
    p = robot.forward(q).particles
    zmp = zmp_of_particles(robot.masses, p, np.zeros_like(p))
    com = np.einsum("p,npk->nk", robot.masses, p) / robot.total_mass
    np.testing.assert_allclose(zmp, com[:, :2], atol=1e-12)


def test_static_robot_on_a_rotated_parked_vehicle_gives_the_same_zmp_in_o_prime():
    rng = np.random.default_rng(1)
    n, n_p = 40, 5
    mass = rng.uniform(1, 10, n_p)
    p_bar = np.broadcast_to(rng.uniform(-0.3, 0.3, (1, n_p, 3)) + [0, 0, 0.5], (n, n_p, 3))
    position = np.tile([2.0, -1.0], (n, 1))
    yaw = np.full(n, 0.7)
    zmp = zmp_vehicle_frame(mass, p_bar, position, yaw, dt=0.01)
    com = (mass @ p_bar[0]) / mass.sum()
    np.testing.assert_allclose(zmp, np.tile(com[:2], (n, 1)), atol=1e-9)


def test_point_mass_under_constant_acceleration_gives_x_minus_z_xdd_over_g():
    dt, a, z = 0.002, 1.7, 0.8  # [s], [m/s²], [m]
    t = np.arange(200) * dt
    x = 0.1 + 0.3 * t + 0.5 * a * t**2
    p = np.stack([x, 0.2 + 0 * t, z + 0 * t], axis=1)[:, None, :]
    zmp_world = zmp_of_particles(np.array([3.0]), p, second_derivative(p, dt))
    np.testing.assert_allclose(zmp_world[:, 0], x - z * a / G, atol=1e-9)
    np.testing.assert_allclose(zmp_world[:, 1], 0.2, atol=1e-12)


def test_second_derivative_is_exact_for_cubics():
    dt = 0.01
    t = np.arange(50) * dt
    p = 2 - t + 3 * t**2 - 4 * t**3
    np.testing.assert_allclose(second_derivative(p, dt), 6 - 24 * t, atol=1e-8)


def test_world_vehicle_frame_round_trip():
    rng = np.random.default_rng(2)
    pts = rng.normal(size=(30, 2))
    position = rng.normal(size=(30, 2))
    yaw = rng.uniform(-np.pi, np.pi, 30)
    world = vehicle_to_world(pts, position, yaw)
    np.testing.assert_allclose(world_to_vehicle(world, position, yaw), pts, atol=1e-12)
    # distances to the vehicle origin are preserved by a rotation
    np.testing.assert_allclose(np.linalg.norm(world - position, axis=1),
                               np.linalg.norm(pts, axis=1), atol=1e-12)


def test_free_fall_has_no_zmp():
    from ballast import NumericalError

    p = np.zeros((4, 1, 3))
    pdd = np.tile([0.0, 0.0, -G], (4, 1, 1))
    with pytest.raises(NumericalError, match="vertical force"):
        zmp_of_particles(np.array([1.0]), p, pdd)


def test_braking_shifts_the_frozen_zmp_forward_by_a_sum_mz_over_mg(paper_plan):
    """Quasi-static check of the paper's number: x̄ = (Σ m x̄ + a Σ m z / g) / M while braking."""
    import ballast

    robot = build_model(ballast.load_scenario("paper"))
    p0 = robot.forward(robot.q0[None]).particles[0]
    m = robot.masses
    peak = (m @ p0[:, 0] + 2.0 * (m @ p0[:, 2]) / G) / m.sum()
    assert paper_plan.zmp_free[:, 0].max() == pytest.approx(peak, abs=1e-6)
    assert peak == pytest.approx(0.2305, abs=5e-4)  # SPEC §5: "peaks near 0.23 m"
