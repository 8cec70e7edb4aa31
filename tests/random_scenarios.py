"""Random robots and motions for property-based tests (hypothesis strategies), shared by
the planner's and the task-priority kernel's tests."""

from hypothesis import strategies as st

AXES = {"x": [1, 0, 0], "y": [0, 1, 0], "z": [0, 0, 1]}


@st.composite
def scenarios(draw):
    f = lambda lo, hi: draw(st.floats(lo, hi, allow_nan=False))  # noqa: E731
    n = draw(st.integers(2, 4))
    joints = []
    for i in range(n):
        axis = "z" if i == 0 else draw(st.sampled_from(["y", "y", "x", "z"]))
        joints.append({
            "name": f"j{i}", "axis": AXES[axis],
            "link": [f(-0.1, 0.1), f(-0.1, 0.1), f(0.1, 0.45)],
            "mass": f(2.0, 40.0), "com": [0.0, 0.0, f(0.0, 0.3)],
            "limits": [f(-150.0, -45.0), f(45.0, 150.0)], "initial": f(-40.0, 40.0) if i else 0.0,
        })
    half = [f(0.2, 0.5), f(0.15, 0.4)]
    accel = f(0.5, 5.0)
    motion = {"kind": "s-curve", "start": [0.0, 0.0], "goal": [f(1.0, 4.0), f(-1.0, 1.0)],
              "max_speed": f(0.5, 2.0), "max_accel": accel, "max_jerk": accel * f(3.0, 8.0),
              "max_decel": accel * f(0.8, 2.5)}
    if draw(st.booleans()):
        motion["yaw"] = f(-180.0, 180.0)  # a holonomic base
    return {
        "name": "random",
        "vehicle": {"mass": f(40.0, 200.0), "com": [f(-0.05, 0.05), 0.0, f(0.1, 0.3)],
                    "support": [[half[0], half[1]], [-half[0], half[1]],
                                [-half[0], -half[1]], [half[0], -half[1]]]},
        "arm": {"base": [f(-0.1, 0.1), 0.0, f(0.15, 0.4)], "joints": joints},
        "payload": {"mass": f(0.0, 40.0)},
        "motion": motion,
        "stability": {"safety_room": f(0.03, 0.12), "prohibitive_margin": 0.1, "step": 0.005},
        "solver": {"dt": 0.005, "rest": 1.0, "tolerance": 1e-4, "max_iterations": 30},
    }


@st.composite
def level_2_scenarios(draw):
    """A random robot of 4 or 5 joints holding its endpoint where it starts (a hold task)."""
    data = draw(scenarios())
    f = lambda lo, hi: draw(st.floats(lo, hi, allow_nan=False))  # noqa: E731
    joints = data["arm"]["joints"]
    while len(joints) < draw(st.integers(4, 5)):
        joints.append({"name": f"j{len(joints)}", "axis": AXES[draw(st.sampled_from(["x", "y"]))],
                       "link": [f(-0.1, 0.1), f(-0.1, 0.1), f(0.1, 0.3)], "mass": f(2.0, 20.0),
                       "com": [0.0, 0.0, f(0.0, 0.2)], "limits": [-150.0, 150.0],
                       "initial": f(-60.0, 60.0)})
    data["task"] = {"kind": "hold", "tolerance": 0.001}
    data["solver"]["dt"] = 0.01
    return data
