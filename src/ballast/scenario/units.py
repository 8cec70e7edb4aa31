"""The unit of a scenario key, as the schema states it: the bracket of the comment beside
the field (``mass: Positive  # [kg]``), so that a sweep's axes and the docs' scenario
reference read one source.

``unit_of("payload.mass")`` is ``"kg"``; a key whose field has no bracket, or that is not
a field of the schema, has none (None).
"""

from __future__ import annotations

import ast
import inspect
import io
import re
import textwrap
import tokenize
import types
import typing
from functools import cache

from pydantic import BaseModel

from .schema import Scenario

__all__ = ["field_comments", "unit_of"]

_UNIT = re.compile(r"^\[([^\]]+)\]")


@cache
def field_comments(model: type[BaseModel]) -> dict[str, str]:
    """``{field: comment}`` of a pydantic model: the comment after each field in its class's
    source, "#" removed (and the comment-only lines that continue it), over the model's
    bases; a field without one is not a key."""
    out: dict[str, str] = {}
    for klass in reversed(model.__mro__):
        if not hasattr(klass, "model_fields") or klass.__module__.startswith("pydantic"):
            continue
        try:
            source = textwrap.dedent(inspect.getsource(klass))
        except (OSError, TypeError):
            continue
        comments = {tok.start[0]: tok.string.lstrip("#").strip()
                    for tok in tokenize.generate_tokens(io.StringIO(source).readline)
                    if tok.type == tokenize.COMMENT}
        lines = source.splitlines()
        body = ast.parse(source).body[0].body
        for i, node in enumerate(body):
            if not (isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name)):
                continue
            end = node.end_lineno
            if end not in comments:
                continue
            text = [comments[end]]
            stop = body[i + 1].lineno if i + 1 < len(body) else len(lines) + 1
            for line in range(end + 1, stop):
                if line in comments and lines[line - 1].strip().startswith("#"):
                    text.append(comments[line])
                else:
                    break
            out[node.target.id] = " ".join(text)
    return out


def _models(annotation) -> list[type[BaseModel]]:
    """The pydantic models an annotation may hold (unions, Optional, Annotated, tuples)."""
    origin = typing.get_origin(annotation)
    if origin is typing.Annotated:
        return _models(typing.get_args(annotation)[0])
    if origin in (typing.Union, types.UnionType, tuple, list):
        return [m for arg in typing.get_args(annotation) for m in _models(arg)]
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return [annotation]
    return []


def unit_of(key: str, model: type[BaseModel] = Scenario) -> str | None:
    """The unit of a dotted scenario key (``"motion.max_decel"`` → ``"m/s²"``), or None.

    A section that may hold one of several kinds (``motion``: s-curve, path, ...) is
    searched in each; the first kind that has the field gives its unit.
    """
    head, _, rest = key.partition(".")
    head = head.split("[", 1)[0]  # an entry of a list of tables: arm.joints[1].initial
    field = model.model_fields.get(head)
    if field is None:
        return None
    if not rest:
        match = _UNIT.match(field_comments(model).get(head, ""))
        return match.group(1) if match else None
    for inner in _models(field.annotation):
        unit = unit_of(rest, inner)
        if unit is not None:
            return unit
    return None
