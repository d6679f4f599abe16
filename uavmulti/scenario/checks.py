"""The rules that relate several fields of a scenario, run whenever a :class:`Scenario` is built.

Each raises :class:`~.errors.FieldRuleError` (a ``ValueError``) with a message that starts with
the field path (``uavs.start[0]: ...``); :mod:`.loading` adds the file. Checked, in order: the
radio and motion fields (:func:`.radio_checks.check_radio`), numbers within float64 arithmetic
(:func:`.limits.check_numbers`), cluster means inside the area, start points on the hover
lattice (the rule of :class:`uavmulti.lattice.Lattice`), the truncated mixture's mass inside
the area, a slot long enough for the longest move (``uavs.energy``), the memory one episode needs (:func:`.limits.check_memory`), and the no-fly zones
(:func:`.airspace.check_no_fly`).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..lattice import Lattice
from .airspace import check_no_fly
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


def _check_start(scn: Scenario) -> None:
    start = scn.uavs.start
    if not isinstance(start, list):
        return
    count = scn.uavs.count
    if len(start) not in (1, count):
        raise FieldRuleError(
            f"uavs.start: expected 1 or uavs.count = {count} points, got {len(start)}"
        )
    side, cells = scn.area.side, scn.area.cells_per_side
    lat = Lattice(side, cells)
    for i, (x, y) in enumerate(start):
        ok = -side <= x <= 2 * side and -side <= y <= 2 * side  # finite half cells below
        if ok:
            xy = np.array([x, y], dtype=np.float64)
            h = lat.to_half(xy)
            exact = bool(np.all(np.abs(xy / lat.half - h) < _TOL))
            ok = exact and bool(lat.on_lattice(h))
        if not ok:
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
    if e is None or e.slot_s is None:
        return
    need = scn.area.cell / e.speed_mps
    if not e.slot_s >= need:
        raise FieldRuleError(
            f"uavs.energy.slot_s: {e.slot_s:g} s is shorter than the longest move (one cell side "
            f"of {scn.area.cell:g} m at uavs.energy.speed_mps = {e.speed_mps:g} m/s: {need:g} s)"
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
