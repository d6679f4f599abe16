"""Command lines from CleanRL-style ``@dataclass Args`` (``uavmulti train`` and ``train/``).

One argparse parser is generated from a dataclass: one ``--flag`` per field (underscores become
dashes), its type and default, and the docstring under the field as its help. Field types:
``str``, ``int``, ``float`` (optionally ``| None``), ``bool`` and ``list[str]``. ``bool`` fields
become ``--x/--no-x`` switches, except fields named ``no_*``, which are plain ``--no-*`` flags;
``list[str]`` fields are repeatable flags (``--set a=1 --set b=2``). A field's metadata
may add: ``"choices"`` (the values allowed), ``"type"`` (an argparse type that checks the value,
e.g. :func:`uavmulti.arg_types.non_negative_int`, instead of the bare ``int``),
``"metavar"``, and ``"help_values"``: a function returning a mapping that the docstring is
formatted with (``str.format_map``) when the parser is built, so a help text can quote values
that live elsewhere (``{generalist.pretrain_steps:,}``). Fields named in ``positional`` become
positional arguments. The flags depend on nothing but the dataclass (the standard library only).
"""

from __future__ import annotations

import argparse
import ast
import dataclasses
import inspect
import textwrap
import typing
from collections.abc import Sequence
from typing import Any, TypeVar

__all__ = ["add_dataclass_arguments", "field_docs", "from_namespace", "parse_dataclass"]

T = TypeVar("T")


def field_docs(cls: type) -> dict[str, str]:
    """The docstring under each field of a dataclass, its own or inherited (the nearest wins)."""
    docs: dict[str, str] = {}
    for klass in reversed(cls.__mro__):
        if not dataclasses.is_dataclass(klass):
            continue
        tree = ast.parse(textwrap.dedent(inspect.getsource(klass)))
        body = tree.body[0].body  # type: ignore[attr-defined]
        for node, nxt in zip(body, body[1:], strict=False):
            if (
                isinstance(node, ast.AnnAssign)
                and isinstance(node.target, ast.Name)
                and isinstance(nxt, ast.Expr)
                and isinstance(nxt.value, ast.Constant)
                and isinstance(nxt.value.value, str)
            ):
                docs[node.target.id] = " ".join(nxt.value.value.split())
    return docs


def _kind(tp: Any) -> tuple[type, bool]:
    """(base type, is a list) of a field's annotation; ``X | None`` is ``X``."""
    args = [a for a in typing.get_args(tp) if a is not type(None)]
    if typing.get_origin(tp) in (list, Sequence):
        return (args[0] if args else str), True
    if args and typing.get_origin(tp) is not None:  # a Union / Optional
        return _kind(args[0])
    return tp, False


def _help(f: dataclasses.Field, doc: str | None) -> str | None:
    """A field's help: its docstring, formatted with its ``help_values`` (``%`` escaped for
    argparse)."""
    values = f.metadata.get("help_values")
    if doc is not None and values is not None:
        doc = doc.format_map(values())
    return None if doc is None else doc.replace("%", "%%")


def add_dataclass_arguments(
    parser: argparse.ArgumentParser, cls: type, positional: Sequence[str] = ()
) -> argparse.ArgumentParser:
    """Add one argument per field of the dataclass ``cls`` to ``parser``; return ``parser``."""
    docs = field_docs(cls)
    hints = typing.get_type_hints(cls)
    for f in dataclasses.fields(cls):  # type: ignore[arg-type]
        base, many = _kind(hints[f.name])
        help_ = _help(f, docs.get(f.name))
        check = f.metadata.get("type", base)
        choices = f.metadata.get("choices")
        default = (
            f.default_factory()  # type: ignore[misc]
            if f.default_factory is not dataclasses.MISSING
            else f.default
        )
        if f.name in positional:
            parser.add_argument(f.name, type=check, choices=choices, help=help_)
            continue
        flag = "--" + f.name.replace("_", "-")
        if base is bool and f.name.startswith("no_"):  # --no-x would read as x=False
            parser.add_argument(flag, action="store_true", default=default, help=help_)
        elif base is bool:
            parser.add_argument(
                flag, action=argparse.BooleanOptionalAction, default=default, help=help_
            )
        elif many:
            parser.add_argument(
                flag,
                dest=f.name,
                action="append",
                type=check,
                default=list(default),
                metavar=f.metadata.get("metavar", f.name.upper()),
                help=help_,
            )
        else:
            parser.add_argument(flag, type=check, default=default, choices=choices, help=help_)
    return parser


def from_namespace(cls: type[T], ns: argparse.Namespace) -> T:
    """An instance of the dataclass ``cls`` from the parsed arguments of its fields."""
    values = vars(ns)
    return cls(**{f.name: values[f.name] for f in dataclasses.fields(cls) if f.name in values})  # type: ignore[arg-type]


class _DefaultsFormatter(argparse.HelpFormatter):
    """Shows a flag's default unless it is None, False, empty or its help already names one."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        default = action.default
        if (
            action.option_strings
            and "default" not in text
            and not (default is None or default is False or default == [])
            and default is not argparse.SUPPRESS
        ):
            text += " (default: %(default)s)"
        return text


def parse_dataclass(cls: type[T], argv: list[str] | None = None, description: str = "") -> T:
    """Parse ``argv`` (default ``sys.argv[1:]``) into an instance of the dataclass ``cls``."""
    parser = argparse.ArgumentParser(description=description, formatter_class=_DefaultsFormatter)
    add_dataclass_arguments(parser, cls)
    return from_namespace(cls, parser.parse_args(argv))
