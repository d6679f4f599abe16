"""Overrides of scenario fields: the ``--set key=value`` parser, and the edits behind
:meth:`~uavmulti.scenario.Scenario.replace`.

An override names a field by an alias (``slots``, ``n_uavs``, ...) or by its path with double
underscores (``users__out_of_area``). ``replace`` validates the result again with every check
of a scenario file; an error names the file the scenario came from and the overrides.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from .errors import ScenarioError, short_repr
from .yamlfile import parse_value

__all__ = ["OVERRIDE_ALIASES", "override_data", "override_source", "parse_overrides"]

#: Short names of the fields most often overridden.
OVERRIDE_ALIASES: dict[str, tuple[str, ...]] = {
    "name": ("name",),
    "n_uavs": ("uavs", "count"),
    "slots": ("uavs", "slots"),
    "coverage_radius": ("uavs", "coverage_radius"),
    "start": ("uavs", "start"),
    "altitude": ("uavs", "altitude"),
    "capacity": ("uavs", "capacity"),
    "n_users": ("users", "count"),
    "out_of_area": ("users", "out_of_area"),
    "reward_mode": ("reward", "mode"),
    "new_point_bonus": ("reward", "new_point_bonus"),
    "out_of_area_penalty": ("reward", "out_of_area_penalty"),
    "fairness": ("reward", "fairness"),
    "overlap_penalty": ("reward", "overlap_penalty"),
    "observation_mode": ("observation", "mode"),
    "obs": ("observation", "mode"),
    "history": ("observation", "history"),
    "hotspot_prior": ("observation", "hotspot_prior"),
    "action_mask": ("observation", "action_mask"),
}


def override_source(origin: str | None, name: str, overrides: Mapping[str, Any]) -> str:
    """How errors name a scenario with overrides: its file (or name) and the overrides."""
    given = ", ".join(f"{k}={short_repr(v)}" for k, v in overrides.items())
    return f"{origin or f'scenario {name!r}'} with overrides {given}"


def override_data(
    data: dict[str, Any], overrides: Mapping[str, Any], source: str
) -> dict[str, Any]:
    """``data`` (a scenario's ``model_dump()``, edited in place) with ``overrides`` applied; an
    unknown name raises :class:`ScenarioError` naming ``source``. Validation is the caller's."""
    for key, value in overrides.items():
        path = OVERRIDE_ALIASES.get(key) or tuple(str(key).split("__"))
        node: dict[str, Any] = data
        for i, part in enumerate(path[:-1]):
            child = node.get(part)
            if child is None and part in node:
                where = ".".join(path[: i + 1])
                raise ScenarioError(
                    f"{source}: override {key!r}: {where} is not set in this scenario "
                    f"(override {'__'.join(path[: i + 1])} as a whole)"
                )
            if not isinstance(child, dict):
                raise ScenarioError(f"{source}: override {key!r}: unknown scenario field")
            node = child
        if path[-1] not in node:
            raise ScenarioError(f"{source}: override {key!r}: unknown scenario field")
        node[path[-1]] = value
    # a start list of one point per UAV cannot follow a changed count: keep the first point
    st = data["uavs"]["start"]
    if (
        "start" not in overrides
        and isinstance(st, list)
        and len(st) not in (1, data["uavs"]["count"])
    ):
        data["uavs"]["start"] = st[:1]
    return data


def parse_overrides(items: Sequence[str] | None) -> dict[str, Any]:
    """``["slots=20", "reward_mode=team"]`` -> ``{"slots": 20, "reward_mode": "team"}``.

    The ``--set`` options of the CLI and the training scripts. Values are read as YAML with the
    rules of a scenario file (``20`` an int, ``true`` a bool, ``[[0, 0]]`` a list of points; no
    aliases or tags); the names are those of :meth:`Scenario.replace`. A malformed item raises
    :class:`ScenarioError`.
    """
    out: dict[str, Any] = {}
    for item in items or []:
        key, sep, raw = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise ScenarioError(f"--set {short_repr(item)}: expected key=value (e.g. slots=20)")
        try:
            out[key] = parse_value(raw, f"--set {key}") if raw.strip() else None
        except ScenarioError as exc:
            raise ScenarioError(
                f"--set {short_repr(item)}: cannot read the value ({exc})"
            ) from None
        if key == "start" and isinstance(out[key], list):
            out[key] = [tuple(p) if isinstance(p, list) else p for p in out[key]]
    return out
