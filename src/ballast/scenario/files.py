"""Scenario files (:doc:`/reference/scenario`): a TOML file becomes a validated :class:`~.schema.Scenario`.

This is the boundary of the library: everything past it trusts its input. Every
error is a :class:`~ballast.exceptions.ScenarioError` whose message is a single line
naming the source, the field and what is allowed. Unknown keys are errors, so a
misspelt key is never ignored. Built-in scenarios are the TOML files in ``builtin/``.
"""

from __future__ import annotations

import difflib
import re
import tomllib
from importlib import resources
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from ..exceptions import ScenarioError
from .schema import FileChecks, Scenario

__all__ = ["builtin_scenarios", "describe_builtins", "parse_scenario", "read_scenario", "read_toml"]


def _builtin_dir():
    return resources.files("ballast.scenario").joinpath("builtin")


_MOTION_KINDS = {"s-curve", "path", "trajectory", "derived"}
_UNION_TAGS = {("motion", k) for k in _MOTION_KINDS} | {
    ("terrain", k) for k in ("plane", "ramps", "heightmap")}


def _format_loc(loc: tuple[Any, ...]) -> str:
    out = ""
    for i, part in enumerate(loc):
        if i == 1 and (out, part) in _UNION_TAGS:  # a discriminated union's tag (a field
            continue                               # may share its name: terrain.ramps)
        if isinstance(part, int):
            out += f"[{part}]"
        elif not out:
            out = str(part)
        elif str(part).startswith(("function-", "tagged-union")):
            continue
        else:
            out += f".{part}"
    return out or "(top level)"


def _misses(error: dict, errors: list[dict]) -> str | None:
    """The required key of the same table that an unknown key is a misspelling of, or None."""
    if error["type"] != "extra_forbidden":
        return None
    parent = tuple(error["loc"][:-1])
    missing = [str(e["loc"][-1]) for e in errors
               if e["type"] == "missing" and tuple(e["loc"][:-1]) == parent]
    close = difflib.get_close_matches(str(error["loc"][-1]), missing, n=1)
    return close[0] if close else None


def _format_error(source: str, err: ValidationError) -> str:
    errors = err.errors(include_url=False)
    # a misspelt required key is reported missing and its spelling unknown: the spelling
    # is what the user has to fix, so an unknown key close to a missing one comes first
    first = next((e for e in errors if _misses(e, errors)), errors[0])
    loc = _format_loc(tuple(first["loc"]))
    msg = first["msg"].removeprefix("Value error, ")
    if first["type"] in {"union_tag_invalid", "union_tag_not_found"}:
        ctx = first.get("ctx", {})
        loc = f"{loc}.{str(ctx.get('discriminator', 'kind')).strip(chr(39))}"
        section = str(first["loc"][0]) if first["loc"] else "motion"
        kinds = sorted(k for sec, k in _UNION_TAGS if sec == section) or sorted(_MOTION_KINDS)
        allowed = str(ctx.get("expected_tags", ", ".join(kinds))).replace("'", "")
        got = f"{ctx['tag']!r} is not allowed" if "tag" in ctx else "required field is missing"
        msg = f"{got}; allowed: {allowed}"
    elif first["type"] == "extra_forbidden":
        close = _misses(first, errors)
        if close:  # the missing key it stands for is explained
            errors = [e for e in errors if tuple(e["loc"]) != (*first["loc"][:-1], close)]
        msg = (f"unknown key; did you mean '{close}'? " if close else "unknown key ") \
            + "(docs: reference/scenario lists every key)"
    elif first["type"] == "missing":
        msg = "required field is missing"
    elif "input" in first and first["type"] not in {"value_error", "assertion_error"}:
        shown = repr(first["input"])
        msg = f"{msg} (got {shown if len(shown) < 60 else shown[:57] + '...'})"
    named = re.match(r"^([A-Za-z_][A-Za-z0-9_.]*): (.*)$", msg)
    if named and first["type"] == "value_error":  # a validator that names its field
        key = named.group(1)
        if loc == "(top level)":
            loc = key
        elif loc.rsplit(".", 1)[-1] == "file" and key in ("file", "topic"):
            loc = f"{loc.rsplit('.', 1)[0]}.{key}" if "." in loc else key  # a data file's reader
        else:
            loc = f"{loc}.{key}"
        msg = named.group(2)
    more = f" (+{len(errors) - 1} more)" if len(errors) > 1 else ""
    return f"{source}: {loc}: {msg}{more}"


def parse_scenario(data: dict[str, Any], source: str = "<scenario>",
                   base_dir: str | Path | None = None, *, checks: FileChecks) -> Scenario:
    """Validate a scenario given as a nested mapping (the parsed TOML).

    Parameters
    ----------
    data : dict
        The scenario's keys, exactly as in the TOML file.
    source : str
        Where it came from, used in error messages.
    base_dir : path, optional
        What relative file names (a trajectory's ``file``) are relative to.
    checks : FileChecks
        How the files it names are read and its paths built
        (:data:`ballast.validation.FILE_CHECKS`).

    Raises
    ------
    ScenarioError
        One line naming ``source``, the field and what is allowed.
    """
    if "name" not in data:
        data = {**data, "name": Path(source).stem or "scenario"}
    try:
        return Scenario.model_validate(data, context={"base_dir": base_dir, "checks": checks})
    except ValidationError as err:
        raise ScenarioError(_format_error(source, err)) from None


def describe_builtins(folder) -> dict[str, str]:
    """``{name: first comment line}`` of the TOML files in a folder of built-ins."""
    out = {}
    for entry in sorted(folder.iterdir(), key=lambda p: p.name):
        if entry.name.endswith(".toml"):
            first = entry.read_text(encoding="utf-8").splitlines()[0]
            out[entry.name.removesuffix(".toml")] = first.lstrip("# ").strip()
    return out


def builtin_scenarios() -> dict[str, str]:
    """The built-in scenarios: ``{name: one-line description}``."""
    return describe_builtins(_builtin_dir())


def read_toml(name_or_path: str | Path) -> tuple[dict[str, Any], str, Path | None]:
    """The parsed TOML of a built-in scenario (by name) or of a file (by path).

    Returns
    -------
    data : dict
    source : str
        What error messages call it.
    base_dir : Path or None
        What relative file names inside it are relative to.

    Raises
    ------
    ScenarioError
        If the file does not exist or is not valid TOML.
    """
    text: str
    key = str(name_or_path)
    builtin = _builtin_dir().joinpath(f"{key}.toml")
    path = Path(name_or_path)
    if not key.endswith(".toml") and "/" not in key and builtin.is_file():
        source, text = f"{key} (built-in)", builtin.read_text(encoding="utf-8")
        base_dir = Path(str(_builtin_dir()))
    elif path.is_file():
        source, base_dir = str(path), path.parent
        try:
            text = path.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            raise ScenarioError(f"{source}: cannot read the file ({exc})") from None
    else:
        names = ", ".join(builtin_scenarios())
        raise ScenarioError(f"{key}: no such scenario file, and not a built-in ({names})")
    try:
        return tomllib.loads(text), source, base_dir
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{source}: invalid TOML: {exc}") from None


def read_scenario(name_or_path: str | Path, *, checks: FileChecks) -> Scenario:
    """Read and validate a built-in scenario by name, or a scenario file by path
    (:func:`ballast.load_scenario` also checks that its robot can stand).

    Raises
    ------
    ScenarioError
        If the file does not exist, is not valid TOML, or fails the schema.
    """
    data, source, base_dir = read_toml(name_or_path)
    return parse_scenario(data, source, base_dir, checks=checks)
