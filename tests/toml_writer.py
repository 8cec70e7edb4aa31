"""Enough of a TOML writer for the scenarios the tests edit as dicts and write back."""

from __future__ import annotations

import re

_BARE = re.compile(r"^[A-Za-z0-9_-]+$")


def _key(k: str) -> str:
    return k if _BARE.match(k) else f'"{k}"'


def _value(v) -> str:
    if isinstance(v, str):
        return f'"{v}"'
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, list | tuple):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    return repr(float(v)) if isinstance(v, float) else repr(v)


def dumps(data: dict) -> str:
    """TOML text of nested tables, arrays of tables (lists of dicts), scalars and arrays."""
    lines: list[str] = []

    def emit(prefix: str, table: dict, header: str | None) -> None:
        if header:
            lines.append(header)
        for k, v in table.items():
            if not isinstance(v, dict) and not (isinstance(v, list) and v
                                                and all(isinstance(x, dict) for x in v)):
                lines.append(f"{_key(k)} = {_value(v)}")
        for k, v in table.items():
            name = f"{prefix}.{_key(k)}" if prefix else _key(k)
            if isinstance(v, dict):
                emit(name, v, f"\n[{name}]")
            elif isinstance(v, list) and v and all(isinstance(x, dict) for x in v):
                for item in v:
                    emit(name, item, f"\n[[{name}]]")

    emit("", data, None)
    return "\n".join(lines) + "\n"
