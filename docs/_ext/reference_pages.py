"""The generated reference pages: the scenario file's keys and the command line.

Both are written as Markdown (MyST) from what ballast itself validates and parses, at
every build, so that they cannot drift from the program:

- :func:`scenario_reference` walks the JSON Schema of :func:`ballast.scenario.schema.
  scenario_json_schema` (the pydantic models' types, ranges, defaults and allowed values)
  and takes each key's unit and meaning from the field's ``description`` when the model
  has one, else from the comment beside the field in the schema's source (``mass:
  Positive  # [kg]``);
- :func:`cli_reference` walks the click command that typer builds from ``ballast.cli``.

Neither imports Sphinx: ``tests/docs`` imports this module to check what it writes.
"""

from __future__ import annotations

import inspect
import json
import re
from dataclasses import dataclass, field

# The pages a former "SPEC §N" stands for (the internal specification's sections, which
# users do not have): a reference left in a docstring or a comment becomes a link.
SPEC_PAGES = {
    "1": "/explanation/how-it-works", "2": "/explanation/paper-robot",
    "3": "/explanation/how-it-works", "4": "/explanation/how-it-works",
    "5": "/explanation/how-it-works", "6": "/reference/scenario", "7": "/guide/paper",
    "8": "/guide/urdf", "9": "/guide/task", "10": "/guide/fastest", "11": "/guide/sweeps",
    "12": "/guide/level3", "13": "/guide/estop", "14": "/guide/limits", "15": "/guide/bags",
    "16": "/guide/online", "17": "/guide/node", "18": "/guide/terrain",
    "19": "/guide/collisions",
}
_SPEC = re.compile(r"SPEC §(\d+)(?:'s)?(?:\s*(?:,|and)\s*§(\d+))?")
_DOCS_HINT = re.compile(r"\bdocs: ((?:guide|reference|explanation)/[\w-]+)")
_ROLE = re.compile(r":(?:py:)?(\w+):`([^`]+)`")
_LITERAL = re.compile(r"``(.+?)``")


def spec_to_rst(text: str) -> str:
    """``SPEC §N`` (and ``SPEC §N, §M``) as ``:doc:`` references to the pages that hold it."""
    def one(m: re.Match) -> str:
        return ", ".join(f":doc:`{SPEC_PAGES[n]}`" for n in m.groups() if n and n in SPEC_PAGES) \
            or m.group(0)

    return _SPEC.sub(one, text)


def rst_to_myst(text: str) -> str:
    """A docstring's or comment's reStructuredText as MyST Markdown: ``lit`` → `lit`, roles
    :doc:`x` → {doc}`x` (other roles as code), SPEC and "docs:" references as links."""
    text = spec_to_rst(text)

    def role(m: re.Match) -> str:
        name, target = m.groups()
        if name == "doc":
            return f"{{doc}}`{target}`"
        return f"`{target.lstrip('~.')}`"

    text = _ROLE.sub(role, text)
    text = _LITERAL.sub(lambda m: f"`{m.group(1)}`", text)
    return text


def _escape(text: str) -> str:
    """Markdown of plain text (help strings): what would be read as HTML, emphasis or a table
    cell's end is escaped; backtick spans are kept."""
    parts = re.split(r"(`[^`]*`)", text)
    out = []
    for i, part in enumerate(parts):
        if i % 2:
            out.append(part)
        else:
            out.append(part.replace("\\", "\\\\").replace("<", "&lt;").replace(">", "&gt;")
                       .replace("*", "\\*").replace("|", "\\|"))
    return "".join(out)


def _cell(text: str) -> str:
    return " ".join(text.split()).replace("|", "\\|")


# ---------------------------------------------------------------------------------------
# the scenario file


@dataclass
class Key:
    name: str
    kind: str  # its type and allowed values, in the file's terms
    default: str  # "required", "—" (optional, no default) or the default as TOML
    meaning: str


@dataclass
class Section:
    header: str  # "[vehicle]", "[[arm.joints]]", '[motion] kind = "path"', "" (top level)
    path: str  # "vehicle", "arm.joints", "motion", ""
    text: str  # the model's docstring, as Markdown
    required: bool
    keys: list[Key] = field(default_factory=list)


def _toml(value) -> str:
    if value is None:
        return "—"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)
    if isinstance(value, list | tuple):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{k} = {_toml(v)}" for k, v in value.items()) + "}" \
            if value else "{}"
    return repr(value) if isinstance(value, float) else str(value)


def _number_range(s: dict) -> str:
    bounds = []
    if "exclusiveMinimum" in s:
        bounds.append(f"> {s['exclusiveMinimum']:g}")
    if "minimum" in s:
        bounds.append(f"≥ {s['minimum']:g}")
    if "exclusiveMaximum" in s:
        bounds.append(f"< {s['exclusiveMaximum']:g}")
    if "maximum" in s:
        bounds.append(f"≤ {s['maximum']:g}")
    return ", ".join(bounds)


def _describe(s: dict, headers: dict) -> str:
    """A JSON Schema's type as the scenario file spells it (``headers``: a model's table)."""
    if "$ref" in s:
        return f"table `{headers.get(s['$ref'], s['$ref'])}`"
    if "const" in s:
        return f"`{_toml(s['const'])}`"
    if "enum" in s:
        return "one of " + ", ".join(f"`{_toml(v)}`" for v in s["enum"])
    if "anyOf" in s:
        options = [o for o in s["anyOf"] if o.get("type") != "null"]
        return " or ".join(_describe(o, headers) for o in options)
    t = s.get("type")
    if t in ("number", "integer"):
        word = "number" if t == "number" else "integer"
        rng = _number_range(s)
        return f"{word} ({rng})" if rng else word
    if t == "boolean":
        return "`true` or `false`"
    if t == "string":
        extra = []
        if "pattern" in s:
            extra.append(f"matching `{s['pattern']}`")
        elif s.get("minLength"):
            extra.append("not empty")
        return "string" + (f" ({', '.join(extra)})" if extra else "")
    if t == "array":
        if "prefixItems" in s:
            inner = [_describe(i, headers) for i in s["prefixItems"]]
            if len(set(inner)) == 1:
                return f"[{len(inner)} × {inner[0]}]"
            return "[" + ", ".join(inner) + "]"
        items = s.get("items", {})
        if "$ref" in items:
            return f"array of tables `{headers.get(items['$ref'], items['$ref'])}`"
        size = []
        if "minItems" in s:
            size.append(f"at least {s['minItems']}")
        if "maxItems" in s:
            size.append(f"at most {s['maxItems']}")
        return f"list of {_describe(items, headers)}" + (f" ({', '.join(size)})" if size else "")
    if t == "object":
        extra = s.get("additionalProperties")
        if isinstance(extra, dict):
            return f"table of name = {_describe(extra, headers)}"
        return "table"
    return "value"


# What a key means where its model says nothing (no description, no comment beside the
# field): keyed by the key's dotted path; tests/docs checks that each names a key the
# schema has, so that none outlives its key.
MEANINGS = {
    "name": "the scenario's name: the default output folder `runs/<name>`, and the figures' "
            "titles",
    "arm.joints.name": "the joint's name: `plan.csv`'s column `q_<name>`",
    "robot.ballast_joints": "the joints the planner moves: revolute, continuous or prismatic; "
                            "their order is `plan.csv`'s",
    "robot.payload.link": "the link the point mass is fixed to",
    "task.kind": '`"hold"`: keep the endpoint where the initial posture puts it; '
                 '`"trajectory"`: follow `file`; `"path"`: `waypoints` in the world '
                 '(`frame = "world"`)',
    "task.frame": '`"vehicle"`: the task in O\', the drive given (level 2); `"world"`: in '
                  "O-XYZ, the vehicle's motion derived (level 3)",
    "force.frame": "the frame `value` and `moment` are given in: the world (O-XYZ), the "
                   "vehicle (O') or the endpoint link's",
    "terrain.ramps": "`[s0, s1, grade]` segments [m, m, %] along the drive's first leg, "
                     "negative downhill",
    "terrain.file": "a `.npy` grid of heights [m], rows along y, relative to the scenario file",
    "obstacle.shape": "box: `size = [x, y, z]` sides; sphere: `[radius]`; cylinder: "
                      "`[radius, length]` [m]",
    "obstacle.frame": "`pose` in the world (O-XYZ) or on the vehicle (O')",
    "solver.max_iterations": "the nonlinear loop's iterations at most",
}


def _model_of(name: str):
    from ballast.scenario import schema as module

    return getattr(module, name, None)


def _key_rows(spec: dict, model, path: str, headers: dict) -> list[Key]:
    from ballast.scenario.units import field_comments  # the one reader of the fields' comments

    comments = field_comments(model) if model is not None else {}
    fields = getattr(model, "model_fields", {})
    rows = []
    required = set(spec.get("required", ()))
    for name, s in spec.get("properties", {}).items():
        dotted = f"{path}.{name}" if path else name
        described = (fields[name].description if name in fields else None) or \
            s.get("description") or comments.get(name) or MEANINGS.get(dotted, "")
        if not described and _refs(s):
            described = "the section " + " or ".join(
                f"`{headers[r]}`" for r in _refs(s) if r in headers)
        elif not described and "const" in s:
            described = "selects this form of the section"
        if _refs(s):
            default = "required" if name in required else "optional section"
        elif name in required:
            default = "required"
        elif s.get("default") is not None:
            default = f"`{_toml(s['default'])}`"
        else:
            default = "—"
        rows.append(Key(name, _describe(s, headers), default, rst_to_myst(described)))
    return rows


def _refs(s: dict) -> list[str]:
    """The models a property's schema names (a section, a union's variants, a list's items)."""
    if "$ref" in s:
        return [s["$ref"]]
    if "oneOf" in s:
        return [o["$ref"] for o in s["oneOf"] if "$ref" in o]
    if "anyOf" in s:
        return [r for o in s["anyOf"] for r in _refs(o)]
    if s.get("type") == "array" and "$ref" in s.get("items", {}):
        return [s["items"]["$ref"]]
    return []


def _tables(schema: dict):
    """``(path, ref, header, required)`` of every table the file may have, parents first."""
    defs = schema.get("$defs", {})

    def visit(path: str, s: dict, required: bool):
        refs = _refs(s)
        many = s.get("type") == "array"
        for ref in refs:
            spec = defs[ref.rsplit("/", 1)[-1]]
            header = f"[[{path}]]" if many else f"[{path}]"
            kind = spec.get("properties", {}).get("kind", {})
            if len(refs) > 1 and "const" in kind:
                header += f" kind = {_toml(kind['const'])}"
            yield path, ref, header, required
            for key, sub in spec.get("properties", {}).items():
                yield from visit(f"{path}.{key}", sub, key in spec.get("required", ()))

    for key, s in schema["properties"].items():
        yield from visit(key, s, key in schema.get("required", ()))


def scenario_sections(schema: dict | None = None) -> list[Section]:
    """Every table of the scenario file, in the order of the file's sections, each with its
    keys (see the module's docstring)."""
    if schema is None:
        from ballast.scenario.schema import scenario_json_schema

        schema = scenario_json_schema()
    defs = schema.get("$defs", {})
    tables = list(_tables(schema))
    headers: dict[str, str] = {}
    for _, ref, header, _ in tables:
        headers.setdefault(ref, header)
    top = Section("", "", "The file's own keys, outside any table, and its sections.", True)
    top.keys = _key_rows(schema, _model_of("Scenario"), "", headers)
    sections = [top]
    for path, ref, header, required in tables:
        name = ref.rsplit("/", 1)[-1]
        model = _model_of(name)
        doc = inspect.getdoc(model) if model is not None else defs[name].get("description", "")
        section = Section(header, path, rst_to_myst(doc or ""), required)
        section.keys = _key_rows(defs[name], model, path, headers)
        sections.append(section)
    return sections


def scenario_reference(schema: dict | None = None) -> str:
    """The scenario reference's generated part, as Markdown (headings from level 2)."""
    out = []
    for s in scenario_sections(schema):
        title = "Top-level keys" if not s.header else f"`{s.header}`"
        label = "scenario-" + (re.sub(r"[^a-z0-9]+", "-", s.header.lower()).strip("-") or "top")
        out.append(f"({label})=\n## {title}\n")
        if s.header:
            status = "Required" if s.required else "Optional"
            out.append(f"*{status}.* {s.text}\n")
        else:
            out.append(f"{s.text}\n")
        out.append("| key | type and allowed values | default | unit and meaning |")
        out.append("|---|---|---|---|")
        for k in s.keys:
            out.append(f"| `{k.name}` | {_cell(k.kind)} | {_cell(k.default)} | "
                       f"{_cell(k.meaning)} |")
        out.append("")
    return "\n".join(out)


# ---------------------------------------------------------------------------------------
# the command line


def _command():
    import typer

    from ballast.cli import app

    return typer.main.get_command(app)


def cli_reference(command=None) -> str:
    """The command reference's generated part, as Markdown: every command of ``ballast``
    with its usage, its help and a table of its arguments and options."""
    import click

    root = _command() if command is None else command
    ctx = click.Context(root, info_name="ballast")
    out = [f"`ballast` — {_escape(root.help or '')}\n"]
    out += _param_table(root, ctx)
    names = root.list_commands(ctx)
    for name in names:
        cmd = root.get_command(ctx, name)
        if cmd is None or cmd.hidden:
            continue
        sub = click.Context(cmd, info_name=name, parent=ctx)
        out.append(f"(cli-{name})=\n## `ballast {name}`\n")
        usage = cmd.get_usage(sub).replace("Usage: ", "")
        if cmd.context_settings.get("ignore_unknown_options"):
            usage += " [ROS ARGUMENTS]..."
        out.append(f"```text\n{usage}\n```\n")
        helptext = inspect.cleandoc(cmd.help or "")
        for para in helptext.split("\n\n"):
            out.append(_link_docs(_escape(" ".join(para.split()))) + "\n")
        out += _param_table(cmd, sub)
    return "\n".join(out)


def _link_docs(text: str) -> str:
    """A help text's "docs: PAGE" as a link (help texts name no SPEC §N: tests/test_layout.py)."""
    return _DOCS_HINT.sub(lambda m: f"docs: {{doc}}`/{m.group(1)}`", text)


def _param_table(cmd, ctx) -> list[str]:
    rows = []
    for p in cmd.params:
        record = p.get_help_record(ctx)
        if record is None:
            continue
        names, helptext = record
        kind = "argument" if p.param_type_name == "argument" else "option"
        rows.append(f"| `{names}` | {kind} | {_link_docs(_cell(_escape(helptext)))} |")
    rows.append("| `--help` | option | Show the command's help and exit. |")
    return ["| argument or option | | what it does |", "|---|---|---|", *rows, ""]
