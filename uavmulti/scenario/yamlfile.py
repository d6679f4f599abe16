"""Reading a scenario file's YAML strictly: plain data, no surprises.

:func:`read_yaml_file` reads at most :data:`~.limits.MAX_FILE_BYTES` of UTF-8 from a regular
file and parses it with a safe loader that builds only mappings, lists, strings, numbers,
booleans and null, and refuses, with the line: duplicate keys, YAML aliases (``*name``, which
can expand a small file into an enormous document) and merge keys (``<<``), nesting deeper than
:data:`~.limits.MAX_DEPTH`, and any other tag (``!!python/...``, ``!!binary``, ``!!set``,
``!!timestamp``; a date-like value is read as a string). :func:`parse_value` reads one value of
a ``--set`` option with the same rules. Errors are :class:`ScenarioError`, one line.
"""

from __future__ import annotations

import os
import re
import stat
from pathlib import Path
from typing import Any

import yaml

from .errors import ScenarioError, one_line, short_repr
from .limits import MAX_DEPTH, MAX_FILE_BYTES

__all__ = ["StrictLoader", "parse_value", "read_yaml_file"]

_MERGE_TAG = "tag:yaml.org,2002:merge"
_PLAIN_TAGS = frozenset(
    f"tag:yaml.org,2002:{t}" for t in ("null", "bool", "int", "float", "str", "seq", "map")
)


class _Refused(yaml.MarkedYAMLError):
    """A construct the strict loader does not accept (with the place it was found)."""


class StrictLoader(yaml.SafeLoader):
    """``yaml.SafeLoader`` limited to plain data (module docstring)."""

    # no implicit timestamps: a date-like scalar stays a string
    yaml_implicit_resolvers = {
        ch: [(tag, rx) for tag, rx in resolvers if tag != "tag:yaml.org,2002:timestamp"]
        for ch, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()
    }
    yaml_constructors = {
        tag: fn
        for tag, fn in yaml.SafeLoader.yaml_constructors.items()
        if tag in _PLAIN_TAGS or tag is None  # None: an unknown tag is an error
    }

    def __init__(self, stream: str) -> None:
        super().__init__(stream)
        self._depth = 0

    def compose_node(self, parent: Any, index: Any) -> Any:
        if self.check_event(yaml.AliasEvent):
            event = self.peek_event()
            raise _Refused(
                None, None, f"YAML aliases (*{event.anchor}) are not allowed", event.start_mark
            )
        self._depth += 1
        try:
            if self._depth > MAX_DEPTH:
                mark = self.peek_event().start_mark
                raise _Refused(None, None, f"nested deeper than {MAX_DEPTH} levels", mark)
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1

    def construct_mapping(self, node: Any, deep: bool = False) -> dict[Any, Any]:
        if not isinstance(node, yaml.MappingNode):
            return super().construct_mapping(node, deep=deep)
        seen: dict[Any, int] = {}
        for key_node, _ in node.value:
            if key_node.tag == _MERGE_TAG:
                raise _Refused(
                    None, None, "YAML merge keys (<<) are not allowed", key_node.start_mark
                )
            key = self.construct_object(key_node, deep=True)
            try:
                first = seen.get(key)
            except TypeError:
                raise _Refused(
                    None, None, "a mapping key must be a plain value", key_node.start_mark
                ) from None
            if first is not None:
                raise _Refused(
                    None,
                    None,
                    f"duplicate key {short_repr(key)} (first given on line {first})",
                    key_node.start_mark,
                )
            seen[key] = key_node.start_mark.line + 1
        return super().construct_mapping(node, deep=deep)

    def construct_yaml_int(self, node: Any) -> int:
        try:
            return super().construct_yaml_int(node)
        except ValueError:  # more digits than Python converts
            raise _Refused(None, None, "an integer with too many digits", node.start_mark) from None


StrictLoader.add_constructor("tag:yaml.org,2002:int", StrictLoader.construct_yaml_int)
# YAML 1.1 reads ``1e3`` and ``1.0e300`` (no sign after the e) as strings; read them as numbers,
# as YAML 1.2 and JSON do
StrictLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$"),
    list("-+0123456789."),
)


def _where(exc: yaml.YAMLError) -> str:
    mark = getattr(exc, "problem_mark", None) or getattr(exc, "context_mark", None)
    if mark is None:
        return ""
    return f" at line {mark.line + 1}, column {mark.column + 1}"


def _yaml_message(exc: yaml.YAMLError) -> str:
    if isinstance(exc, yaml.reader.ReaderError):
        ch = exc.character
        return (
            f"not a text file (control character U+{ord(ch) if isinstance(ch, str) else ch:04X} "
            f"at character {exc.position})"
        )
    problem = getattr(exc, "problem", None) or str(exc)
    syntax = isinstance(exc, (yaml.scanner.ScannerError, yaml.parser.ParserError))
    kind = "YAML syntax error" if syntax else "YAML error"
    return f"{kind}{_where(exc)}: {problem}"


def parse_text(text: str, source: str) -> Any:
    """Parse YAML ``text`` with :class:`StrictLoader`; errors name ``source``."""
    loader = None
    try:
        loader = StrictLoader(text)  # checks every character
        return loader.get_single_data()
    except yaml.YAMLError as exc:
        raise ScenarioError(one_line(f"{source}: {_yaml_message(exc)}")) from None
    except RecursionError:  # not expected (the depth is limited), but never a traceback
        raise ScenarioError(f"{source}: YAML error: nested too deeply") from None
    finally:
        if loader is not None:
            loader.dispose()


def parse_value(raw: str, source: str) -> Any:
    """One YAML value (a ``--set`` option), read with the rules of a scenario file."""
    if len(raw.encode("utf-8", "surrogatepass")) > MAX_FILE_BYTES:
        raise ScenarioError(f"{source}: the value is longer than {MAX_FILE_BYTES} bytes")
    return parse_text(raw, source)


def read_yaml_file(path: Path, max_bytes: int = MAX_FILE_BYTES, what: str = "scenario file") -> Any:
    """The YAML document of the regular file ``path`` (module docstring); ``max_bytes`` and
    ``what`` for other files read with the same rules (a buildings map)."""
    try:
        st = os.stat(path)
    except OSError as exc:
        raise ScenarioError(f"{path}: cannot read file ({exc.strerror or exc})") from None
    if stat.S_ISDIR(st.st_mode):
        raise ScenarioError(f"{path}: is a directory, not a {what}")
    if not stat.S_ISREG(st.st_mode):
        raise ScenarioError(f"{path}: not a regular file (a device, pipe or socket)")
    if st.st_size > max_bytes:
        raise ScenarioError(
            f"{path}: the file has {st.st_size} bytes, more than a {what} may have "
            f"({max_bytes} bytes)"
        )
    try:
        with open(path, "rb") as fh:
            data = fh.read(max_bytes + 1)
    except OSError as exc:
        raise ScenarioError(f"{path}: cannot read file ({exc.strerror or exc})") from None
    if len(data) > max_bytes:  # the file grew after stat
        raise ScenarioError(f"{path}: more than {max_bytes} bytes")
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise ScenarioError(
            f"{path}: not UTF-8 text (byte 0x{data[exc.start]:02x} at offset {exc.start})"
        ) from None
    if "\x00" in text:
        raise ScenarioError(f"{path}: not a text file (it contains NUL bytes)")
    return parse_text(text, str(path))
