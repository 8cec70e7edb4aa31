"""On a ramp's transition (SPEC §18), the ZMP of a URDF robot whose vehicle pitches as it
crosses the change of grade equals the one pinocchio's centroidal dynamics give for a
free-flyer model of the whole URDF whose base follows the terrain's attitude."""

from __future__ import annotations

import tomllib
from importlib import resources

import numpy as np
import pytest

pin = pytest.importorskip("pinocchio", reason="needs the 'urdf' extra")

import ballast  # noqa: E402
from ballast.model import build_model  # noqa: E402
from ballast.model.packages import resolve_uri  # noqa: E402
from ballast.motion import VehicleMotion  # noqa: E402
from ballast.planner.problem import build_setting  # noqa: E402
from ballast.stability.zmp import motion_zmp  # noqa: E402

pytestmark = pytest.mark.urdf
G = 9.80665
TIAGO = "package://example-robot-data/robots/tiago_description/robots/tiago_no_hand.urdf"
JOINTS = ("torso_lift_joint", "arm_1_joint", "arm_2_joint", "arm_4_joint")


def _scenario():
    data = tomllib.loads(resources.files("ballast.scenario").joinpath(
        "builtin", "tiago-ramp.toml").read_text())
    data["robot"].pop("payload", None)  # pinocchio's model is the URDF's alone
    data["motion"] = {"kind": "s-curve", "start": [0.0, 0.0], "goal": [3.0, 0.0],
                      "max_speed": 0.6, "max_accel": 0.4, "max_decel": 0.8, "max_jerk": 10.0}
    data["terrain"] = {"kind": "ramps", "ramps": [[0.6, 6.0, 8.33]], "blend": 0.5}
    return ballast.scenario_from_dict(data, "ramp.toml")


def _still(t, x):
    n = len(t)
    return VehicleMotion(t=t, position=np.column_stack([x, np.zeros(n)]),
                         velocity=np.zeros((n, 2)), acceleration=np.zeros((n, 2)),
                         yaw=np.zeros(n), yaw_rate=np.zeros(n), speed=np.zeros(n),
                         path_accel=np.zeros(n), lateral_accel=np.zeros(n), motion_start=0.0,
                         motion_end=0.0)


def _pinocchio_zmp(model, q, v, a, origin, rot):
    """The point of the support plane (O' at ``origin``, axes ``rot``) about which the ground's
    moment, from pinocchio's centroidal momentum rate, has no part in the plane."""
    data = model.createData()
    pin.computeCentroidalMomentumTimeVariation(model, data, q, v, a)
    mass = sum(i.mass for i in model.inertias)
    force = data.dhg.linear + mass * G * np.array([0.0, 0.0, 1.0])
    moment = np.cross(data.com[0] - origin, force) + data.dhg.angular
    den = rot[:, 2] @ force
    return np.array([-(rot[:, 1] @ moment) / den, (rot[:, 0] @ moment) / den])


@pytest.mark.parametrize("x0", [0.5, 0.72, 0.9])
def test_the_zmp_on_a_ramp_transition_equals_pinocchio_free_flyer_dynamics(x0):
    """TIAGo crossing the foot of a 1:12 ramp (its contacts straddling the blend, the base
    pitching): ballast's trajectory ZMP (Richardson-extrapolated in the sample step) at a
    random joint motion equals pinocchio's ZMP for a free flyer at the base's pose on the
    terrain, its twist and rate those of the terrain's attitude along the drive, to 1e-6 m."""
    rng = np.random.default_rng(int(x0 * 100))
    sc = _scenario()
    setting = build_setting(sc)
    model = setting.robot
    terrain = setting.terrain
    lo, hi = model.limits[:, 0], model.limits[:, 1]
    q0 = lo + (hi - lo) * rng.uniform(0.3, 0.7, len(lo))
    qd, qdd = rng.normal(size=len(lo)) * 0.5, rng.normal(size=len(lo)) * 1.0
    qd[0], qdd[0] = 0.05, -0.1  # the torso [m/s, m/s²]
    speed, accel = 0.5, -0.3  # [m/s], [m/s²] along +x, up the ramp

    def drive(t):
        return x0 + speed * t + 0.5 * accel * t**2

    def ours(h):
        t = h * np.arange(-3, 4)
        motion = terrain.place(_still(t, drive(t)))
        q = q0 + np.outer(t, qd) + 0.5 * np.outer(t**2, qdd)
        return motion_zmp(model, model.forward(q), motion)[3]

    h = 1e-3
    richardson = (4 * ours(h / 2) - ours(h)) / 3

    # the base's pose and its rates on the terrain, by 5-point differences of its frame
    def frame(t):
        m = terrain.place(_still(np.atleast_1d(t), np.atleast_1d(drive(t))))
        return m.origin[0], m.rotation[0]

    d = 2e-4
    offsets = np.arange(-2, 3) * d
    w5 = np.array([1.0, -8.0, 0.0, 8.0, -1.0]) / (12 * d)  # first derivative

    def local_twist(t):
        frames = [frame(t + s) for s in offsets]
        o = np.array([f[0] for f in frames])
        r = np.array([f[1] for f in frames])
        o_dot = w5 @ o
        r_dot = np.einsum("k,kij->ij", w5, r)
        rot = frames[2][1]
        skew = rot.T @ r_dot
        omega = 0.5 * np.array([skew[2, 1] - skew[1, 2], skew[0, 2] - skew[2, 0],
                                skew[1, 0] - skew[0, 1]])
        return np.concatenate([rot.T @ o_dot, omega])

    origin, rot = frame(0.0)
    twist = local_twist(0.0)
    twist_rate = w5 @ np.array([local_twist(s) for s in offsets])

    from rigid_reference import configuration

    ff = pin.buildModelFromUrdf(str(resolve_uri(TIAGO)), pin.JointModelFreeFlyer())
    q = configuration(ff, {"posture": sc.robot.posture}, dict(zip(JOINTS, q0, strict=True)))
    v, a = np.zeros(ff.nv), np.zeros(ff.nv)
    for k, name in enumerate(JOINTS):
        j = ff.joints[ff.getJointId(name)]
        v[j.idx_v], a[j.idx_v] = qd[k], qdd[k]
    q[:3] = origin
    q[3:7] = pin.Quaternion(rot).coeffs()
    v[:6], a[:6] = twist, twist_rate
    assert abs(twist[4]) > 0.01  # the base pitches here
    np.testing.assert_allclose(richardson, _pinocchio_zmp(ff, q, v, a, origin, rot), atol=1e-6)
    assert build_model(sc).n_joints == len(JOINTS)


@pytest.mark.parametrize("name", ["tiago-ramp", "tiago-push-plane"])
def test_a_urdf_plan_on_terrain_is_recomputed_from_its_csv_with_pinocchio(tmp_path, name):
    """plan.csv of a URDF robot on a ramp (tiago-ramp: the climb, the turn on the slope, the
    stop across it) and on a plane with the endpoint's force (tiago-push tilted 3° toward
    45°): pinocchio's centroidal momentum of the free-flyer URDF placed by the columns (x, y,
    yaw, pitch, roll, ground_z and the joints) gives the plan's ZMP within 1 mm and its
    endpoint to 1e-9 m."""
    from rigid_reference import zmp_from_columns

    from ballast.output.io import read_plan_csv, write_plan

    base = resources.files("ballast.scenario").joinpath("builtin")
    source = "tiago-ramp" if name == "tiago-ramp" else "tiago-push"
    data = tomllib.loads(base.joinpath(f"{source}.toml").read_text())
    if name != "tiago-ramp":
        data["terrain"] = {"kind": "plane", "slope": 3.0, "downhill": 45.0}
    plan = ballast.plan(ballast.scenario_from_dict(data, f"{name}.toml", base_dir=str(base)))
    out = write_plan(plan, tmp_path / name, figures=False)
    cols = read_plan_csv(out / "plan.csv")
    zmp, ee = zmp_from_columns(data, resolve_uri(TIAGO), cols, stencil="central")
    got = np.column_stack([cols["zmp_x"], cols["zmp_y"]])
    assert np.abs(zmp - got)[2:-2].max() < 1e-3
    np.testing.assert_allclose(ee, np.column_stack([cols["ee_x"], cols["ee_y"], cols["ee_z"]]),
                               atol=1e-9)
    assert np.abs(cols["pitch"]).max() > 0.05 or np.abs(cols["roll"]).max() > 0.03
