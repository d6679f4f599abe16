"""Whether a scenario lies inside a scenario family: :func:`family_contains`.

A scenario is *inside* a family when the family could draw it (the rule is in
:mod:`.family`'s docstring): fixed parts equal, every drawn quantity in its distribution's
support. The answer is ``None`` or one line naming the scenario field that is outside and the
family field it falls outside of.
"""

from __future__ import annotations

import math
from typing import Any

__all__ = ["family_contains"]

#: Relative tolerance for equal lengths (a σ given as a variance, a centre computed from L).
_REL = 1e-9


def _close(a: float, b: float, scale: float = 1.0) -> bool:
    return math.isclose(a, b, rel_tol=_REL, abs_tol=_REL * scale)


def _radio(scn: Any) -> str | None:
    """Families draw the paper's radio and motion: the disk, no altitude, no capacity, drift."""
    if scn.coverage.model != "disk":
        return f"coverage.model: {scn.coverage.model}, the family's coverage is the disk model"
    if scn.altitude_levels:
        return "uavs.altitude: set, the family's UAVs have no altitude (the disk model)"
    if scn.capacity is not None:
        return f"uavs.capacity: {scn.capacity}, the family's UAVs serve every user they cover"
    m = scn.users.mobility
    if m is not None and m.model != "drift":
        return f"users.mobility.model: {m.model}, the family's users drift with their clusters"
    return None


def _fixed_parts(fam: Any, scn: Any) -> str | None:
    why = _radio(scn)
    if why is not None:
        return why
    a, b = scn.area, fam.area
    if a.no_fly:
        return "area.no_fly: the scenario has no-fly zones, a family draws none"
    if a.buildings is not None:
        return "area.buildings: the scenario has buildings, a family draws none"
    cells = fam.family.cells_per_side
    if cells is not None:  # a drawn lattice: the family's cell side, a drawn count of cells
        why = cells.why_not(a.cells_per_side)
        if why is not None:
            return f"area.cells_per_side: {why} (family.cells_per_side)"
        b = fam.area_of(a.cells_per_side)
    if a.cells_per_side != b.cells_per_side:
        return (
            f"area.cells_per_side: {a.cells_per_side} cells a side, the family's lattice has "
            f"{b.cells_per_side} (area.cells_per_side)"
        )
    if not _close(a.side, b.side):
        return f"area.side: {a.side:g} m, the family's area is {b.side:g} m (area.side)"
    if not _close(scn.coverage_radius, fam.coverage_radius):
        return (
            f"uavs.coverage_radius: R = {scn.coverage_radius:g} m, the family's is "
            f"{fam.coverage_radius:g} m (family.coverage_radius)"
        )
    f = fam.family
    if scn.users.out_of_area != f.out_of_area:
        return (
            f"users.out_of_area: {scn.users.out_of_area}, the family's is {f.out_of_area} "
            "(family.out_of_area)"
        )
    return None


def _sizes(fam: Any, scn: Any) -> str | None:
    f = fam.family
    for field, dist, value, where in (
        ("users.count", f.users, scn.users.count, "family.users"),
        ("uavs.count", f.uavs, scn.uavs.count, "family.uavs"),
        ("uavs.slots", f.slots, scn.uavs.slots, "family.slots"),
        ("users.clusters", f.clusters.count, len(scn.users.clusters), "family.clusters.count"),
    ):
        why = dist.why_not(value)
        if why is not None:
            return f"{field}: {why} ({where})"
    return None


def _velocity(scn: Any, cl: Any) -> tuple[float, float]:
    if cl.velocity is not None:
        return cl.velocity
    m = scn.users.mobility
    if m is None:
        return (0.0, 0.0)
    return (m.speed * math.cos(m.direction), m.speed * math.sin(m.direction))


def _clusters(fam: Any, scn: Any) -> str | None:
    c, m = fam.family.clusters, fam.family.mobility
    k = len(scn.users.clusters)
    side = scn.area.side
    (x0, x1), (y0, y1) = fam.mean_box_in(side)
    for i, cl in enumerate(scn.users.clusters):
        where = f"users.clusters[{i}]"
        if c.weights == "equal" and not _close(cl.weight, 1.0 / k):
            return f"{where}.weight: {cl.weight:g}, the family's weights are equal (1/{k})"
        x, y = cl.mean
        inside_x = x0 <= x <= x1 or _close(x, x0, side) or _close(x, x1, side)
        inside_y = y0 <= y <= y1 or _close(y, y0, side) or _close(y, y1, side)
        if not (inside_x and inside_y):
            return (
                f"{where}.mean: [{x:g}, {y:g}] is outside [{x0:g}, {x1:g}] × [{y0:g}, {y1:g}] "
                "(family.clusters.mean)"
            )
        for sigma in sorted(set(cl.sigma)):
            why = c.std.why_not(sigma)
            if why is not None:
                return f"{where} (σ): {why} m (family.clusters.std)"
        vx, vy = _velocity(scn, cl)
        speed = math.hypot(vx, vy)
        if speed > 0:
            if m.p_moving <= 0:
                return f"{where}: moves at {speed:g} m/slot, the family's clusters are stationary (family.mobility)"
            why = m.speed.why_not(speed)
            if why is not None:
                return f"{where} (speed): {why} m/slot (family.mobility.speed)"
            if not isinstance(m.direction, str):
                angle = math.atan2(vy, vx)
                if all(m.direction.why_not(angle + 2 * math.pi * j) for j in range(-2, 3)):
                    return (
                        f"{where} (direction): {angle:g} rad is outside "
                        f"{m.direction.describe('rad')} (family.mobility.direction)"
                    )
        elif m.p_moving >= 1 and m.speed.why_not(0.0) is not None:
            return f"{where}: stationary, the family's clusters all move (family.mobility)"
    mob = scn.users.mobility
    if mob is not None and mob.jitter_std > 0:
        return (
            f"users.mobility.jitter_std: {mob.jitter_std:g} m/slot, the family draws no random "
            "walk (family.mobility)"
        )
    return None


def _start(fam: Any, scn: Any) -> str | None:
    p_center, p_corners, p_random = fam.family.start.probabilities
    if p_random > 0:  # every start is a possible outcome of random starts
        return None
    st, k, side = scn.uavs.start, scn.uavs.count, scn.area.side
    gives = fam.family.start.describe().removeprefix("start ")
    if isinstance(st, str):
        if st == "center" and p_center > 0:
            return None
        return f"uavs.start: {st}, the family starts at {gives} (family.start)"
    pts = list(st) * k if len(st) == 1 else list(st)

    def same(p: Any, q: tuple[float, float]) -> bool:
        return _close(p[0], q[0], side) and _close(p[1], q[1], side)

    if p_center > 0 and all(same(p, (side / 2, side / 2)) for p in pts):
        return None
    corners = ((0.0, 0.0), (side, 0.0), (side, side), (0.0, side))
    if p_corners > 0 and any(
        all(same(p, corners[(c + i) % 4]) for i, p in enumerate(pts)) for c in range(4)
    ):
        return None
    shown = ", ".join(f"[{x:g}, {y:g}]" for x, y in st)
    return f"uavs.start: [{shown}] is not a start the family gives ({gives}) (family.start)"


def family_contains(fam: Any, scn: Any) -> str | None:
    """``None`` when the scenario ``scn`` could be drawn from the family ``fam``, else why not."""
    for check in (_fixed_parts, _sizes, _clusters, _start):
        why = check(fam, scn)
        if why is not None:
            return why
    return None
