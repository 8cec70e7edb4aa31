"""Scenario validation: bad values are rejected with one line naming the field."""

import tomllib

import pytest

import ballast
from ballast import ScenarioError, load_scenario, scenario_from_dict


def _variant(text: str, old: str, new: str) -> dict:
    assert old in text, old
    return tomllib.loads(text.replace(old, new, 1))


def test_builtins_load_and_match_the_spec_example():
    paper = load_scenario("paper")
    assert paper.vehicle.mass == 80.0 and paper.payload.mass == 60.0
    assert [j.name for j in paper.arm.joints] == ["yaw", "pitch"]
    assert paper.motion.decel == 2.0
    assert load_scenario("emergency-stop").motion.decel == 4.0
    assert set(ballast.builtin_scenarios()) >= {"paper", "emergency-stop"}


@pytest.mark.parametrize(("old", "new", "field"), [
    ("mass = 80.0", "mass = -80.0", "vehicle.mass"),
    ("mass = 80.0", "mass = nan", "vehicle.mass"),
    ("mass = 80.0", 'mass = "heavy"', "vehicle.mass"),
    ("mass = 80.0", "mass = 80.0\nmas = 1.0", "vehicle.mas"),
    ("limits = [-90.0, 90.0]", "limits = [90.0, -90.0]", "arm.joints[0]"),
    ("initial = 45.0", "initial = 150.0", "arm.joints[1]"),
    ("axis = [0, 0, 1]", "axis = [0, 0, 0]", "arm.joints[0]"),
    ("link = [0.0, 0.0, 0.4]", "link = [0.0, 0.0, 0.0]", "arm.joints[1]"),
    ("support = [[0.3, 0.2], [-0.3, 0.2], [-0.3, -0.2], [0.3, -0.2]]",
     "support = [[0.3, 0.2], [-0.3, 0.2]]", "vehicle"),
    ("support = [[0.3, 0.2], [-0.3, 0.2], [-0.3, -0.2], [0.3, -0.2]]",
     "support = [[0.3, 0.0], [0.0, 0.0], [-0.3, 0.0]]", "vehicle"),
    ('goal = [3.0, 0.0]', 'goal = [0.0, 0.0]', "motion"),
    ("max_speed = 2.0", "max_speed = 0.0", "motion.max_speed"),
    ('kind = "s-curve"', 'kind = "teleport"', "motion.kind"),
    ("safety_room = 0.1", "safety_room = 0.1\ndisturbance_accel = 2.0", "stability"),
    ("safety_room = 0.1", "safety_room = 0.25", "stability"),
    ("step = 0.005", "step = 0.0", "stability.step"),
    ("dt = 0.001", "dt = -0.001", "solver.dt"),
    ("tolerance = 1e-4", "tolerance = 0.0", "solver.tolerance"),
    ("max_iterations = 50", "max_iterations = 2.5", "solver.max_iterations"),
    ("prohibitive_margin = 0.1", "prohibitive_margin = -0.1", "stability.prohibitive_margin"),
])
def test_bad_values_are_rejected_naming_the_field(paper_toml, old, new, field):
    with pytest.raises(ScenarioError) as err:
        scenario_from_dict(_variant(paper_toml, old, new), source="bad.toml")
    msg = str(err.value)
    assert "\n" not in msg
    assert msg.startswith("bad.toml: ")
    assert field in msg


def test_com_outside_the_support_at_rest_is_rejected(paper_toml):
    data = _variant(paper_toml, "initial = 45.0", "initial = 90.0")
    data["payload"]["mass"] = 400.0
    with pytest.raises(ScenarioError, match="centre of mass|valid"):
        scenario_from_dict(data)


def test_a_misspelt_required_key_is_named_as_unknown_with_the_key_it_misses(paper_toml):
    """pydantic reports both the unknown key and the missing one; the line names the one
    the user typed."""
    with pytest.raises(ScenarioError) as err:
        scenario_from_dict(_variant(paper_toml, "mass = 80.0", "mas = 80.0"), source="bad.toml")
    assert str(err.value) == ("bad.toml: vehicle.mas: unknown key; did you mean 'mass'? "
                              "(docs: reference/scenario lists every key)")


def test_missing_section_is_named(paper_toml):
    data = tomllib.loads(paper_toml)
    del data["motion"]
    with pytest.raises(ScenarioError, match="motion: required field is missing"):
        scenario_from_dict(data)


def test_missing_file_and_bad_toml_are_one_line_errors(tmp_path):
    with pytest.raises(ScenarioError, match="no such scenario"):
        load_scenario(tmp_path / "nope.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("name = 'x'\n[vehicle\nmass = 1\n")
    with pytest.raises(ScenarioError, match=r"invalid TOML.*line 2"):
        load_scenario(bad)


def test_scenario_is_immutable():
    sc = load_scenario("paper")
    with pytest.raises(Exception):  # noqa: B017  (pydantic's frozen-instance error)
        sc.vehicle.mass = 1.0  # type: ignore[misc]


def test_disturbance_gives_the_quasi_static_safety_room(paper_toml):
    from ballast.model import build_model
    from ballast.stability.build import build_regions

    sc = scenario_from_dict(_variant(paper_toml, "safety_room = 0.1", "disturbance_accel = 2.0"))
    robot = build_model(sc)
    room = build_regions(sc, robot).safety_room
    # Σ m z = 80·0.15 + 30·0.3 + 110·(0.4 + 0.4 cos 45°); M = 220 kg
    sum_mz = 80 * 0.15 + 30 * 0.3 + 110 * (0.4 + 0.4 * 2**-0.5)
    assert room == pytest.approx(2.0 * sum_mz / (220 * ballast.G), rel=1e-12)
