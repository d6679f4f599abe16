"""Loading scenarios: bundled names, path resolution, validation into a :class:`Scenario`.

:func:`load_scenario` accepts a path or a bundled name such as ``paper/large_var_k4`` and
raises :class:`ScenarioError` with a one-line message naming the file, the field path and what
was expected. Every check of the schema runs here (the file is read by :mod:`.yamlfile`), so a
file that loads is one that an episode can run. A file with a ``family:`` section is a scenario
family (:mod:`.family`): :func:`load_scenario` returns a :class:`~.family.ScenarioFamily` for it;
bundled families live in ``scenarios/families/`` (:func:`bundled_families`), and the maps of
``area.buildings`` in ``scenarios/maps/`` (no scenarios).
"""

from __future__ import annotations

import os
from pathlib import Path

from .buildings import MAPS_FOLDER
from .errors import ScenarioError
from .family import ScenarioFamily, build_family, is_family_data
from .schema import Scenario, build_scenario
from .sources import SCENARIO_DIR
from .yamlfile import read_yaml_file

__all__ = [
    "FAMILY_FOLDER",
    "SCENARIO_DIR",
    "bundled_families",
    "bundled_scenarios",
    "load_scenario",
    "resolve_scenario_path",
]

#: The folder of ``SCENARIO_DIR`` that holds the bundled scenario families.
FAMILY_FOLDER = "families"


def _bundled(families: bool) -> list[str]:
    names = (p.relative_to(SCENARIO_DIR).with_suffix("") for p in SCENARIO_DIR.rglob("*.yaml"))
    names = (n for n in names if n.parts[0] != MAPS_FOLDER)  # buildings maps (area.buildings)
    return sorted(str(n) for n in names if (n.parts[0] == FAMILY_FOLDER) == families)


def bundled_scenarios() -> list[str]:
    """Names of the bundled scenarios (``paper/large_var_k4``, ...), sorted; families are not
    among them (:func:`bundled_families`)."""
    return _bundled(families=False)


def bundled_families() -> list[str]:
    """Names of the bundled scenario families (``families/mixed``, ...), sorted."""
    return _bundled(families=True)


def _bundled_path(name: str) -> Path | None:
    name = name.removesuffix(".yaml")
    known = name in bundled_scenarios() or name in bundled_families()
    return SCENARIO_DIR / f"{name}.yaml" if known else None


def resolve_scenario_path(path_or_name: str | os.PathLike[str]) -> Path:
    """A file path as given if something is there, else the bundled file of that name.

    A directory, device or unreadable path that is not a bundled name is returned as given, so
    that reading it says what is wrong; a name that is neither raises :class:`ScenarioError`.
    """
    p = Path(path_or_name)
    try:
        is_dir = p.is_dir()
        present = os.path.lexists(p)
    except OSError:  # e.g. a name too long for the file system
        is_dir, present = False, False
    if present and not is_dir:
        return p
    bundled = _bundled_path(str(path_or_name))
    if bundled is not None:
        return bundled
    if present:
        return p
    raise ScenarioError(
        f"{path_or_name}: no such scenario file or bundled name "
        f"(bundled: {', '.join(bundled_scenarios() + bundled_families())})"
    )


def load_scenario(
    path_or_name: str | os.PathLike[str] | Scenario | ScenarioFamily,
) -> Scenario | ScenarioFamily:
    """Load and validate a scenario from a YAML path or a bundled name (``paper/mobile_k4``).

    A family file (or name, ``families/mixed``) gives a :class:`ScenarioFamily`; a
    :class:`Scenario` or :class:`ScenarioFamily` is returned as it is."""
    if isinstance(path_or_name, (Scenario, ScenarioFamily)):
        return path_or_name
    if not isinstance(path_or_name, (str, os.PathLike)):
        raise ScenarioError(
            f"scenario: expected a file path, a bundled name or a Scenario, got "
            f"{type(path_or_name).__name__}"
        )
    path = resolve_scenario_path(path_or_name)
    data = read_yaml_file(path)
    if is_family_data(data):
        return build_family(data, source=str(path))
    return build_scenario(data, source=str(path))
