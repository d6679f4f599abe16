"""The scenario error and its one-line messages.

Every problem with a scenario file or an override ends as a :class:`ScenarioError` whose text is
one line: the source (a file, or ``scenario 'x' with overrides``), the field path
(``users.clusters[0].variance``) and what was expected. :func:`validation_message` turns a
pydantic :class:`~pydantic.ValidationError` into that line.
"""

from __future__ import annotations

import reprlib
from typing import Any, get_args

from pydantic import BaseModel, ValidationError

__all__ = ["FieldRuleError", "ScenarioError", "one_line", "short_repr", "validation_message"]

#: The longest rendering of a bad value quoted in a message (longer ones are cut with "...").
MAX_QUOTED_CHARS = 80

_TYPE_TAGS = frozenset({"float", "int", "str", "bool", "none"})


class ScenarioError(ValueError):
    """A scenario file or override is invalid. ``str(err)`` is one line: file, field, expectation."""


class FieldRuleError(ValueError):
    """A rule across fields failed; the message starts with the field path(s) (``uavs.start[0]:``).

    Raised inside the schema's validators; :func:`validation_message` puts the source before it.
    """


def one_line(message: str) -> str:
    """``message`` with every run of whitespace (newlines included) folded to one space."""
    return " ".join(message.split())


_REPR = reprlib.Repr()
_REPR.maxlevel, _REPR.maxlist, _REPR.maxdict, _REPR.maxstring = 2, 4, 4, MAX_QUOTED_CHARS
_REPR.maxother = MAX_QUOTED_CHARS


def short_repr(value: Any) -> str:
    """``repr(value)``, cut to :data:`MAX_QUOTED_CHARS` characters (without walking a huge
    structure: nested containers are shown to two levels)."""
    try:
        text = _REPR.repr(value)
    except ValueError:  # an int too long for repr (Python's digit limit)
        text = f"<an integer of about {value.bit_length() * 0.30103:.0f} digits>"
    if len(text) > MAX_QUOTED_CHARS:
        text = text[: MAX_QUOTED_CHARS - 3] + "..."
    return text


def _field_parts(loc: tuple[Any, ...]) -> list[str | int]:
    """The user-visible parts of a pydantic error location (union-member tags dropped)."""
    out: list[str | int] = []
    for part in loc:
        if isinstance(part, int):
            out.append(part)
        elif isinstance(part, str) and part.isidentifier() and part not in _TYPE_TAGS:
            out.append(part)
        # else: pydantic's union-member tags (``constrained-float``, ``tuple[...]``, ...)
    return out


def format_loc(loc: tuple[Any, ...]) -> str:
    """``("users", "clusters", 0, "mean")`` -> ``users.clusters[0].mean``."""
    out = ""
    for part in _field_parts(loc):
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += ("." if out else "") + part
    return out


def _models_in(ann: Any, tag: str | None = None) -> list[tuple[str | None, type[BaseModel]]]:
    """The model classes of an annotation (through ``list[...]``, ``X | None``, ``Annotated``),
    each with the union-member tag that marks it in error locations (None where untagged)."""
    if isinstance(ann, type) and issubclass(ann, BaseModel):
        return [(tag, ann)]
    for meta in getattr(ann, "__metadata__", ()):
        if isinstance(getattr(meta, "tag", None), str):
            tag = meta.tag
    out: list[tuple[str | None, type[BaseModel]]] = []
    for arg in get_args(ann):
        out += _models_in(arg, tag)
    return out


def _allowed_fields(root: type[BaseModel], loc: tuple[Any, ...]) -> list[str]:
    """Field names of the model that holds the (unknown) last field of ``loc``."""
    model: Any = root
    parts = list(loc[:-1])
    i = 0
    while i < len(parts):
        part = parts[i]
        i += 1
        if isinstance(part, int) or part not in _field_parts((part,)):
            continue
        field = getattr(model, "model_fields", {}).get(part)
        if field is None:
            return []
        found = _models_in(field.annotation)
        if not found:
            return []
        model = found[0][1]
        tagged = {t: cls for t, cls in found if t is not None}
        if i < len(parts) and parts[i] in tagged:  # the union member the value was read as
            model = tagged[parts[i]]
            i += 1
    return list(getattr(model, "model_fields", {}))


def _pick_error(errors: list[Any]) -> Any:
    """The most telling error: among the union members tried for one field, prefer a failed
    constraint (``greater_than``, ...) over a type mismatch of another member."""
    first = errors[0]
    head = _field_parts(tuple(first["loc"]))
    same = [e for e in errors if _field_parts(tuple(e["loc"]))[: len(head)] == head]
    for e in same:
        if not str(e["type"]).endswith(("_type", "_parsing")) and e["type"] != "literal_error":
            return e
    return first


def validation_message(exc: ValidationError, source: str, root: type[BaseModel]) -> str:
    """One line for a failed validation of ``root`` read from ``source``."""
    err = _pick_error(exc.errors())
    msg = str(err["msg"]).removeprefix("Value error, ")
    loc = format_loc(tuple(err["loc"]))
    if err["type"] == "extra_forbidden":
        allowed = _allowed_fields(root, tuple(err["loc"]))
        msg = "unknown field" + (f" (expected one of: {', '.join(allowed)})" if allowed else "")
    elif err["type"] == "missing":
        msg = "required field is missing"
    elif err["type"] == "finite_number":
        msg = f"expected a finite number (got {short_repr(err.get('input'))})"
    elif "input" in err and err["type"] not in ("value_error",):
        msg = f"{msg} (got {short_repr(err['input'])})"
    rule = err.get("ctx", {}).get("error") if err["type"] == "value_error" else None
    if isinstance(rule, FieldRuleError):  # cross-field checks carry their own path
        return one_line(f"{source}: {rule}")
    return one_line(f"{source}: {loc or '<root>'}: {msg}")
