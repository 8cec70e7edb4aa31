"""The generated reference pages name everything the program has: every key of the scenario
file's JSON Schema (``ballast schema``) and every option of every command.

The schema is walked here on its own (its ``$ref``s, unions and arrays of tables), and
the generated Markdown is read back by its headings and table rows: the test does not
use the generator's own walk.
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "docs" / "_ext"))

import reference_pages  # noqa: E402


def _schema() -> dict:
    """The schema as a user gets it: ``ballast schema``'s output."""
    out = subprocess.run([sys.executable, "-m", "ballast", "schema"], check=True,
                         capture_output=True, text=True).stdout
    return json.loads(out)


def _models(s: dict) -> list[str]:
    if "$ref" in s:
        return [s["$ref"].rsplit("/", 1)[-1]]
    out = []
    for key in ("anyOf", "oneOf"):
        for option in s.get(key, ()):
            out += _models(option)
    if s.get("type") == "array":
        out += _models(s.get("items", {}))
    return out


def schema_keys(schema: dict) -> dict[str, dict]:
    """``{dotted key: its schema}`` for every key a scenario file may have, a table's keys
    under the table's dotted path (``motion.max_speed``, ``arm.joints.mass``)."""
    defs = schema["$defs"]
    keys: dict[str, dict] = {}

    def walk(prefix: str, spec: dict) -> None:
        for name, sub in spec.get("properties", {}).items():
            dotted = f"{prefix}.{name}" if prefix else name
            keys.setdefault(dotted, sub)
            for model in _models(sub):
                walk(dotted, defs[model])

    walk("", schema)
    return keys


def reference_keys(markdown: str) -> dict[str, str]:
    """``{dotted key: its table row}`` as the generated page lists them: each ``## `[table]```
    heading, then the rows of its table."""
    keys, prefix = {}, None
    for line in markdown.splitlines():
        heading = re.match(r"## (?:`\[\[?([\w.]+)\]\]?[^`]*`|Top-level keys)", line)
        if heading:
            prefix = heading.group(1) or ""
            continue
        row = re.match(r"\| `(\w+)` \|", line)
        if row and prefix is not None:
            keys[f"{prefix}.{row.group(1)}" if prefix else row.group(1)] = line
    return keys


@pytest.fixture(scope="module")
def schema():
    return _schema()


@pytest.fixture(scope="module")
def scenario_page(schema):
    return reference_pages.scenario_reference(schema)


def test_the_scenario_reference_names_every_key_of_the_schema(schema, scenario_page):
    want = schema_keys(schema)
    have = reference_keys(scenario_page)
    assert len(want) > 100  # the walk found the file's keys, not only its sections
    assert sorted(set(want) - set(have)) == []
    assert sorted(set(have) - set(want)) == []


def test_every_key_has_its_default_and_its_allowed_values(schema, scenario_page):
    have = reference_keys(scenario_page)
    for dotted, sub in schema_keys(schema).items():
        row = have[dotted]
        if "default" in sub and sub["default"] not in (None, [], {}) and "$ref" not in sub \
                and not isinstance(sub["default"], dict):
            default = sub["default"]
            text = ("true" if default else "false") if isinstance(default, bool) \
                else json.dumps(default, ensure_ascii=False)  # TOML's spelling of it
            assert text in row, (dotted, default, row)
        for value in sub.get("enum", []):
            assert f'`"{value}"`' in row, (dotted, value, row)
        if "exclusiveMinimum" in sub:
            assert f"> {sub['exclusiveMinimum']:g}" in row, (dotted, row)


def test_every_key_says_what_it_means(scenario_page):
    empty = [line for line in scenario_page.splitlines()
             if re.match(r"\| `\w+` \|", line) and line.rstrip().endswith("|  |")]
    assert empty == []


def test_the_meanings_written_beside_the_schema_name_keys_it_has(schema):
    assert sorted(set(reference_pages.MEANINGS) - set(schema_keys(schema))) == []


def test_units_come_from_the_schema_s_source():
    """A unit written beside a field in the schema's source reaches the page: the vehicle's
    mass in kg, the e-stop's jerk in m/s³."""
    page = reference_keys(reference_pages.scenario_reference())
    assert "[kg]" in page["vehicle.mass"]
    assert "[m/s³]" in page["estop.jerk"]


def test_no_reference_to_the_internal_specification_remains(scenario_page):
    assert "SPEC" not in scenario_page
    assert "SPEC" not in reference_pages.cli_reference()


def test_the_cli_reference_names_every_command_and_option():
    import click
    import typer

    from ballast.cli import app

    root = typer.main.get_command(app)
    page = reference_pages.cli_reference()
    sections = re.split(r"^## ", page, flags=re.M)
    by_command = {s.split("`")[1].removeprefix("ballast ").strip(): s
                  for s in sections[1:] if s.startswith("`ballast ")}
    ctx = click.Context(root, info_name="ballast")
    names = root.list_commands(ctx)
    assert {"plan", "verify", "estop", "schema"} <= set(names)
    for name in names:
        cmd = root.get_command(ctx, name)
        assert name in by_command, name
        for param in cmd.params:
            for opt in param.opts:
                assert opt in by_command[name], (name, opt)
            for opt in getattr(param, "secondary_opts", []):
                assert opt in by_command[name], (name, opt)
