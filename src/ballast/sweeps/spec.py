"""Sweep files (:doc:`/guide/sweeps`): a grid of scenario values, validated whole before any plan runs.

    scenario = "paper"                          # a built-in or a file, relative to this one
    [vary]
    "payload.mass" = [0.0, 20.0, 40.0, 60.0]    # any scenario field, by its dotted path
    "motion.max_decel" = { start = 1.0, stop = 6.0, num = 11 }
    [run]
    scheduler = "local"                         # or "tcp://host:8786"
    workers = 2                                 # local cluster only

The grid is the product of the varied fields, in the order written (the last varies
fastest). Every combination is applied to the scenario and validated as a scenario file
would be; the first bad one is an error naming it and the field.
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
import math
import re
import tomllib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from ..exceptions import ScenarioError
from ..scenario.files import describe_builtins, read_toml

__all__ = ["MAX_COMBINATIONS", "SweepSpec", "builtin_sweeps", "read_sweep"]

MAX_COMBINATIONS = 10_000_000  # a larger grid needs --force
_RUN_KEYS = {"scheduler", "workers"}


def _builtin_dir():
    return resources.files("ballast.sweeps").joinpath("builtin")


def builtin_sweeps() -> dict[str, str]:
    """The built-in sweeps: ``{name: one-line description}``."""
    return describe_builtins(_builtin_dir())


@dataclass(frozen=True)
class SweepSpec:
    """A validated sweep.

    Attributes
    ----------
    name : str
    source : str
        Where it came from (error messages).
    base : dict
        The scenario's keys, as in its TOML file.
    base_source : str
    base_dir : str or None
        What the scenario's relative file names are relative to.
    fields : tuple of str
        The varied fields' dotted paths, in order.
    values : tuple of tuple
        Each field's values.
    scheduler : str
        ``"local"`` or a scheduler address.
    workers : int
    """

    name: str
    source: str
    base: dict
    base_source: str
    base_dir: str | None
    fields: tuple[str, ...]
    values: tuple[tuple, ...]
    scheduler: str = "local"
    workers: int = 2

    @property
    def size(self) -> int:
        return math.prod(len(v) for v in self.values)

    def combinations(self) -> list[tuple]:
        """Every combination of values, as tuples in the order of ``fields``."""
        return list(itertools.product(*self.values))

    def scenario_data(self, combination: tuple) -> dict:
        """The scenario's keys with one combination applied."""
        return apply_combination(self.base, self.fields, combination)

    def fingerprint(self) -> str:
        """A hash of what the sweep plans (not of how it runs)."""
        text = json.dumps({"base": self.base, "fields": self.fields, "values": self.values},
                          sort_keys=True, default=str)
        return hashlib.sha256(text.encode()).hexdigest()[:16]


def combination_key(combination: tuple) -> str:
    """A stable text key of one combination (the results' deduplication key)."""
    return json.dumps([float(v) if isinstance(v, int | float) and not isinstance(v, bool)
                       else v for v in combination])


_PART = re.compile(r"^([^.\[\]]+)((?:\[\d+\])*)$")


def _steps(field: str) -> list[str | int]:
    """A dotted path's keys and list indices: ``"arm.joints[1].initial"`` →
    ``["arm", "joints", 1, "initial"]`` (the form error messages name a field by)."""
    steps: list[str | int] = []
    for part in field.split("."):
        match = _PART.match(part)
        if match is None:
            raise ScenarioError(f"{field}: '{part}' is not a key, or a key with [index]")
        steps.append(match.group(1))
        steps += [int(i) for i in re.findall(r"\d+", match.group(2))]
    return steps


def _not_a_section(field: str, node, name: str, key: str) -> ScenarioError:
    if isinstance(node, list):
        return ScenarioError(f"{field}: {name} is a list of entries; name one, as "
                             f"{name}[0].{key}")
    return ScenarioError(f"{field}: {name} is a value, not a section of the scenario")


def apply_combination(base: dict, fields, combination) -> dict:
    data = copy.deepcopy(base)
    for field, value in zip(fields, combination, strict=True):
        node, name = data, "the scenario"
        *parents, key = _steps(field)
        for step, after in zip(parents, [*parents[1:], key], strict=True):
            if isinstance(step, int):
                if not isinstance(node, list):
                    raise ScenarioError(f"{field}: {name} is not a list of entries")
                if step >= len(node):
                    raise ScenarioError(f"{field}: {name} has {len(node)} entries ([0] is the "
                                        "first)")
                node, name = node[step], f"{name}[{step}]"
                continue
            if not isinstance(node, dict):
                raise _not_a_section(field, node, name, step)
            node = node.setdefault(step, [] if isinstance(after, int) else {})
            name = step if name == "the scenario" else f"{name}.{step}"
        if isinstance(key, int):
            raise ScenarioError(f"{field}: a whole entry cannot be varied; vary one of its keys, "
                                f"as {field}.KEY")
        if not isinstance(node, dict):
            raise _not_a_section(field, node, name, key)
        node[key] = value
    if "name" in data:
        data["name"] = str(data["name"])
    return data


def _values(source: str, field: str, spec: Any) -> tuple:
    where = f"{source}: vary.{field}"
    if isinstance(spec, list):
        if not spec:
            raise ScenarioError(f"{where}: an empty list; give at least one value")
        return tuple(spec)
    if isinstance(spec, dict):
        unknown = set(spec) - {"start", "stop", "num"}
        missing = {"start", "stop", "num"} - set(spec)
        if unknown or missing:
            raise ScenarioError(f"{where}: a range is {{start, stop, num}}"
                                + (f"; unknown {', '.join(sorted(unknown))}" if unknown else "")
                                + (f"; missing {', '.join(sorted(missing))}" if missing else ""))
        num = spec["num"]
        if not isinstance(num, int) or isinstance(num, bool) or num < 1:
            raise ScenarioError(f"{where}.num: must be a whole number >= 1, got {num!r}")
        for k in ("start", "stop"):
            if not isinstance(spec[k], int | float) or isinstance(spec[k], bool):
                raise ScenarioError(f"{where}.{k}: must be a number, got {spec[k]!r}")
        return tuple(float(v) for v in np.linspace(spec["start"], spec["stop"], num))
    raise ScenarioError(f"{where}: give a list of values or {{start, stop, num}}, got "
                        f"{type(spec).__name__}")


def read_sweep(name_or_path: str | Path, *, force: bool = False) -> SweepSpec:
    """Read a built-in sweep by name, or a sweep file by path, and validate every combination.

    Raises
    ------
    ScenarioError
        One line: the file, the field (and the combination) and what is allowed.
    """
    key = str(name_or_path)
    builtin = _builtin_dir().joinpath(f"{key}.toml")
    path = Path(name_or_path)
    if not key.endswith(".toml") and "/" not in key and builtin.is_file():
        source, text, base_dir = f"{key} (built-in sweep)", builtin.read_text(), None
    elif path.is_file():
        source, text, base_dir = str(path), path.read_text(), path.parent
    else:
        names = ", ".join(builtin_sweeps())
        raise ScenarioError(f"{key}: no such sweep file, and not a built-in sweep ({names})")
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{source}: invalid TOML: {exc}") from None
    unknown = set(data) - {"scenario", "vary", "run", "name"}
    if unknown:
        raise ScenarioError(f"{source}: {sorted(unknown)[0]}: unknown key (a sweep has "
                            "scenario, [vary] and [run])")
    if "scenario" not in data or not isinstance(data["scenario"], str):
        raise ScenarioError(f"{source}: scenario: required, a built-in name or a file path")
    vary = data.get("vary")
    if not isinstance(vary, dict) or not vary:
        raise ScenarioError(f"{source}: vary: required, at least one field to vary")
    run = data.get("run", {})
    bad_run = set(run) - _RUN_KEYS
    if bad_run:
        raise ScenarioError(f"{source}: run.{sorted(bad_run)[0]}: unknown key (scheduler, "
                            "workers)")
    workers = run.get("workers", 2)
    if not isinstance(workers, int) or isinstance(workers, bool) or workers < 1:
        raise ScenarioError(f"{source}: run.workers: must be a whole number >= 1")
    target = data["scenario"]
    if base_dir is not None and (target.endswith(".toml") or "/" in target):
        target = str(Path(base_dir) / target)
    base, base_source, scenario_dir = read_toml(target)
    fields = tuple(vary)
    values = tuple(_values(source, f, vary[f]) for f in fields)
    spec = SweepSpec(name=str(data.get("name", Path(key).stem)), source=source, base=base,
                     base_source=base_source,
                     base_dir=None if scenario_dir is None else str(scenario_dir),
                     fields=fields, values=values, scheduler=str(run.get("scheduler", "local")),
                     workers=workers)
    if spec.size > MAX_COMBINATIONS and not force:
        raise ScenarioError(f"{source}: vary: {spec.size:,} combinations is more than "
                            f"{MAX_COMBINATIONS:,}; pass --force to plan them all")
    validate(spec)
    return spec


def validate(spec: SweepSpec) -> None:
    """Validate every combination as a scenario; the first bad one raises, naming it."""
    from ..validation import scenario_from_dict

    for combination in spec.combinations():
        shown = ", ".join(f"{f} = {v!r}" for f, v in zip(spec.fields, combination, strict=True))
        try:
            scenario_from_dict(spec.scenario_data(combination), spec.base_source,
                               spec.base_dir)
        except ScenarioError as exc:
            raise ScenarioError(f"{spec.source}: combination ({shown}): {exc}") from None
