"""Buildings (``area.buildings``): the map file, its checks, and the footprints a scenario uses.

``area.buildings: {file: F}`` names a YAML map: ``F`` is a path relative to the scenario file's
folder (or absolute), or, when nothing is there, a bundled map name (``maps/downtown_1km``, a
file of ``uavmulti/scenarios/maps/``). A map is::

    description: optional text
    buildings:
      - {footprint: [[x, y], [x, y], [x, y], ...], height: 30}   # metres

The line of sight of the air-to-ground channel is then decided by ray casting through these
prisms (:mod:`.raycast`) instead of the probability ``P_LoS``. The checks (:func:`check_buildings`,
each one line naming the scenario file, ``area.buildings.file``, the map and the field):

- the file exists, is a regular UTF-8 file of at most :data:`MAX_MAP_BYTES`, and is plain YAML
  (the strict reader of scenario files, :mod:`.yamlfile`);
- 1 to :data:`MAX_BUILDINGS` buildings, each footprint a simple polygon of 3 to
  :data:`MAX_BUILDING_VERTICES` vertices inside the area (the polygon rules of the no-fly zones,
  :func:`.airspace.check_ring`), each height in (0, :data:`MAX_HEIGHT_M`] m;
- only with ``coverage.model: a2g`` or ``sinr`` (the disk model has no line of sight), and not
  with ``coverage.los: random`` (the buildings decide the line of sight);
- every altitude level above the users' antennas (:data:`~.raycast.USER_HEIGHT_M`);
- a UAV start (listed, or ``center``) inside or on a footprint whose building reaches the start
  altitude: a UAV cannot start inside a building. Other hover points over buildings stay open
  (close them with ``area.no_fly``);
- the work of one episode's ray casting (:func:`ray_tests`) at most :data:`MAX_RAY_TESTS`.
"""

from __future__ import annotations

import functools
import math
import os
from pathlib import Path
from typing import Annotated, Any

from annotated_types import Gt, Le
from pydantic import BeforeValidator, Field, StrictStr, ValidationError

from .airspace import check_ring, inside_zones, rings
from .errors import FieldRuleError, ScenarioError, short_repr, validation_message
from .fields import Model, Num, Pair, _name
from .raycast import USER_HEIGHT_M, Footprints
from .sources import SCENARIO_DIR
from .yamlfile import read_yaml_file

#: A :class:`~uavmulti.scenario.schema.Scenario` (not imported: the schema imports this module).
Scenario = Any

__all__ = [
    "MAPS_FOLDER",
    "MAX_BUILDINGS",
    "MAX_BUILDING_VERTICES",
    "MAX_HEIGHT_M",
    "MAX_MAP_BYTES",
    "MAX_RAY_TESTS",
    "BuildingsConfig",
    "BuildingsMap",
    "check_buildings",
    "map_path",
]

#: The folder of the bundled scenarios that holds the bundled maps.
MAPS_FOLDER = "maps"
#: The most buildings in a map, the most vertices of one footprint (the self-crossing test is
#: quadratic in them), the largest map file and the tallest building.
MAX_BUILDINGS, MAX_BUILDING_VERTICES = 4096, 64
MAX_MAP_BYTES = 512 << 10
MAX_HEIGHT_M = 1000.0
#: The most (link, candidate building) pairs one episode's ray casting may test (about 5 s).
MAX_RAY_TESTS = 2e7


class BuildingsConfig(Model):
    """``area.buildings``: the map file of the buildings."""

    file: Annotated[StrictStr, BeforeValidator(_name), Field(min_length=1, max_length=4096)]
    """A path relative to the scenario file's folder (or absolute), or a bundled map name."""


class Building(Model):
    footprint: Annotated[list[Pair], Field(max_length=MAX_BUILDING_VERTICES + 1)]
    """A simple polygon of ``[x, y]`` vertices, metres (the last may repeat the first)."""
    height: Annotated[Num, Gt(0), Le(MAX_HEIGHT_M)]
    """Metres above the ground."""


class BuildingsMap(Model):
    """A map file."""

    description: StrictStr = ""
    buildings: Annotated[list[Building], Field(min_length=1, max_length=MAX_BUILDINGS)]


def map_path(file: str, base: Path | None) -> Path | None:
    """The map file of ``area.buildings.file``: relative to ``base`` (the scenario file's folder;
    None: the working directory) when something is there, else the bundled map of that name
    (``maps/downtown_1km``, with or without ``.yaml``); None when neither exists."""
    p = Path(file)
    here = p if p.is_absolute() or base is None else base / p
    try:
        if os.path.lexists(here):
            return here
    except (OSError, ValueError):  # a name too long, a NUL byte
        pass
    name = file.removesuffix(".yaml")
    folder = (SCENARIO_DIR / MAPS_FOLDER).resolve()
    bundled = (SCENARIO_DIR / f"{name}.yaml").resolve()
    if bundled.parent == folder and bundled.is_file():
        return bundled
    return None


def _bundled_maps() -> list[str]:
    return sorted(f"{MAPS_FOLDER}/{p.stem}" for p in (SCENARIO_DIR / MAPS_FOLDER).glob("*.yaml"))


@functools.lru_cache(maxsize=32)
def _load(path: str, stamp: tuple[int, int], side: float) -> Footprints:
    """The checked footprints of the map at ``path`` (``stamp``: its mtime and size, so that an
    edited file is read again) for an area of side ``side``."""
    data = read_yaml_file(Path(path), MAX_MAP_BYTES, "buildings map")
    if not isinstance(data, dict):
        got = "an empty file" if data is None else f"a {type(data).__name__}"
        raise ScenarioError(f"{path}: expected a mapping with a list `buildings`, got {got}")
    try:
        doc = BuildingsMap.model_validate(data)
    except ValidationError as exc:
        raise ScenarioError(validation_message(exc, path, BuildingsMap)) from None
    for i, b in enumerate(doc.buildings):
        try:
            check_ring(f"buildings[{i}].footprint", b.footprint, side, what="a footprint")
        except FieldRuleError as exc:
            raise ScenarioError(f"{path}: {exc}") from None
    return Footprints.of(
        rings([b.footprint for b in doc.buildings]), [b.height for b in doc.buildings]
    )


def _start_points(scn: Scenario) -> list[tuple[str, float, float]]:
    start, side = scn.uavs.start, float(scn.area.side)
    if start == "random":
        return []
    if start == "center":
        return [("uavs.start: center", side / 2, side / 2)]
    return [(f"uavs.start[{i}]:", float(x), float(y)) for i, (x, y) in enumerate(start)]


def _check_use(scn: Scenario) -> None:
    cov = scn.coverage
    if not cov.uses_channel:
        raise FieldRuleError(
            "area.buildings: only with coverage.model: a2g or sinr (the disk model has no line "
            "of sight for buildings to block)"
        )
    if cov.los == "random":
        raise FieldRuleError(
            "coverage.los: random: not with area.buildings (the buildings decide the line of "
            "sight; remove one of them)"
        )
    for i, h in enumerate(scn.altitude_levels):
        if not h > USER_HEIGHT_M:
            name = f"uavs.altitudes[{i}]" if scn.uavs.altitudes is not None else "uavs.altitude"
            raise FieldRuleError(
                f"{name}: {h:g} m with area.buildings: a UAV must fly above the users' "
                f"antennas ({USER_HEIGHT_M:g} m)"
            )


def ray_tests(scn: Scenario, fp: Footprints) -> tuple[float, float, float]:
    """An estimate of one episode's ray casting (:mod:`uavmulti.sim.shading`): ``(tests, links,
    buildings per link)``, summed over the altitude levels, for every slot with moving users.
    A user has a link to the grid nodes within R_LoS of it (at most all G of them), and each
    link is tested against the buildings whose box lies within t·R_LoS of the user (t the
    tallest building's fraction of the ray, boxes of the map's mean size spread evenly)."""
    side, n = float(scn.area.side), 2 * scn.area.cells_per_side
    half, nodes = side / n, (n + 1) ** 2
    x0, y0, x1, y1 = fp.boxes
    size = float(((x1 - x0) + (y1 - y0)).mean()) / 2.0
    users = scn.users.count * ((scn.uavs.slots + 1) if scn.users.moving else 1)
    tests = links = 0.0
    for h, (r_los, _) in zip(scn.altitude_levels, scn.los_radii, strict=True):
        t = min(1.0, (fp.tallest - USER_HEIGHT_M) / (h - USER_HEIGHT_M))
        per_user = min(nodes, math.pi * (r_los / half + 0.5) ** 2)
        near = len(fp) * min(1.0, (2.0 * max(t, 0.0) * r_los + 2.0 + size) ** 2 / side**2)
        links += users * per_user
        tests += users * per_user * near
    return tests, links, tests / links if links else 0.0


def check_buildings(scn: Scenario, base: Path | None) -> Footprints | None:
    """The footprints of ``area.buildings`` (None without), every rule of the module docstring
    checked; ``base``: the scenario file's folder (None: the working directory)."""
    cfg = scn.area.buildings
    if cfg is None:
        return None
    _check_use(scn)
    path = map_path(cfg.file, base)
    if path is None:
        where = f" in {base}" if base is not None else ""
        raise FieldRuleError(
            f"area.buildings.file: no such map {short_repr(cfg.file)}{where} (a path relative to "
            f"the scenario file, or a bundled map: {', '.join(_bundled_maps()) or 'none'})"
        )
    try:
        st = os.stat(path)
        stamp = (st.st_mtime_ns, st.st_size)
    except OSError:
        stamp = (0, 0)  # read_yaml_file says what is wrong
    try:
        fp = _load(str(path), stamp, float(scn.area.side))
    except ScenarioError as exc:
        raise FieldRuleError(f"area.buildings.file: {exc}") from None
    level = scn.start_level
    alt = scn.altitude_levels[level]
    for name, x, y in _start_points(scn):
        for k, ring in enumerate(fp.rings):
            tall = fp.heights[k] >= alt
            if tall and inside_zones([[x, y]], (ring,), float(scn.area.side))[0]:
                raise FieldRuleError(
                    f"{name} [{x:g}, {y:g}] lies inside building {k} of area.buildings.file "
                    f"({path}: {fp.heights[k]:g} m tall, the UAVs start at {alt:g} m; the "
                    "footprint's boundary included)"
                )
    tests, links, near = ray_tests(scn, fp)
    if tests > MAX_RAY_TESTS:
        r = max(r for r, _ in scn.los_radii)
        raise FieldRuleError(
            f"area.buildings, {scn.coverage.threshold_field}: one episode would ray cast about "
            f"{tests:.2g} (link, building) pairs ({links:.3g} links of users to hover points "
            f"within R_LoS = {r:.4g} m, about {near:.3g} buildings near each), over the limit "
            f"of {MAX_RAY_TESTS:.2g}; lower the threshold or the altitude, or use fewer users "
            "or buildings"
        )
    return fp
