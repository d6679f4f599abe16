"""Scenario families: YAML files that give distributions instead of values.

A family file is a scenario file with a ``family:`` section (its presence makes the file a
family). Every ``reset(seed)`` of an env built on a family draws one ordinary, fully validated
:class:`~uavmulti.scenario.Scenario` from it (named ``<family>#<seed>``), then the users of
that scenario as usual. The area and lattice, the coverage radius, the reward and the
observation are fixed per family; everything under ``family:`` is drawn. Bundled families live
in ``scenarios/families/`` (``families/mixed``, ``families/paper_like``, ...); ``uavmulti
validate families/mixed`` prints a family's ranges.

Reference (``docs/scenarios.md``)
---------------------------------

Distributions (:mod:`.distributions`): an *integer* is ``5``, ``[low, high]`` (uniform over the
integers, ends included) or ``{choice: [4, 8]}``; a *real* is ``2.5``, ``[low, high]``
(uniform), ``{log_uniform: [low, high]}`` (ends > 0) or ``{choice: [...]}``, and a mapping form
may add ``exact: [values]`` with ``p_exact: p`` (with probability p the value is one of
``exact`` instead). Ranges need low ≤ high; every number is finite.

==============================  ===========================================  ===================
field                           meaning                                      default / range
==============================  ===========================================  ===================
``name``, ``description``       as in a scenario                             (name required)
``area``                        the area and lattice, fixed (as a scenario)  1000 m, 10 cells
``reward``, ``observation``     fixed, as in a scenario; ``observation``     scenario defaults
                                must not change shape between draws:
                                ``team`` needs a fixed ``family.uavs``,
                                ``map`` no ``hotspot_prior``
``family.clusters.count``       number of clusters (integer)                 required; 1–2000
``family.clusters.weights``     ``dirichlet`` (Dirichlet(α) weights) or      ``dirichlet``
                                ``equal``
``family.clusters.concentration``  α of the Dirichlet weights                1; 0.001–1000
``family.clusters.mean``        ``[[x_low, x_high], [y_low, y_high]]``,      the whole area
                                means uniform in that box (metres)           inside [0, L]²
``family.clusters.std``         σ of each cluster in metres (real),          required; ≥ 0
                                the same on both axes
``family.mobility.p_moving``    probability that a cluster moves             0; [0, 1]
``family.mobility.speed``       a moving cluster's speed, m/slot (real)      1; ≥ 0
``family.mobility.direction``   its direction in radians (real) or           ``uniform``
                                ``uniform`` (uniform in [0, 2π))
``family.users``                N, users per episode (integer)               100; ≥ 1
``family.uavs``                 K, UAVs (integer)                            1; ≥ 1
``family.slots``                T, the battery in slots (integer)            67; ≥ 1
``family.start``                ``center``, ``corners``, ``random`` or       ``center``
                                probabilities ``{center: p, corners: p,
                                random: p}`` summing to 1
``family.coverage_radius``      R in metres, fixed (null: half a cell)       null; > 0
``family.out_of_area``          as ``users.out_of_area``, fixed              ``resample``
==============================  ===========================================  ===================

``corners``: UAV i starts at area corner (c + i) mod 4 (corners counter-clockwise from (0, 0)),
c a uniform corner; ``random``: a uniform hover point per UAV, drawn with the users. Stationary
clusters get no velocity; a moving cluster gets ``speed·(cos θ, sin θ)``.

**Checks.** As strict as a scenario's (unknown keys, non-finite numbers, booleans for numbers
are errors; one line naming the file and the field), and every draw is a valid scenario: the
cluster box lies in the area; the family's *largest* draws (most users, UAVs and slots, the
widest σ at the box corners, the fastest motion, moving and stationary) pass every scenario
check, the memory budget of :mod:`.limits` included.

**Seeding.** The scenario of an episode reset with seed s is drawn from
:func:`family_rng` (s), ``np.random.default_rng(SeedSequence([s, FAMILY_STREAM]))``, a generator
independent of the env's own ``default_rng(s)``, which then draws the users exactly as for an
ordinary scenario: the episode equals an episode of ``family.draw(s)`` reset with seed s. A reset
without a seed continues both generators. Draw order (part of the contract): cluster count,
weights, means (x then y), σ, moving flags, speeds, directions, N, K, T, start kind, corner.

**Membership.** :meth:`ScenarioFamily.contains` says whether a scenario could be drawn: the same
area, lattice, coverage radius and ``out_of_area``; N, K, T and the cluster count within their
ranges; every mean in the box, σ (each axis) in the σ distribution's support, every moving
cluster's speed (and direction) in range (a moving cluster needs ``p_moving > 0``, a stationary
one ``p_moving < 1`` or a speed range reaching 0), no random walk, equal weights where the
family's are equal, and a start the family can give (any start when ``random`` has p > 0). The
reward and the observation are not part of it. A DQN model trained on a family is accepted on any
scenario inside it (:mod:`uavmulti.policies.dqn`).
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from typing import Annotated, Any, Literal

import numpy as np
from annotated_types import Ge, Le
from pydantic import (
    BeforeValidator,
    Field,
    StrictStr,
    ValidationError,
    model_serializer,
    model_validator,
)

from .distributions import IntDist, Prob, RealDist, StartDist
from .errors import FieldRuleError, ScenarioError, validation_message
from .family_overrides import family_override_data
from .family_support import family_contains
from .overrides import override_source
from .schema import (
    Area,
    Num,
    ObservationConfig,
    PositiveNum,
    RewardConfig,
    Scenario,
    _Model,
    _name,
    build_scenario,
    validated,
)
from .sources import source_of

__all__ = [
    "FAMILY_STREAM",
    "MAX_CLUSTERS",
    "ScenarioFamily",
    "build_family",
    "family_rng",
    "is_family_data",
]

#: Mixed into the episode seed for the scenario draw (independent of the users' generator).
FAMILY_STREAM = 0xFA7E1
#: The most clusters a family draws (what a scenario file of the largest size can hold).
MAX_CLUSTERS = 2000


def family_rng(seed: int) -> np.random.Generator:
    """The generator that draws the scenario of an episode reset with ``seed``."""
    return np.random.default_rng(np.random.SeedSequence([int(seed), FAMILY_STREAM]))


class ClustersSpec(_Model):
    count: IntDist
    weights: Literal["dirichlet", "equal"] = "dirichlet"
    concentration: Annotated[Num, Ge(1e-3), Le(1e3)] = 1.0
    mean: tuple[tuple[Num, Num], tuple[Num, Num]] | None = None
    std: RealDist

    @model_validator(mode="after")
    def _ranges(self) -> ClustersSpec:
        if self.count.high > MAX_CLUSTERS:
            raise FieldRuleError(
                f"family.clusters.count: at most {MAX_CLUSTERS} clusters, got {self.count.describe()}"
            )
        for axis, (lo, hi) in zip("xy", self.mean or (), strict=False):
            if not lo <= hi:
                raise FieldRuleError(
                    f"family.clusters.mean: the {axis} range needs low ≤ high, got [{lo:g}, {hi:g}]"
                )
        if self.std.low < 0:
            raise FieldRuleError(
                f"family.clusters.std: σ must be ≥ 0, got {self.std.describe('m')}"
            )
        return self


class MobilitySpec(_Model):
    p_moving: Prob = 0.0
    speed: RealDist = RealDist(uniform=(1.0, 1.0))
    direction: Literal["uniform"] | RealDist = "uniform"

    @model_validator(mode="after")
    def _ranges(self) -> MobilitySpec:
        if self.speed.low < 0:
            raise FieldRuleError(
                f"family.mobility.speed: must be ≥ 0, got {self.speed.describe('m/slot')}"
            )
        return self


class FamilySpec(_Model):
    clusters: ClustersSpec
    mobility: MobilitySpec = MobilitySpec()
    users: IntDist = IntDist(uniform=(100, 100))
    uavs: IntDist = IntDist(uniform=(1, 1))
    slots: IntDist = IntDist(uniform=(67, 67))
    start: StartDist = StartDist(center=1.0)
    coverage_radius: PositiveNum | None = None
    out_of_area: Literal["resample", "clip", "keep"] = "resample"
    cells_per_side: IntDist | None = None

    @model_serializer(mode="wrap")
    def _dump(self, handler: Any) -> Any:
        """Without ``cells_per_side`` when it is not drawn: a family's record (a model's
        metadata) stays what it was before the field existed."""
        out = handler(self)
        if isinstance(out, dict) and out.get("cells_per_side", 0) is None:
            del out["cells_per_side"]
        return out


# the field names of a drawn scenario -> the family's, for messages about the largest draw
_RENAMES = (
    (re.compile(r"users\.clusters\[\d+\] \(σ\)"), "family.clusters.std"),
    (re.compile(r"users\.clusters(\[\d+\])?"), "family.clusters"),
    (re.compile(r"users\.count"), "family.users"),
    (re.compile(r"users\.mobility"), "family.mobility"),
    (re.compile(r"users\.out_of_area"), "family.out_of_area"),
    (re.compile(r"uavs\.slots"), "family.slots"),
    (re.compile(r"uavs\.count"), "family.uavs"),
    (re.compile(r"uavs\.coverage_radius"), "family.coverage_radius"),
    (re.compile(r"uavs\.start"), "family.start"),
)


class ScenarioFamily(_Model):
    """A scenario family (module docstring). Build it with :func:`build_family` or
    :func:`uavmulti.scenario.load_scenario`; draw scenarios with :meth:`draw`."""

    name: Annotated[StrictStr, BeforeValidator(_name), Field(min_length=1)]
    description: StrictStr = ""
    family: FamilySpec
    area: Area = Area()
    reward: RewardConfig = RewardConfig()
    observation: ObservationConfig = ObservationConfig()

    @model_validator(mode="after")
    def _cross_checks(self) -> ScenarioFamily:
        if self.area.no_fly:
            raise FieldRuleError(
                "area.no_fly: a family draws no no-fly zones; give them in a scenario"
            )
        if self.area.buildings is not None:
            raise FieldRuleError(
                "area.buildings: a family draws no buildings; give them in a scenario"
            )
        cells = self.family.cells_per_side
        if cells is not None and cells.high > self.area.cells_per_side:
            raise FieldRuleError(
                f"family.cells_per_side: at most area.cells_per_side "
                f"({self.area.cells_per_side}, the largest area), got {cells.describe()}"
            )
        if cells is not None and self.observation.mode in ("map", "demand"):
            raise FieldRuleError(
                f"observation.mode: {self.observation.mode!r} has a shape that depends on the "
                f"lattice, which this family draws (family.cells_per_side): use paper, team or "
                f"demand_pyramid"
            )
        side = self.smallest_side
        for axis, (lo, hi) in zip("xy", self.mean_box_in(side), strict=True):
            if not (0.0 <= lo and hi <= side):
                raise FieldRuleError(
                    f"family.clusters.mean: the {axis} range [{lo:g}, {hi:g}] must lie in "
                    f"[0, {side:g}] (the area)"
                )
        obs, k = self.observation, self.family.uavs
        if obs.mode == "team" and not k.fixed:
            raise FieldRuleError(
                f"observation.mode: 'team' has a shape that depends on the team size, which this "
                f"family draws ({k.describe()}): fix family.uavs or use paper, map, demand or "
                f"demand_pyramid"
            )
        if obs.mode == "map" and obs.hotspot_prior:
            raise FieldRuleError(
                "observation.hotspot_prior: the prior depends on the drawn clusters: not "
                "available for a family"
            )
        self.largest_draws()  # every scenario check, on the draws that bound all others
        return self

    # ------------------------------------------------------------------ derived
    @property
    def mean_box(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """``((x_low, x_high), (y_low, y_high))`` of the cluster means (in the largest area)."""
        return self.mean_box_in(self.area_of(self.largest_cells).side)

    def mean_box_in(self, side: float) -> tuple[tuple[float, float], tuple[float, float]]:
        """The box of the cluster means in a drawn area of side ``side``."""
        return self.family.clusters.mean or ((0.0, side), (0.0, side))

    @property
    def largest_cells(self) -> int:
        """Cells a side of the largest area the family draws."""
        cells = self.family.cells_per_side
        return self.area.cells_per_side if cells is None else cells.high

    @property
    def smallest_side(self) -> float:
        cells = self.family.cells_per_side
        return self.area.side if cells is None else self.area_of(cells.low).side

    def area_of(self, cells: int) -> Area:
        """The area of a draw with ``cells`` cells a side (the family's cell side kept)."""
        if cells == self.area.cells_per_side:
            return self.area
        return Area(side=cells * self.area.cell, cells_per_side=cells)

    @property
    def coverage_radius(self) -> float:
        r = self.family.coverage_radius
        return self.area.cell / 2.0 if r is None else float(r)

    @property
    def max_uavs(self) -> int:
        return self.family.uavs.high

    def _data(self, name: str, **parts: Any) -> dict[str, Any]:
        f = self.family
        return {
            "name": name,
            "description": f"drawn from the scenario family {self.name}",
            "area": parts.get("area", self.area),
            "uavs": {
                "count": parts["k"],
                "start": parts["start"],
                "coverage_radius": f.coverage_radius,
                "slots": parts["slots"],
            },
            "users": {
                "count": parts["n"],
                "out_of_area": f.out_of_area,
                "clusters": parts["clusters"],
            },
            "reward": self.reward,
            "observation": self.observation,
        }

    def largest_draws(self) -> list[Scenario]:
        """Scenarios that bound every draw: most users, UAVs and slots, the widest σ at the box
        corner nearest the boundary and at the farthest corner, moving at the fastest speed and
        stationary (as the family allows). Raises :class:`FieldRuleError` (family fields named)
        when one fails a scenario check (memory, numbers, mass inside the area)."""
        f = self.family
        (x0, x1), (y0, y1) = self.mean_box
        area = self.area_of(self.largest_cells)
        side, sigma = area.side, f.clusters.std.high

        def nearest(lo: float, hi: float) -> float:  # the end nearest the area's boundary
            return lo if min(lo, side - lo) <= min(hi, side - hi) else hi

        speeds: list[float | None] = []
        if f.mobility.p_moving < 1 or f.mobility.speed.low == 0:
            speeds.append(None)
        if f.mobility.p_moving > 0 and f.mobility.speed.high > 0:
            speeds.append(f.mobility.speed.high)
        out = []
        for v in speeds[::-1]:  # moving first: the env's template
            for mean in ((nearest(x0, x1), nearest(y0, y1)), (x1, y1)):
                cl = {"weight": 1.0, "mean": mean, "std": sigma}
                if v is not None:
                    cl["velocity"] = (v, 0.0)
                data = self._data(
                    self.name,
                    k=f.uavs.high,
                    n=f.users.high,
                    slots=f.slots.high,
                    start="center",
                    clusters=[cl],
                    area=area,
                )
                try:
                    out.append(Scenario.model_validate(data))
                except ValidationError as exc:
                    msg = validation_message(exc, "@", Scenario).removeprefix("@: ")
                    for rx, new in _RENAMES:
                        msg = rx.sub(new, msg)
                    raise FieldRuleError(
                        f"{msg} (checked on the family's largest draw: {f.users.high} users, "
                        f"{f.uavs.high} UAVs, {f.slots.high} slots, σ = {sigma:g} m)"
                    ) from None
        return out

    def largest(self) -> Scenario:
        """The first of :meth:`largest_draws` (named as the family): an env's scenario before
        its first reset (its spaces hold for every draw)."""
        return self.largest_draws()[0]

    # ------------------------------------------------------------------ drawing
    def draw(self, seed: int | np.random.Generator, name: str | None = None) -> Scenario:
        """One scenario: from :func:`family_rng` (``seed``), or from a generator (which advances).
        Named ``name`` (default ``<family>#<seed>``)."""
        rng = seed if isinstance(seed, np.random.Generator) else family_rng(seed)
        if name is None:
            name = f"{self.name}#{seed}" if not isinstance(seed, np.random.Generator) else self.name
        f, c = self.family, self.family.clusters
        # the lattice first, only where the family draws it (the other draws keep their order)
        area = self.area if f.cells_per_side is None else self.area_of(f.cells_per_side.sample(rng))
        k = c.count.sample(rng)
        if c.weights == "equal":
            w = np.full(k, 1.0 / k)
        else:
            w = rng.dirichlet(np.full(k, c.concentration))
            w = w / w.sum()
        (x0, x1), (y0, y1) = self.mean_box_in(area.side)
        mx = np.clip(x0 + (x1 - x0) * rng.random(k), x0, x1)
        my = np.clip(y0 + (y1 - y0) * rng.random(k), y0, y1)
        sig = c.std.sample(rng, k)
        m = f.mobility
        moving = rng.random(k) < m.p_moving
        speed = m.speed.sample(rng, k)
        theta = rng.random(k) * (2 * math.pi) if m.direction == "uniform" else None
        if not isinstance(m.direction, str):
            theta = m.direction.sample(rng, k)
        assert theta is not None
        n, n_uavs, slots = f.users.sample(rng), f.uavs.sample(rng), f.slots.sample(rng)
        kind, corner = f.start.sample(rng)
        clusters = []
        for i in range(k):
            cl: dict[str, Any] = {"weight": float(w[i]), "mean": (float(mx[i]), float(my[i]))}
            cl["std"] = float(sig[i])
            if moving[i]:
                s, t = float(speed[i]), float(theta[i])
                cl["velocity"] = (s * math.cos(t), s * math.sin(t))
            clusters.append(cl)
        start: Any = kind
        if kind == "corners":
            L = area.side
            corners = ((0.0, 0.0), (L, 0.0), (L, L), (0.0, L))
            start = [corners[(corner + i) % 4] for i in range(n_uavs)]
        data = self._data(
            name, k=n_uavs, n=n, slots=slots, start=start, clusters=clusters, area=area
        )
        origin = source_of(self) or self.name
        return build_scenario(data, source=f"{origin}: draw {name!r}", origin=origin)

    def contains(self, scenario: Scenario) -> str | None:
        """``None`` when ``scenario`` could be drawn from this family, else why not (one line
        naming the field; module docstring)."""
        return family_contains(self, scenario)

    # ------------------------------------------------------------------ overrides, text
    def replace(self, **overrides: Any) -> ScenarioFamily:
        """A copy with overrides applied and validated again. Names as for
        :meth:`Scenario.replace` where they make sense for a family: ``n_uavs``, ``slots``,
        ``n_users`` (a number fixes them, ``[low, high]`` is a range), ``start``,
        ``coverage_radius``, ``out_of_area``, the reward and observation names (``obs``,
        ``reward_mode``, ...), ``name``, and any field as ``section__field``
        (``family__clusters__count``)."""
        if not overrides:
            return self
        origin = source_of(self)
        source = override_source(origin, self.name, overrides)
        data = family_override_data(self.model_dump(), overrides, source)
        return build_family(data, source, origin)

    def summary(self) -> str:
        """The line ``uavmulti validate`` prints: the family's ranges."""
        f, c = self.family, self.family.clusters
        (x0, x1), (y0, y1) = self.mean_box
        weights = "equal" if c.weights == "equal" else f"Dirichlet({c.concentration:g})"
        m = f.mobility
        if m.p_moving > 0:
            way = "direction uniform" if m.direction == "uniform" else m.direction.describe("rad")
            motion = (
                f"{100 * m.p_moving:.3g} % of clusters moving at {m.speed.describe('m/slot')} "
                f"({way})"
            )
        else:
            motion = "stationary clusters"
        a = self.area
        lattice = f"{a.side:g} m × {a.side:g} m in {a.cells_per_side}×{a.cells_per_side} cells"
        if f.cells_per_side is not None:
            lo, hi = f.cells_per_side.low, f.cells_per_side.high
            lattice = (
                f"{f.cells_per_side.describe()} cells a side of {a.cell:g} m "
                f"({self.area_of(lo).side:g}–{self.area_of(hi).side:g} m)"
            )
        return (
            f"{self.name}: a scenario family: {c.count.counted('cluster')} ({weights} weights), "
            f"means in [{x0:g}, {x1:g}] × [{y0:g}, {y1:g}] m, σ {c.std.describe('m')}, {motion}, "
            f"{f.users.counted('user')}, {f.uavs.counted('UAV')}, {f.slots.counted('slot')}, "
            f"{f.start.describe()}, R = {self.coverage_radius:g} m, {lattice}, "
            f"observation {self.observation.mode}"
        )


def is_family_data(data: Any) -> bool:
    """Whether parsed YAML is a family (a mapping with a ``family`` key)."""
    return isinstance(data, Mapping) and "family" in data


def build_family(data: Any, source: str, origin: str | None = None) -> ScenarioFamily:
    """A :class:`ScenarioFamily` from parsed data, every check run; errors are one-line
    :class:`ScenarioError` naming ``source``."""
    if not isinstance(data, Mapping):
        raise ScenarioError(f"{source}: expected a mapping of family fields")
    return validated(ScenarioFamily, data, source, origin, "family")
