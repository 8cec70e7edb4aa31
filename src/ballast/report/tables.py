"""HTML tables of numbers with their units: names, units and digits from
:mod:`ballast.output.labels`, the same as the terminal's. Each value cell keeps its key in
``data-key``."""

from __future__ import annotations

import html

from ..output.labels import format_value, label

__all__ = ["quantity_table", "scalars"]


def scalars(record: dict, flatten: bool = False, prefix: str = "") -> dict:
    """The numbers, booleans, strings and None of ``record`` (a JSON object); with
    ``flatten`` one level of nested objects too, as ``key.inner``; lists left out."""
    out = {}
    for key, value in record.items():
        if isinstance(value, dict) and flatten and not prefix:
            out |= scalars(value, True, f"{key}.")
        elif isinstance(value, int | float | str | bool) or value is None:
            out[f"{prefix}{key}"] = value
    return out


def quantity_table(rows: dict, table_id: str) -> str:
    """A two-column table of ``rows`` ({key: SI value}): the name spelled out, the value
    with its unit."""
    body = "".join(f'<tr><th>{html.escape(label(k))}</th><td data-key="{html.escape(k)}">'
                   f"{html.escape(format_value(k, v))}</td></tr>" for k, v in rows.items())
    return f'<table id="{table_id}">{body}</table>'
