"""The rules of the radio and motion fields (``coverage``, ``uavs.altitude(s)``, mobility models),
run by :func:`~.checks.check_scenario` before the memory estimate.

Each raises :class:`~.errors.FieldRuleError` whose message starts with the field path(s):

- ``uavs.altitudes`` only with ``coverage.model: a2g`` or ``sinr``; both need ``uavs.altitude`` or
  ``uavs.altitudes``, and takes its radius from the channel (no ``uavs.coverage_radius``);
- ``uavs.altitude``, when ``uavs.altitudes`` is given too, is one of the list (the start level);
- every altitude lies in the range of lengths (:mod:`.limits`), and the threshold's reach too;
- at every altitude some user can be covered: the mean path loss directly below the UAV (the
  LoS loss for ``los: random``) is at most the threshold, and the ground radius it gives is a
  length of the accepted range;
- ``coverage.model: sinr``: ``coverage.reuse`` at most ``uavs.count``, and no ``uavs.capacity``
  (the bandwidth sharing is its limit on what a UAV serves);
- a cluster's own ``velocity`` only with ``drift`` mobility (the other models move each user on
  its own).
"""

from __future__ import annotations

import math
from typing import Any

from ..channel import path_loss_db, reach_log10
from .errors import FieldRuleError
from .limits import MAX_LENGTH, MIN_LENGTH

#: A :class:`~uavmulti.scenario.schema.Scenario` (not imported: the schema imports this module).
Scenario = Any

__all__ = ["check_radio"]


def _altitude_field(scn: Scenario, level: int) -> str:
    a = scn.uavs
    return f"uavs.altitudes[{level}]" if a.altitudes is not None else "uavs.altitude"


def _check_altitudes(scn: Scenario) -> None:
    a, cov = scn.uavs, scn.coverage
    if a.altitudes is not None and not cov.uses_channel:
        raise FieldRuleError(
            "uavs.altitudes: only with coverage.model: a2g (the disk model has one radius, "
            "uavs.coverage_radius, at every altitude)"
        )
    if a.altitudes is not None and a.altitude is not None and a.altitude not in a.altitudes:
        listed = ", ".join(f"{h:g}" for h in a.altitudes)
        raise FieldRuleError(
            f"uavs.altitude: the start altitude {a.altitude:g} m is not one of "
            f"uavs.altitudes [{listed}]"
        )
    for i, h in enumerate(scn.altitude_levels):
        if not (MIN_LENGTH <= h <= MAX_LENGTH):
            raise FieldRuleError(
                f"{_altitude_field(scn, i)}: {h:g} m is outside [{MIN_LENGTH:g}, "
                f"{MAX_LENGTH:g}] m, the lengths for which squared distances stay finite"
            )
    if not cov.uses_channel:
        return
    if a.coverage_radius is not None:
        raise FieldRuleError(
            f"uavs.coverage_radius: not with coverage.model: {cov.model} (the radius follows from the "
            "channel and the altitude; remove it)"
        )
    if not scn.altitude_levels:
        raise FieldRuleError(
            f"uavs.altitude: coverage.model: {cov.model} needs the UAVs' altitude (uavs.altitude, in "
            "metres, or a list uavs.altitudes)"
        )


def _check_threshold(scn: Scenario) -> None:
    cov, ch = scn.coverage, scn.channel
    if ch is None:
        return
    kind = "los" if scn.los_model != "mean" else "mean"
    reach = reach_log10(ch, kind)
    if reach > math.log10(MAX_LENGTH):
        raise FieldRuleError(
            f"{cov.threshold_field}: a threshold of {ch.threshold_db:g} dB reaches users about "
            f"1e{reach:.0f} m away, beyond {MAX_LENGTH:g} m"
        )
    loss = "LoS path loss" if kind == "los" else "mean path loss"
    radii = scn.los_radii if kind == "los" else None
    for i, h in enumerate(scn.altitude_levels):
        below = float(path_loss_db(0.0, h, ch, kind))
        r = radii[i][0] if radii is not None else scn.radii[i]
        if not (below <= ch.threshold_db and r >= MIN_LENGTH):
            raise FieldRuleError(
                f"{_altitude_field(scn, i)}, {cov.threshold_field}: at {h:g} m nobody can be "
                f"covered: the {loss} directly below a UAV is {below:.4g} dB, "
                f"{'above' if below > ch.threshold_db else 'at'} the threshold of "
                f"{ch.threshold_db:g} dB; lower the altitude or raise the threshold"
            )
        if r > MAX_LENGTH:
            raise FieldRuleError(
                f"{_altitude_field(scn, i)}, {cov.threshold_field}: the ground radius at "
                f"{h:g} m, {r:g} m, is beyond {MAX_LENGTH:g} m"
            )


def _check_velocities(scn: Scenario) -> None:
    m = scn.users.mobility
    if m is None or m.model == "drift":
        return
    for i, c in enumerate(scn.users.clusters):
        if c.velocity is not None:
            raise FieldRuleError(
                f"users.clusters[{i}].velocity: only with users.mobility.model: drift "
                f"({m.model} moves each user on its own)"
            )


def _check_sinr(scn: Scenario) -> None:
    cov = scn.coverage
    if cov.model != "sinr":
        return
    k = scn.uavs.count
    if cov.reuse > k:
        raise FieldRuleError(
            f"coverage.reuse: {cov.reuse} channels for {k} UAV{'s' if k > 1 else ''} "
            "(at most one channel per UAV)"
        )
    if scn.uavs.capacity is not None:
        raise FieldRuleError(
            "uavs.capacity: not with coverage.model: sinr (each UAV shares its bandwidth among "
            "the users it serves instead)"
        )


def check_radio(scn: Scenario) -> None:
    """Every rule of the radio and motion fields (module docstring)."""
    _check_sinr(scn)
    _check_altitudes(scn)
    _check_threshold(scn)
    _check_velocities(scn)
