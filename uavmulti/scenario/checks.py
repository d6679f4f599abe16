"""The rules that relate several fields of a scenario, run whenever a :class:`Scenario` is built.

Each raises :class:`~.errors.FieldRuleError` (a ``ValueError``) with a message that starts with
the field path (``uavs.start[0]: ...``); :mod:`.loading` adds the file. Checked, in order: the
radio and motion fields (:func:`.radio_checks.check_radio`), numbers within float64 arithmetic
(:func:`.limits.check_numbers`), cluster means inside the area, start points on the hover
lattice (the rule of :class:`uavmulti.lattice.Lattice`), the truncated mixture's mass inside
the area, a slot long enough for the longest move (``uavs.energy``), the memory one episode needs (:func:`.limits.check_memory`), the no-fly zones
(:func:`.airspace.check_no_fly`), and the charging points of ``uavs.energy`` (hover points
outside the zones, with ``charge_w``).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..lattice import Lattice
from .airspace import check_no_fly, inside_zones, rings
from .errors import FieldRuleError
from .limits import MAX_RESAMPLE_ROUNDS, check_memory, check_numbers, min_inside_mass
from .radio_checks import check_radio

#: A :class:`~uavmulti.scenario.schema.Scenario` (not imported: the schema imports this module).
Scenario = Any

__all__ = ["check_scenario", "inside_mass"]

#: Tolerance (in half cells) for "a start point lies on the hover lattice".
_TOL = 1e-6


def _axis_mass(mean: float, sigma: float, side: float) -> float:
    """P(0 ≤ X ≤ side) for X ~ N(mean, sigma²), mean in [0, side]."""
    if sigma <= 0.0:
        return 1.0
    s = sigma * math.sqrt(2.0)
    return 0.5 * (math.erf((side - mean) / s) + math.erf(mean / s))


def inside_mass(scn: Scenario) -> float:
    """The Gaussian mixture's mass inside the area [0, L]² (at t = 0, before truncation)."""
    side = scn.area.side
    total = 0.0
    for c in scn.users.clusters:
        sx, sy = c.sigma
        total += c.weight * _axis_mass(c.mean[0], sx, side) * _axis_mass(c.mean[1], sy, side)
    return total


def _check_means(scn: Scenario) -> None:
    side = scn.area.side
    for i, c in enumerate(scn.users.clusters):
        x, y = c.mean
        if not (0.0 <= x <= side and 0.0 <= y <= side):
            raise FieldRuleError(
                f"users.clusters[{i}].mean: must lie in [0, {side:g}]², got [{x:g}, {y:g}]"
            )


def _on_hover_lattice(lat: Lattice, x: float, y: float) -> bool:
    """Whether ``[x, y]`` (metres) is a hover point of ``lat`` (the rule of
    :class:`uavmulti.lattice.Lattice`, to :data:`_TOL` half cells)."""
    side = lat.side
    if not (-side <= x <= 2 * side and -side <= y <= 2 * side):  # finite half cells below
        return False
    xy = np.array([x, y], dtype=np.float64)
    h = lat.to_half(xy)
    exact = bool(np.all(np.abs(xy / lat.half - h) < _TOL))
    return exact and bool(lat.on_lattice(h))


def _check_start(scn: Scenario) -> None:
    start = scn.uavs.start
    if not isinstance(start, list):
        return
    count = scn.uavs.count
    if len(start) not in (1, count):
        raise FieldRuleError(
            f"uavs.start: expected 1 or uavs.count = {count} points, got {len(start)}"
        )
    lat = Lattice(scn.area.side, scn.area.cells_per_side)
    for i, (x, y) in enumerate(start):
        if not _on_hover_lattice(lat, x, y):
            raise FieldRuleError(
                f"uavs.start[{i}]: [{x:g}, {y:g}] is not a hover point (cell corners and "
                f"centres of the {lat.cell:g} m grid inside the area)"
            )


def _check_mass(scn: Scenario) -> None:
    u = scn.users
    if u.out_of_area != "resample":
        return
    mass, need = inside_mass(scn), min_inside_mass(u.count)
    if not mass >= need:
        raise FieldRuleError(
            f"users.clusters: users.out_of_area=resample: the mixture puts almost no mass inside "
            f"the area ({100 * mass:.3g} % of it; at least {100 * need:.2g} % is needed for "
            f"{u.count} users to be drawn within {MAX_RESAMPLE_ROUNDS} rounds); move the "
            "clusters, narrow them, or use out_of_area: clip or keep"
        )


def _check_energy(scn: Scenario) -> None:
    e = scn.uavs.energy
    if e is None:
        return
    if e.slot_s is not None:
        need = scn.area.cell / e.speed_mps
        if not e.slot_s >= need:
            raise FieldRuleError(
                f"uavs.energy.slot_s: {e.slot_s:g} s is shorter than the longest move (one cell "
                f"side of {scn.area.cell:g} m at uavs.energy.speed_mps = {e.speed_mps:g} m/s: "
                f"{need:g} s)"
            )


def _check_charging(scn: Scenario) -> None:
    """``uavs.energy.charging_points``: distinct hover points outside the no-fly zones (checked
    after the zones), given together with ``charge_w``."""
    e = scn.uavs.energy
    points, charge_w = (None, None) if e is None else (e.charging_points, e.charge_w)
    if points is None and charge_w is None:
        return
    if points is not None and not points:
        raise FieldRuleError(
            "uavs.energy.charging_points: an empty list (give hover points [[x, y], ...] or "
            "drop the field)"
        )
    if points is None:
        raise FieldRuleError(
            "uavs.energy.charge_w: given without charging points (add "
            "uavs.energy.charging_points: [[x, y], ...] or drop charge_w)"
        )
    if charge_w is None:
        raise FieldRuleError(
            "uavs.energy.charge_w: required with uavs.energy.charging_points (the charging "
            "power, watts)"
        )
    lat = Lattice(scn.area.side, scn.area.cells_per_side)
    seen: dict[tuple[float, float], int] = {}
    for i, (x, y) in enumerate(points):
        field = f"uavs.energy.charging_points[{i}]"
        if not _on_hover_lattice(lat, x, y):
            raise FieldRuleError(
                f"{field}: [{x:g}, {y:g}] is not a hover point (cell corners and centres of "
                f"the {lat.cell:g} m grid inside the area)"
            )
        if (x, y) in seen:
            raise FieldRuleError(f"{field}: repeats point {seen[(x, y)]}, [{x:g}, {y:g}]")
        seen[(x, y)] = i
    zones = rings(scn.area.no_fly)
    if zones:
        inside = inside_zones(np.array(points, dtype=np.float64), zones, float(scn.area.side))
        for i in np.flatnonzero(inside).tolist():
            x, y = points[i]
            raise FieldRuleError(
                f"uavs.energy.charging_points[{i}]: [{x:g}, {y:g}] lies in a no-fly zone "
                "(area.no_fly)"
            )


def check_scenario(scn: Scenario) -> None:
    """Every cross-field rule of a scenario (module docstring); ``FieldRuleError`` on the first."""
    check_radio(scn)
    check_numbers(scn)
    _check_means(scn)
    _check_start(scn)
    _check_mass(scn)
    _check_energy(scn)
    check_memory(scn)
    check_no_fly(scn)
    _check_charging(scn)
