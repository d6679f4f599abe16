"""Values derived from a scenario's radio fields: the ground coverage radius per altitude level.

Computed by :mod:`uavmulti.channel` (a bisection per level) and memoised on the channel and the
levels, so that reading :attr:`Scenario.radii` in a loop costs a dictionary lookup.
"""

from __future__ import annotations

from functools import lru_cache
from typing import Any

from ..channel import Channel, Kind, ground_radii

#: A :class:`~uavmulti.scenario.schema.Scenario` (not imported: the schema imports this module).
Scenario = Any

__all__ = ["coverage_radii", "los_radii_of", "radii_of"]


@lru_cache(maxsize=1024)
def radii_of(ch: Channel, levels: tuple[float, ...], kind: Kind = "mean") -> tuple[float, ...]:
    """The ground radius of ``kind`` path loss at the threshold, per altitude."""
    return ground_radii(levels, ch, kind)


def coverage_radii(scn: Scenario) -> tuple[float, ...]:
    """``a2g``: the mean-loss ground radius per level (one level when no altitude is given:
    ``0.0``; validation refuses that scenario)."""
    ch = scn.channel
    assert ch is not None
    levels = scn.altitude_levels
    return radii_of(ch, levels) if levels else (0.0,)


def los_radii_of(scn: Scenario) -> tuple[tuple[float, float], ...] | None:
    """``los: random`` or buildings: ``(R_LoS, R_NLoS)`` per level; None otherwise."""
    ch = scn.channel
    if ch is None or scn.los_model == "mean" or not scn.altitude_levels:
        return None
    levels = scn.altitude_levels
    return tuple(zip(radii_of(ch, levels, "los"), radii_of(ch, levels, "nlos"), strict=True))
