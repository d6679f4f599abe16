"""No-fly zones (``area.no_fly``): the polygon checks and the grid nodes a zone forbids.

A zone is a simple polygon of at least three vertices ``[x, y]`` in metres, inside the area
``[0, L]²`` (the boundary included); the last vertex may repeat the first (a closed ring), and
the vertices may run either way round. Zones may overlap (their union is forbidden).

**Inside** (the boundary rule): a grid node strictly inside a zone, or *on its boundary* (an edge
or a vertex, to within ``1e-9·L``), is forbidden. A node on the edge counts as inside, so that
a zone drawn along a street of the lattice closes that street.

The checks (:func:`check_no_fly`, run with the scenario's other cross-field rules) refuse, each
in one line naming the field: a polygon with fewer than three distinct vertices, a vertex
outside the area, a vertex repeated at once (an edge of length zero), a polygon that crosses
or touches itself (a test of every pair of edges; no geometry library), a zone without area, a
UAV start (a listed point or ``center``) inside a zone, and zones that leave no hover point
free. Non-finite numbers are refused by the schema before this runs.
"""

from __future__ import annotations

import functools
from typing import Any

import numpy as np

from ..lattice import Lattice
from .errors import FieldRuleError

#: A :class:`~uavmulti.scenario.schema.Scenario` (not imported: the schema imports this module).
Scenario = Any

__all__ = [
    "MAX_VERTICES",
    "MAX_ZONES",
    "check_no_fly",
    "check_ring",
    "inside_zones",
    "no_fly_nodes",
    "rings",
]

#: The most zones and the most vertices per zone a scenario may list (the pairwise edge test
#: is quadratic in the vertices).
MAX_ZONES, MAX_VERTICES = 64, 256

#: Tolerance of "on the boundary", relative to the area's side.
_REL_TOL = 1e-9

Ring = tuple[tuple[float, float], ...]


def rings(polygons: Any) -> tuple[Ring, ...]:
    """The zones as tuples of vertices, a closing vertex equal to the first dropped."""
    out = []
    for poly in polygons or ():
        pts = tuple((float(x), float(y)) for x, y in poly)
        if len(pts) > 1 and pts[0] == pts[-1]:
            pts = pts[:-1]
        out.append(pts)
    return tuple(out)


def _cross(o: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """z of (a - o) × (b - o), elementwise over the last axis' (x, y)."""
    return (a[..., 0] - o[..., 0]) * (b[..., 1] - o[..., 1]) - (a[..., 1] - o[..., 1]) * (
        b[..., 0] - o[..., 0]
    )


def _on_segment(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Whether collinear point p lies within the bounding box of segment ab."""
    return (
        (np.minimum(a[..., 0], b[..., 0]) <= p[..., 0])
        & (p[..., 0] <= np.maximum(a[..., 0], b[..., 0]))
        & (np.minimum(a[..., 1], b[..., 1]) <= p[..., 1])
        & (p[..., 1] <= np.maximum(a[..., 1], b[..., 1]))
    )


def _first_crossing(ring: Ring) -> tuple[int, int] | None:
    """The first pair of edges (i < j) of ``ring`` that meet although they should not: two
    edges that are not neighbours and meet anywhere, or two neighbours that fold back onto
    each other (collinear, opposite directions). None for a simple polygon."""
    v = np.array(ring, dtype=np.float64)
    m = len(v)
    a, b = v, np.roll(v, -1, axis=0)  # edge i: a[i] -> b[i]
    i, j = np.triu_indices(m, k=1)
    ai, bi, aj, bj = a[i], b[i], a[j], b[j]
    d1, d2 = _cross(ai, bi, aj), _cross(ai, bi, bj)
    d3, d4 = _cross(aj, bj, ai), _cross(aj, bj, bi)
    proper = (((d1 > 0) & (d2 < 0)) | ((d1 < 0) & (d2 > 0))) & (
        ((d3 > 0) & (d4 < 0)) | ((d3 < 0) & (d4 > 0))
    )
    touch = (
        ((d1 == 0) & _on_segment(aj, ai, bi))
        | ((d2 == 0) & _on_segment(bj, ai, bi))
        | ((d3 == 0) & _on_segment(ai, aj, bj))
        | ((d4 == 0) & _on_segment(bi, aj, bj))
    )
    neighbours = (j == i + 1) | ((i == 0) & (j == m - 1))
    # neighbours share a vertex (a touch by construction): a fault only when they fold back
    ei, ej = bi - ai, bj - aj
    folded = (_cross(np.zeros_like(ei), ei, ej) == 0) & ((ei * ej).sum(axis=1) < 0)
    bad = np.where(neighbours, folded, proper | touch)
    hit = np.flatnonzero(bad)
    return None if hit.size == 0 else (int(i[hit[0]]), int(j[hit[0]]))


def check_ring(field: str, poly: Any, side: float, what: str = "a zone") -> None:
    """The polygon rules of the module docstring for one polygon (a no-fly zone, or a building's
    footprint: ``what`` names it in the messages), each a :class:`FieldRuleError` starting with
    ``field``."""
    ring = rings([poly])[0]
    if len(ring) < 3:
        raise FieldRuleError(
            f"{field}: {what} needs at least 3 vertices, got {len(ring)} (a closing vertex "
            "equal to the first does not count)"
        )
    for i, (x, y) in enumerate(ring):
        if not (0.0 <= x <= side and 0.0 <= y <= side):
            raise FieldRuleError(
                f"{field}[{i}]: [{x:g}, {y:g}] lies outside the area [0, {side:g}]²"
            )
    for i in range(len(ring)):
        if ring[i] == ring[(i + 1) % len(ring)]:
            x, y = ring[i]
            raise FieldRuleError(
                f"{field}[{(i + 1) % len(ring)}]: repeats the vertex [{x:g}, {y:g}] before it "
                "(an edge of length zero)"
            )
    crossing = _first_crossing(ring)
    if crossing is not None:
        e, f = crossing
        raise FieldRuleError(
            f"{field}: the polygon crosses or touches itself (its edges {e} and {f}, edge i "
            f"running from vertex i to the next); {what} must be a simple polygon"
        )
    v = np.array(ring)
    if float(np.abs(_cross(np.zeros(2), v, np.roll(v, -1, axis=0)).sum())) == 0.0:
        raise FieldRuleError(f"{field}: the polygon encloses no area (collinear vertices)")


def inside_zones(xy: np.ndarray, zones: tuple[Ring, ...], side: float) -> np.ndarray:
    """(P,) bool: whether each point ``xy`` (P, 2), metres, lies inside or on the boundary of
    some zone (the module's boundary rule)."""
    xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    px, py = xy[:, 0], xy[:, 1]
    tol = _REL_TOL * side
    out = np.zeros(len(xy), dtype=bool)
    for ring in zones:
        inside = np.zeros(len(xy), dtype=bool)
        for (ax, ay), (bx, by) in zip(ring, ring[1:] + ring[:1], strict=True):
            length = float(np.hypot(bx - ax, by - ay))
            cross = (bx - ax) * (py - ay) - (by - ay) * (px - ax)
            on_edge = (
                (np.abs(cross) <= tol * length)
                & (px >= min(ax, bx) - tol)
                & (px <= max(ax, bx) + tol)
                & (py >= min(ay, by) - tol)
                & (py <= max(ay, by) + tol)
            )
            out |= on_edge
            if ay != by:  # even-odd crossings of a ray towards +x
                spans = (ay > py) != (by > py)
                x_at = ax + (py - ay) * (bx - ax) / (by - ay)
                inside ^= spans & (px < x_at)
        out |= inside
    return out


@functools.lru_cache(maxsize=64)
def _nodes(side: float, cells: int, zones: tuple[Ring, ...]) -> tuple[int, ...]:
    lat = Lattice(side, cells)
    inside = inside_zones(lat.grid_h() * lat.half, zones, side)
    return tuple(int(q) for q in np.flatnonzero(inside))


def no_fly_nodes(scn: Scenario) -> tuple[int, ...]:
    """The sorted grid-node ids (:func:`uavmulti.lattice.node_id`) inside a zone of
    ``area.no_fly`` (the boundary rule above), ``()`` without zones; computed once per area."""
    zones = rings(scn.area.no_fly)
    if not zones:
        return ()
    return _nodes(float(scn.area.side), int(scn.area.cells_per_side), zones)


def _zone_of(xy: tuple[float, float], zones: tuple[Ring, ...], side: float) -> int | None:
    for k, ring in enumerate(zones):
        if inside_zones(np.array([xy]), (ring,), side)[0]:
            return k
    return None


def check_no_fly(scn: Scenario) -> None:
    """The rules of ``area.no_fly`` (module docstring); ``FieldRuleError`` on the first."""
    polygons = scn.area.no_fly
    if not polygons:
        return
    side = float(scn.area.side)
    for k, poly in enumerate(polygons):
        check_ring(f"area.no_fly[{k}]", poly, side)
    zones = rings(polygons)
    lat = Lattice(side, scn.area.cells_per_side)
    start = scn.uavs.start
    if start != "random":
        points = [(side / 2, side / 2)] if start == "center" else [tuple(p) for p in start]
        for i, (x, y) in enumerate(points):
            k = _zone_of((float(x), float(y)), zones, side)
            if k is not None:
                name = "uavs.start: center" if start == "center" else f"uavs.start[{i}]:"
                raise FieldRuleError(
                    f"{name} [{x:g}, {y:g}] lies inside the no-fly zone area.no_fly[{k}] "
                    "(its boundary included)"
                )
    if inside_zones(lat.points_m(), zones, side).all():
        raise FieldRuleError(
            f"area.no_fly: the zones cover all {lat.n_points} hover points; at least one must "
            "stay free"
        )
