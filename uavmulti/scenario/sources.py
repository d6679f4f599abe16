"""Where each live scenario was read from, so that an error in a derived scenario (an override)
still names the file. Keyed by object identity; an entry leaves with its scenario."""

from __future__ import annotations

import weakref
from pathlib import Path

__all__ = ["SCENARIO_DIR", "remember_source", "source_of"]

#: Folder of the bundled scenario files (``scenarios/`` in the repository links here).
SCENARIO_DIR = Path(__file__).resolve().parent.parent / "scenarios"

_SOURCES: dict[int, str] = {}


def remember_source(obj: object, source: str) -> None:
    """Record that ``obj`` came from ``source`` (a file path)."""
    key = id(obj)
    if key not in _SOURCES:
        weakref.finalize(obj, _SOURCES.pop, key, None)
    _SOURCES[key] = source


def source_of(obj: object) -> str | None:
    """The file ``obj`` (or the scenario it was derived from) was loaded from, if known."""
    return _SOURCES.get(id(obj))
