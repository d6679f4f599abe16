"""The scenario schema: frozen pydantic models, one per section of a scenario file.

Every default lives here, once. A scenario file names only what differs from the defaults
(``docs/scenarios.md``); unknown keys are errors. Numbers are strict: a boolean or a quoted
string where a number is expected is refused, and every float must be finite. The rules that
relate several fields (cluster means inside the area, start points on the hover lattice, the
mixture's mass inside the area, the memory one episode needs) are in :mod:`.checks` and run
whenever a :class:`Scenario` is built, so every way of making one (a file, an override, the
Python API) is checked the same.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import (
    BeforeValidator,
    Field,
    PrivateAttr,
    StrictBool,
    StrictStr,
    ValidationError,
    ValidationInfo,
    field_validator,
    model_validator,
)

from ..channel import Channel
from .airspace import MAX_VERTICES, MAX_ZONES, no_fly_nodes
from .buildings import BuildingsConfig, check_buildings
from .checks import check_scenario
from .derived import coverage_radii, los_radii_of
from .errors import ScenarioError, validation_message
from .fields import (
    Count,
    Model,
    NonNegativeNum,
    NonNegativePair,
    NonPositiveNum,
    Num,
    Pair,
    PositiveNum,
    _name,
)
from .mobility import GaussMarkov, Mobility, MobilityConfig, RandomWaypoint
from .overrides import override_data, override_source
from .radio import CoverageConfig, Environment
from .raycast import Footprints
from .sources import remember_source, source_of

#: The base of every section (kept under its old name for the modules that import it).
_Model = Model

__all__ = [
    "Area",
    "Cluster",
    "Count",
    "CoverageConfig",
    "EnergyConfig",
    "Environment",
    "GaussMarkov",
    "Mobility",
    "Num",
    "PositiveNum",
    "RandomWaypoint",
    "ObservationConfig",
    "RewardConfig",
    "Scenario",
    "UAVConfig",
    "UsersConfig",
    "build_scenario",
]

#: At most this many ``uavs.energy.charging_points``.
MAX_CHARGING_POINTS = 10_000

#: Tolerance for "weights sum to 1".
_TOL = 1e-6


class Area(_Model):
    side: PositiveNum = 1000.0
    """Side L of the square area [0, L]², metres."""
    cells_per_side: Count = 10
    """√M: cells per side; the cell side is l = L/√M."""
    no_fly: (
        Annotated[
            list[Annotated[list[Pair], Field(max_length=MAX_VERTICES + 1)]],
            Field(max_length=MAX_ZONES),
        ]
        | None
    ) = None
    """No-fly zones: polygons of ``[x, y]`` vertices in metres (:mod:`.airspace`); a move onto a
    hover point inside one (its boundary included) is refused. ``None``: none (the paper)."""
    buildings: BuildingsConfig | None = None
    """A map of buildings (:mod:`.buildings`) whose prisms decide the line of sight of the
    air-to-ground channel; ``None``: none (the channel's LoS probability)."""

    @property
    def cell(self) -> float:
        return self.side / self.cells_per_side


class EnergyConfig(_Model):
    """``uavs.energy``: a battery drawn by the rotary-wing propulsion power
    (:mod:`uavmulti.sim.energy`); absent: the paper's fixed T slots alone."""

    model: Literal["rotary_wing"] = "rotary_wing"
    """The power model: Zeng, Xu and Zhang's rotary-wing UAV (their default parameters)."""
    battery_wh: PositiveNum = 60.0
    """Each UAV's battery, watt-hours."""
    speed_mps: PositiveNum = 10.0
    """Flight speed between hover points, m/s."""
    slot_s: PositiveNum | None = None
    """Slot duration, seconds; ``None``: one cell side at ``speed_mps`` (the longest move)."""
    charging_points: Annotated[list[Pair], Field(max_length=MAX_CHARGING_POINTS)] | None = None
    """Hover points ``[x, y]`` (metres) where a UAV that hovers recharges at ``charge_w``
    instead of draining (``None``: none)."""
    charge_w: PositiveNum | None = None
    """The charging power at a charging point, watts (needed with ``charging_points``)."""


class UAVConfig(_Model):
    count: Count = 1
    start: Literal["center", "random"] | list[Pair] = "center"
    """``center``, ``random`` (a uniform hover point per UAV per episode) or a list of hover points:
    one per UAV, or one shared by all."""
    coverage_radius: PositiveNum | None = None
    """R in metres; ``None`` means half a cell side (l/2)."""
    slots: Count = 67
    """T: hover slots per episode (the battery)."""
    altitude: PositiveNum | None = None
    """Metres: the UAVs' altitude (needed by ``coverage.model: a2g`` unless ``altitudes`` is
    given), or their start altitude when ``altitudes`` is given."""
    altitudes: list[PositiveNum] | None = None
    """Metres, strictly increasing, at least two (``a2g`` only): the levels a UAV can climb and
    descend between (actions 9 and 10)."""
    capacity: Count | None = None
    """At most this many users served by one UAV in a slot (``None``: no limit)."""
    energy: EnergyConfig | None = None
    """A battery per UAV drawn by the propulsion power; a UAV whose battery is empty lands
    (``None``: none, the paper's fixed T slots)."""

    @field_validator("altitudes")
    @classmethod
    def _increasing(cls, levels: list[float] | None) -> list[float] | None:
        if levels is None:
            return None
        if len(levels) < 2:
            raise ValueError(
                f"expected at least two altitudes (one fixed altitude: use uavs.altitude), "
                f"got {len(levels)}"
            )
        for i in range(1, len(levels)):
            if not levels[i] > levels[i - 1]:
                raise ValueError(
                    f"must be strictly increasing, got {levels[i - 1]:g} then {levels[i]:g} m "
                    f"at [{i - 1}], [{i}]"
                )
        return levels


class Cluster(_Model):
    weight: NonNegativeNum
    mean: Pair
    variance: NonNegativeNum | NonNegativePair | None = None
    """σ² in m² (one number, or [σx², σy²])."""
    std: NonNegativeNum | NonNegativePair | None = None
    """σ in m; replaces ``variance``."""
    velocity: Pair | None = None
    """This cluster's own velocity [vx, vy] in m/slot (overrides ``mobility.speed/direction``)."""

    @model_validator(mode="after")
    def _one_spread(self) -> Cluster:
        if (self.variance is None) == (self.std is None):
            raise ValueError("give exactly one of `variance` (m²) or `std` (m)")
        return self

    @property
    def sigma(self) -> tuple[float, float]:
        """Standard deviation (σx, σy) in metres."""
        if self.std is not None:
            s = self.std
            return (float(s), float(s)) if not isinstance(s, tuple) else (float(s[0]), float(s[1]))
        v = self.variance
        assert v is not None
        if not isinstance(v, tuple):
            return (math.sqrt(v), math.sqrt(v))
        return (math.sqrt(v[0]), math.sqrt(v[1]))


class UsersConfig(_Model):
    count: Count = 100
    out_of_area: Literal["resample", "clip", "keep"] = "resample"
    clusters: list[Cluster] = Field(min_length=1)
    mobility: MobilityConfig | None = None
    """How users move (``drift`` when ``model`` is absent); ``None``: stationary users, unless a
    cluster has its own ``velocity``."""

    @field_validator("clusters")
    @classmethod
    def _weights_sum_to_one(cls, clusters: list[Cluster]) -> list[Cluster]:
        total = math.fsum(c.weight for c in clusters)
        if not abs(total - 1.0) <= _TOL:
            raise ValueError(f"cluster weights must sum to 1, got {total:g}")
        return clusters

    @property
    def moving(self) -> bool:
        """True when any user can move during an episode."""
        return self.mobility is not None or any(c.velocity is not None for c in self.clusters)


class RewardConfig(_Model):
    new_point_bonus: Num = 0.2
    """g: bonus for hovering over a point no UAV hovered before in this episode."""
    out_of_area_penalty: NonPositiveNum = -1.0
    """P ≤ 0: added when an action would leave the area (the UAV stays)."""
    fairness: StrictBool = True
    """Include Jain's index F_t in the reward."""
    mode: Literal["individual", "team"] = "individual"
    """How ΔN_t is credited with several UAVs (``docs/model.md``)."""
    overlap_penalty: NonPositiveNum = 0.0
    """Added to each UAV that shares its hover point with another UAV in a slot (beyond the paper)."""


class ObservationConfig(_Model):
    mode: Literal["paper", "team", "map", "demand", "demand_pyramid"] = "paper"
    history: Count = 10
    """H: rows of the paper observation window."""
    hotspot_prior: StrictBool = False
    """``map`` mode: add a channel with the scenario's user density (the GMM) on the lattice."""
    action_mask: StrictBool = False
    """Observations as ``{"observation": ..., "action_mask": ...}`` dicts and the mask in every
    ``info`` too (PettingZoo's convention; 1 = legal action); off: plain observations."""


class Scenario(_Model):
    """A whole scenario. Build it with :func:`load_scenario`; derive variants with :meth:`replace`."""

    name: Annotated[StrictStr, BeforeValidator(_name), Field(min_length=1)]
    description: StrictStr = ""
    area: Area = Area()
    uavs: UAVConfig = UAVConfig()
    users: UsersConfig
    reward: RewardConfig = RewardConfig()
    observation: ObservationConfig = ObservationConfig()
    coverage: CoverageConfig = CoverageConfig()
    #: the footprints of ``area.buildings`` (set by the checks; None without)
    _buildings: Footprints | None = PrivateAttr(default=None)

    @model_validator(mode="after")
    def _cross_checks(self, info: ValidationInfo) -> Scenario:
        check_scenario(self)
        base = (info.context or {}).get("base") if isinstance(info.context, dict) else None
        self._buildings = check_buildings(self, base)
        return self

    @property
    def buildings(self) -> Footprints | None:
        """The buildings of ``area.buildings`` (:class:`~.raycast.Footprints`), None without."""
        return self._buildings

    @property
    def los_model(self) -> str:
        """How the channel decides a line of sight: ``"mean"`` (the LoS probability averaged
        into the path loss), ``"random"`` (a draw per user and slot) or ``"buildings"`` (ray
        casting through ``area.buildings``); ``"mean"`` for the disk model too."""
        return "buildings" if self.area.buildings is not None else self.coverage.los

    # -- derived quantities -------------------------------------------------------------
    @property
    def coverage_radius(self) -> float:
        """R in metres: ``uavs.coverage_radius`` (default l/2) for the disk model; for ``a2g``
        the ground radius at the start altitude (``radii[start_level]``)."""
        if self.coverage.uses_channel:
            return self.radii[self.start_level]
        r = self.uavs.coverage_radius
        return self.area.cell / 2.0 if r is None else float(r)

    @property
    def altitude_levels(self) -> tuple[float, ...]:
        """The altitudes a UAV can fly at, metres: ``uavs.altitudes``, or ``(uavs.altitude,)``,
        or ``()`` (the disk model without an altitude)."""
        a = self.uavs
        if a.altitudes is not None:
            return tuple(float(h) for h in a.altitudes)
        return () if a.altitude is None else (float(a.altitude),)

    @property
    def start_level(self) -> int:
        """The index in :attr:`altitude_levels` of the UAVs' start altitude (0 when the list
        is not given: the lowest)."""
        a = self.uavs
        if a.altitudes is None or a.altitude is None:
            return 0
        return self.altitude_levels.index(float(a.altitude))

    @property
    def n_levels(self) -> int:
        return max(1, len(self.altitude_levels))

    @property
    def n_actions(self) -> int:
        """9 (the paper's moves), or 11 with altitude levels (9 climb, 10 descend)."""
        return 11 if self.n_levels > 1 else 9

    @property
    def channel(self) -> Channel | None:
        """The air-to-ground channel (``coverage.model: a2g``); None for the disk model."""
        return self.coverage.channel

    @property
    def radii(self) -> tuple[float, ...]:
        """The ground coverage radius per altitude level (``n_levels`` values), metres: the
        disk's radius, or where the mean path loss reaches the threshold."""
        if not self.coverage.uses_channel:
            return (self.coverage_radius,)
        return coverage_radii(self)

    @property
    def los_radii(self) -> tuple[tuple[float, float], ...] | None:
        """For ``los: random`` and buildings, per level ``(R_LoS, R_NLoS)``: where the LoS and
        the NLoS path loss reach the threshold (0.0: nobody, see :mod:`uavmulti.channel`); None
        otherwise."""
        return los_radii_of(self)

    @property
    def capacity(self) -> int | None:
        """At most this many users served by one UAV in a slot (None: no limit)."""
        return self.uavs.capacity

    @property
    def no_fly_nodes(self) -> tuple[int, ...]:
        """The sorted grid-node ids inside a no-fly zone (``area.no_fly``, boundary included;
        :func:`.airspace.no_fly_nodes`), ``()`` without zones: the nodes no move may enter."""
        return no_fly_nodes(self)

    def replace(self, **overrides: Any) -> Scenario:
        """A copy with overrides applied and validated again (every check of a file).

        Names: ``n_uavs``, ``slots``, ``coverage_radius``, ``start``, ``altitude``, ``capacity``,
        ``n_users``, ``reward_mode``,
        ``new_point_bonus``, ``out_of_area_penalty``, ``fairness``, ``overlap_penalty``,
        ``observation_mode`` (or ``obs``), ``history``, ``hotspot_prior``, ``name``; any field
        also as ``section__field`` (``users__out_of_area="clip"``). A bad override raises
        :class:`~uavmulti.scenario.ScenarioError`.
        """
        if not overrides:
            return self
        origin = source_of(self)
        source = override_source(origin, self.name, overrides)
        return build_scenario(override_data(self.model_dump(), overrides, source), source, origin)


def build_scenario(data: Any, source: str, origin: str | None = None) -> Scenario:
    """A :class:`Scenario` from parsed data, every check run; ``source`` names it in errors
    (one-line :class:`ScenarioError`). ``origin`` (default ``source``) is remembered as the file
    it came from (:func:`~.sources.source_of`)."""
    if not isinstance(data, Mapping):
        name = type(data).__name__
        kind = "an empty file" if data is None else f"{'an' if name[0] in 'aeiou' else 'a'} {name}"
        raise ScenarioError(f"{source}: expected a mapping of scenario fields, got {kind}")
    return validated(Scenario, data, source, origin, "scenario")


def validated(cls: Any, data: Mapping[str, Any], source: str, origin: str | None, kind: str) -> Any:
    """``cls.model_validate(data)`` with every failure as a one-line :class:`ScenarioError`
    naming ``source``; the result remembers ``origin`` (default ``source``) as its file.
    Shared by scenarios and scenario families."""
    base = Path(origin or source).parent if os.path.isfile(origin or source) else None
    try:
        obj = cls.model_validate(dict(data), context={"base": base})
    except ValidationError as exc:
        raise ScenarioError(validation_message(exc, source, cls)) from None
    except (ArithmeticError, RecursionError) as exc:  # a safety net: never a traceback
        raise ScenarioError(
            f"{source}: cannot check the {kind} ({exc.__class__.__name__}: {exc})"
        ) from None
    remember_source(obj, origin or source)
    return obj
