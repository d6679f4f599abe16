"""The ``users.mobility`` section: how users move during an episode (``docs/radio.md``).

Three models, told apart by ``model`` (``drift`` when it is absent, so files written before
the other models existed read exactly as before):

- ``drift`` (:class:`Mobility`): every cluster mean moves on a straight line at ``speed`` m/slot
  in ``direction`` (a cluster may set its own ``velocity``), each user keeps its offset from
  its cluster mean, plus an optional per-user random walk of step std ``jitter_std``.
- ``random_waypoint`` (:class:`RandomWaypoint`): each user on its own walks to a waypoint at a
  speed drawn from ``speed = [min, max]`` m/slot, pauses there a whole number of slots drawn
  from ``pause = [min, max]``, then picks the next waypoint.
- ``gauss_markov`` (:class:`GaussMarkov`): each user's speed and direction follow a
  Gauss–Markov process with memory ``alpha`` around the means ``speed`` and ``direction``,
  with noise ``speed_std`` and ``direction_std``.

Users of the two per-user models reflect at the area's border. The draws are made by the
simulator (:mod:`uavmulti.sim.mobility`); this module holds only the fields and their rules.
"""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal

from pydantic import Discriminator, Tag, model_validator

from .errors import FieldRuleError
from .fields import Model, NonNegativeInt, NonNegativeNum, Num, PositiveNum, UnitNum

__all__ = ["MOBILITY_MODELS", "GaussMarkov", "Mobility", "MobilityConfig", "RandomWaypoint"]


class Mobility(Model):
    """Cluster drift (the paper's mobility; the default model)."""

    model: Literal["drift"] = "drift"
    speed: NonNegativeNum = 1.0
    """Cluster-mean speed, m per slot (paper Table III: 1 m)."""
    direction: Num = math.pi / 4
    """Radians, counter-clockwise from +x (paper: π/4)."""
    jitter_std: NonNegativeNum = 0.0
    """Per-user random-walk step std, m per slot (beyond the paper; 0 = none)."""


class RandomWaypoint(Model):
    """Random waypoint, per user."""

    model: Literal["random_waypoint"]
    speed: tuple[PositiveNum, PositiveNum] = (1.0, 1.0)
    """[min, max] m per slot, 0 < min ≤ max: a leg's speed is uniform in this range."""
    pause: tuple[NonNegativeInt, NonNegativeInt] = (0, 0)
    """[min, max] whole slots ≥ 0: the pause at each waypoint is uniform on these integers."""

    @model_validator(mode="after")
    def _ranges(self) -> RandomWaypoint:
        for name in ("speed", "pause"):
            lo, hi = getattr(self, name)
            if lo > hi:
                raise FieldRuleError(
                    f"users.mobility.{name}: expected [min, max] with min ≤ max, got "
                    f"[{lo:g}, {hi:g}]"
                )
        return self


class GaussMarkov(Model):
    """Gauss–Markov, per user: ``s_t = max(0, α·s_{t−1} + (1 − α)·speed + √(1 − α²)·speed_std·w)``
    and the same recursion (without the clip) for the direction (:mod:`uavmulti.sim.mobility`)."""

    model: Literal["gauss_markov"]
    alpha: UnitNum = 0.75
    """Memory α in [0, 1]: 0 is a fresh draw every slot, 1 keeps the first speed and direction."""
    speed: NonNegativeNum = 1.0
    """Mean speed, m per slot."""
    direction: Num = math.pi / 4
    """Mean direction, radians counter-clockwise from +x."""
    speed_std: NonNegativeNum = 0.5
    """Speed noise std, m per slot."""
    direction_std: NonNegativeNum = 0.5
    """Direction noise std, radians."""


#: The names of ``users.mobility.model``.
MOBILITY_MODELS = ("drift", "random_waypoint", "gauss_markov")

#: How a union member is named in a pydantic error location (not an identifier, so the
#: one-line messages leave it out of the field path).
_TAGS = {name: f"{name} model" for name in MOBILITY_MODELS}


def _which(value: Any) -> str | None:
    model = (
        value.get("model", "drift") if isinstance(value, dict) else getattr(value, "model", None)
    )
    return _TAGS.get(model) if isinstance(model, str) else None


#: ``users.mobility``: one of the three models, by ``model`` (drift when it is absent).
MobilityConfig = Annotated[
    Annotated[Mobility, Tag(_TAGS["drift"])]
    | Annotated[RandomWaypoint, Tag(_TAGS["random_waypoint"])]
    | Annotated[GaussMarkov, Tag(_TAGS["gauss_markov"])],
    Discriminator(
        _which,
        custom_error_type="mobility_model",
        custom_error_message=("model: expected one of 'drift', 'random_waypoint', 'gauss_markov'"),
    ),
]
