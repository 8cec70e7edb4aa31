"""`ballast schema` (issue 35): the scenario file's JSON Schema, generated from the pydantic
schema, agrees with what ballast itself accepts and refuses."""

from __future__ import annotations

import json
import subprocess
import sys
import tomllib
from importlib import resources
from pathlib import Path

import pytest
from toml_writer import dumps

jsonschema = pytest.importorskip("jsonschema")

_HERE = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def validator():
    run = subprocess.run([sys.executable, "-m", "ballast", "schema"], capture_output=True,
                         text=True, check=True)
    schema = json.loads(run.stdout)
    jsonschema.Draft202012Validator.check_schema(schema)
    return jsonschema.Draft202012Validator(schema)


def _files():
    builtin = resources.files("ballast.scenario").joinpath("builtin")
    out = [Path(str(builtin.joinpath(f.name))) for f in builtin.iterdir()
           if f.name.endswith(".toml")]
    for folder in ("scenarios", "scenarios_urdf"):
        out += sorted((_HERE / folder).glob("*.toml"))
    return out


def test_every_built_in_and_test_scenario_validates(validator):
    files = _files()
    assert len(files) > 25
    for path in files:
        errors = list(validator.iter_errors(tomllib.loads(path.read_text())))
        assert not errors, f"{path.name}: {errors[0].message}"


@pytest.mark.parametrize(("change", "key"), [
    ({"vehicle": {"mass": -5.0}}, "vehicle"),  # below its range
    ({"vehicle": {"mass": "heavy"}}, "vehicle"),  # not a number
    ({"solver": {"dtt": 0.001}}, "solver"),  # an unknown key
    ({"collision": {"margin": 0.02, "avoid": "yes"}}, "collision"),
    ({"obstacle": [{"shape": "cone", "size": [0.1]}]}, "obstacle"),
])
def test_what_the_schema_refuses_ballast_refuses_too(validator, tmp_path, change, key):
    data = tomllib.loads(resources.files("ballast.scenario").joinpath(
        "builtin", "paper.toml").read_text())
    for section, value in change.items():
        data[section] = {**data[section], **value} if isinstance(value, dict) and section in data \
            else value
    assert list(validator.iter_errors(data)), "the schema accepts it"
    (tmp_path / "bad.toml").write_text(dumps(data))
    run = subprocess.run([sys.executable, "-m", "ballast", "plan", str(tmp_path / "bad.toml"),
                          "--out", str(tmp_path / "out")], capture_output=True, text=True)
    assert run.returncode == 2 and key in run.stderr, run.stderr


def test_schema_out_writes_the_printed_schema(tmp_path):
    printed = subprocess.run([sys.executable, "-m", "ballast", "schema"], capture_output=True,
                             text=True, check=True).stdout
    subprocess.run([sys.executable, "-m", "ballast", "schema", "--out",
                    str(tmp_path / "scenario.schema.json")], check=True, capture_output=True)
    assert (tmp_path / "scenario.schema.json").read_text() == printed
