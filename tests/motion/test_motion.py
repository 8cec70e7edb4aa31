"""The vehicle's S-curve motion (Fig. 4)."""

import numpy as np
import pytest

from ballast.motion import s_curve, vehicle_motion


@pytest.mark.parametrize(("distance", "v", "a", "d", "j"), [
    (3.0, 2.0, 2.0, 2.0, 8.0),  # the paper: cruise reached
    (3.0, 2.0, 2.0, 4.0, 8.0),  # emergency-stop braking
    (0.2, 2.0, 2.0, 2.0, 8.0),  # short: neither v nor a reached
    (1.0, 1.5, 3.0, 1.0, 20.0),
])
def test_s_curve_goes_rest_to_rest_within_its_limits(distance, v, a, d, j):
    dt = 1e-4
    prof = s_curve(distance, v, a, d, j)
    m = vehicle_motion([0.0, 0.0], [distance, 0.0], prof, dt=dt, rest=0.2)
    x = m.position[:, 0]
    assert x[0] == 0.0
    assert x[-1] == pytest.approx(distance, abs=1e-12)
    # independent finite differences of the sampled position
    vel = np.gradient(x, dt)
    acc = np.gradient(vel, dt)
    assert vel.max() <= v * (1 + 1e-6)
    assert vel.min() >= -1e-9
    assert acc.max() <= a * (1 + 1e-3) + 1e-9
    assert acc.min() >= -d * (1 + 1e-3) - 1e-9
    assert np.abs(np.diff(m.path_accel)).max() / dt <= j * (1 + 1e-6)
    assert m.speed[0] == m.speed[-1] == 0.0
    assert m.path_accel[0] == m.path_accel[-1] == 0.0
    np.testing.assert_allclose(m.speed, vel, atol=j * dt**2 * 10 + 1e-9)


def test_paper_s_curve_takes_2_75_s_and_reaches_its_limits():
    prof = s_curve(3.0, 2.0, 2.0, 2.0, 8.0)
    # ramp 1.25 s each way (v/a + a/j), 1.25 m each; 0.5 m cruise at 2 m/s takes 0.25 s
    assert prof.duration == pytest.approx(2.75, abs=1e-12)
    s, sd, sdd, _ = prof.evaluate(np.linspace(0, prof.duration, 5001))
    assert sd.max() == pytest.approx(2.0, abs=1e-12)
    assert sdd.max() == pytest.approx(2.0, abs=1e-12)
    assert sdd.min() == pytest.approx(-2.0, abs=1e-12)


def test_fixed_yaw_drives_sideways_and_vehicle_frame_acceleration_is_lateral():
    prof = s_curve(2.0, 1.0, 1.0, 1.0, 5.0)
    m = vehicle_motion([0.0, 0.0], [2.0, 0.0], prof, dt=1e-3, rest=0.5, yaw=np.pi / 2)
    np.testing.assert_allclose(m.yaw, np.pi / 2)
    acc = m.acceleration_vehicle
    np.testing.assert_allclose(acc[:, 0], 0.0, atol=1e-12)
    np.testing.assert_allclose(acc[:, 1], -m.path_accel, atol=1e-12)
