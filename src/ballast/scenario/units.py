"""The unit of a scenario key, as the schema states it: the bracket of the comment beside
the field (``mass: Positive  # [kg]``), so that a sweep's axes and the docs' scenario
reference read one source.

``unit_of("payload.mass")`` is ``"kg"``; a key whose field has no bracket, or that is not
a field of the schema, has none (None).
"""

from __future__ import annotations

import inspect
import io
import re
import tokenize
import types
import typing
from functools import cache

from pydantic import BaseModel

from .schema import Scenario

__all__ = ["field_comments", "unit_of"]

_UNIT = re.compile(r"^#\s*\[([^\]]+)\]")


@cache
def field_comments(model: type[BaseModel]) -> dict[str, str]:
    """``{field: comment}`` of a pydantic model's fields declared on its own class body,
    from the comment on the field's line ("" where none; inherited fields from their
    class)."""
    comments: dict[str, str] = {}
    for klass in reversed(model.__mro__):
        if not (isinstance(klass, type) and issubclass(klass, BaseModel)) or klass is BaseModel:
            continue
        try:
            source = inspect.getsource(klass)
        except (OSError, TypeError):
            continue
        tokens = list(tokenize.generate_tokens(io.StringIO(source).readline))
        by_line = {tok.start[0]: tok.string for tok in tokens if tok.type == tokenize.COMMENT}
        for k, tok in enumerate(tokens[:-1]):  # NAME at the body's indent, then ":"
            if (tok.type == tokenize.NAME and tok.start[1] == 4 and tokens[k + 1].string == ":"
                    and tok.string in klass.model_fields):
                comments[tok.string] = by_line.get(tok.start[0], "")
    return comments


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
