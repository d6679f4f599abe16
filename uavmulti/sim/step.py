"""The world's rules for one scenario: start an episode, play a slot, score the next slot's actions.

:class:`WorldRules` holds what does not change during a run (lattice, radius, slots, users'
mixture, reward coefficients, start points, the move table) and advances a
:class:`~uavmulti.sim.state.WorldState` in place. No PettingZoo here: the env
(:mod:`uavmulti.envs.coverage`) checks actions and builds its dictionaries around these calls, and a
planner can drive the same rules on a copy of the env's world::

    rules = env.rules
    world = copy.deepcopy(env.world)          # the coverage tables are shared, not copied
    rewards = rules.step(world, [3, 1])       # one slot for K = 2 UAVs: SlotRewards

The slot itself, :meth:`WorldRules.step` in its five phases (move, cover, serve, score,
record), and the look-ahead :meth:`WorldRules.action_rewards` are those of
:class:`~uavmulti.sim.slot.SlotRule`, which :class:`WorldRules` inherits.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np

from ..channel import Channel, los_distance, path_loss_db
from ..lattice import N_ACTIONS, Lattice, MoveTable, node_id
from ..scenario import Scenario
from .coverage import EpisodeCoverage, coverage_tables
from .energy import EnergyModel
from .legality import ground_masks, legal_move_table, mask_table, refusal_table
from .mobility import draw_track
from .rewards import RewardCoefficients, Tally
from .shading import BuildingShade
from .sinr import SinrLog, SinrModel
from .slot import CLIMB, DESCEND, SlotRule, action_names
from .state import WorldState
from .users import Mixture, jitter_offsets, mixture_of, sample_users

__all__ = ["CLIMB", "DESCEND", "WorldRules", "action_names", "start_points"]


def start_points(
    scenario: Scenario, lattice: Lattice, n_uavs: int
) -> tuple[tuple[int, int], ...] | None:
    """The K start hover points (half-cell coordinates) of ``uavs.start``; None for ``random``."""
    st = scenario.uavs.start
    if isinstance(st, list):
        pts = [tuple(map(int, p)) for p in lattice.to_half(np.array(st, dtype=np.float64))]
        return tuple(pts * n_uavs if len(pts) == 1 else pts)  # type: ignore[arg-type]
    if st == "center":
        n = lattice.n
        return ((n // 2, n // 2),) * n_uavs
    return None


def _energy_model(scenario: Scenario, lattice: Lattice) -> EnergyModel | None:
    """The batteries of ``uavs.energy`` on this lattice's cell side; None without."""
    cfg = scenario.uavs.energy
    if cfg is None:
        return None
    points = cfg.charging_points or []
    n = lattice.n
    nodes = tuple(
        node_id(int(x), int(y), n) for x, y in lattice.to_half(np.array(points, dtype=np.float64))
    )
    return EnergyModel.from_config(cfg, lattice.cell, scenario.n_actions, nodes)


class _RadioAndMobility(NamedTuple):
    """A scenario's radio settings and its users' track mobility, as the rules keep them
    (:func:`_radio_and_mobility`)."""

    n_actions: int
    radii: tuple[float, ...]
    altitudes: tuple[float, ...]
    start_level: int
    capacity: int | None
    channel: Channel | None
    los_radii: tuple[tuple[float, float], ...] | None
    track_mobility: Any


def _radio_and_mobility(scenario: Scenario) -> _RadioAndMobility:
    """The derived radio values of a scenario (the scenario layer computes them) and the
    mobility section when users follow tracks (a model other than drift)."""
    mob = scenario.users.mobility
    return _RadioAndMobility(
        n_actions=scenario.n_actions,
        radii=tuple(float(r) for r in scenario.radii),
        altitudes=scenario.altitude_levels,
        start_level=scenario.start_level,
        capacity=scenario.capacity,
        channel=scenario.channel,
        los_radii=scenario.los_radii if scenario.los_model == "random" else None,
        track_mobility=mob if mob is not None and mob.model != "drift" else None,
    )


@dataclass(frozen=True, eq=False)
class WorldRules(SlotRule):
    """Everything fixed for a run of one scenario; :meth:`reset` here, :meth:`step` and
    :meth:`action_rewards` from :class:`~uavmulti.sim.slot.SlotRule` (the rule of one slot)."""

    lattice: Lattice
    radius: float  # the coverage radius at the start level (the disk's R)
    slots: int  # T
    n_users: int  # N
    n_uavs: int  # K
    mixture: Mixture
    moving: bool  # whether users move (cluster drift, a random walk or tracks), computed once
    coef: RewardCoefficients
    #: the K start hover points in half-cell coordinates, or None for a random start
    start_halfcell: tuple[tuple[int, int], ...] | None
    #: every hover point in half-cell coordinates outside the no-fly zones (random starts draw
    #: from these)
    points_halfcell: tuple[tuple[int, int], ...]
    moves: MoveTable
    n_actions: int = N_ACTIONS  # 9, or 11 with altitude levels (CLIMB, DESCEND)
    radii: tuple[float, ...] = ()  # ground radius per altitude level (mean path loss); (radius,)
    n_levels: int = 1
    start_level: int = 0  # every UAV's level at reset
    capacity: int | None = None  # users one UAV serves in a slot at most (None: no limit)
    altitudes: tuple[float, ...] = ()  # metres per level (``()``: disk without an altitude)
    channel: Channel | None = None  # the air-to-ground channel (None: disk)
    los_radii: tuple[tuple[float, float], ...] | None = None  # ``los: random``: (R_LoS, R_NLoS)
    track_mobility: Any = None  # ``users.mobility`` of a track model (random waypoint, ...)
    #: the grid nodes no move may enter (``Scenario.no_fly_nodes``; ``()``: no zones)
    no_fly: tuple[int, ...] = ()
    energy: EnergyModel | None = None  # ``uavs.energy``: the batteries (None: none)
    sinr: SinrModel | None = None  # ``coverage.model: sinr`` (None: no interference)
    #: ``area.buildings``: the line of sight by ray casting, per level (None: no buildings)
    shade: BuildingShade | None = None
    #: set from the lattice and the levels (:func:`uavmulti.sim.legality.refusal_table`)
    refusals: tuple[tuple[tuple[bool, ...], ...], ...] = field(default=(), init=False)

    def __post_init__(self) -> None:
        refusals = refusal_table(self.lattice.n, self.n_levels, self.no_fly)
        object.__setattr__(self, "refusals", refusals)
        if not self.radii:
            object.__setattr__(self, "radii", (self.radius,))
        if len(self.radii) != self.n_levels:
            raise ValueError(f"radii: {len(self.radii)} values for {self.n_levels} levels")
        if self.n_actions != (N_ACTIONS if self.n_levels == 1 else N_ACTIONS + 2):
            raise ValueError(f"n_actions: {self.n_actions} for {self.n_levels} levels")

    @classmethod
    def from_scenario(cls, scenario: Scenario, shared: WorldRules | None = None) -> WorldRules:
        """The rules of a (validated, overrides applied) scenario; K = ``uavs.count``. With
        ``shared`` (rules of a scenario on the same area, lattice and no-fly zones), its lattice,
        hover points and move table are reused instead of built again."""
        no_fly = scenario.no_fly_nodes
        if shared is None:
            lattice = Lattice(scenario.area.side, scenario.area.cells_per_side)
            n = lattice.n
            blocked = set(no_fly)
            points_halfcell = tuple(
                (int(x), int(y)) for x, y in lattice.points() if node_id(x, y, n) not in blocked
            )
            moves = legal_move_table(n, no_fly)
        else:
            lattice, points_halfcell, moves = shared.lattice, shared.points_halfcell, shared.moves
        k = scenario.uavs.count
        mix = mixture_of(scenario)
        radio = _radio_and_mobility(scenario)
        return cls(
            lattice=lattice,
            radius=scenario.coverage_radius,
            slots=scenario.uavs.slots,
            n_users=scenario.users.count,
            n_uavs=k,
            mixture=mix,
            moving=mix.moving or radio.track_mobility is not None,
            coef=RewardCoefficients.from_config(scenario.reward),
            start_halfcell=start_points(scenario, lattice, k),
            points_halfcell=points_halfcell,
            moves=moves,
            n_actions=radio.n_actions,
            radii=radio.radii,
            n_levels=len(radio.radii),
            start_level=radio.start_level,
            capacity=radio.capacity,
            altitudes=radio.altitudes,
            channel=radio.channel,
            los_radii=radio.los_radii,
            track_mobility=radio.track_mobility,
            no_fly=no_fly,
            energy=_energy_model(scenario, lattice),
            sinr=SinrModel.from_scenario(scenario),
            shade=BuildingShade.of(scenario, lattice),
        )

    def for_scenario(self, scenario: Scenario) -> WorldRules:
        """The rules of another scenario (a scenario family's draw), sharing this one's lattice,
        hover points and move table when the area, lattice and no-fly zones are the same."""
        lat = self.lattice
        same = (scenario.area.side, scenario.area.cells_per_side) == (lat.side, lat.cells)
        same = same and scenario.no_fly_nodes == self.no_fly
        return WorldRules.from_scenario(scenario, shared=self if same else None)

    def action_masks(self, world: WorldState) -> np.ndarray:
        """(K, n_actions) int8, a fresh array: each UAV's legal actions in ``world`` (1 =
        legal; :func:`uavmulti.sim.legality.mask_table`, the rule the slot refuses by)."""
        masks = mask_table(self.lattice.n, self.n_levels, self.no_fly)[world.level, world.nodes]
        return masks if world.energy is None else ground_masks(masks, world.landed())

    def energy_left(self, world: WorldState, slots: int) -> float:
        """The global state's remaining energy: ``(slots - t) / slots``, or with batteries the
        UAVs' mean fraction of battery left."""
        if world.energy is None or self.energy is None:
            return (slots - world.t) / slots
        return sum(world.energy) / (len(world.energy) * self.energy.battery_j)

    def energy_used(self, world: WorldState) -> list[float] | None:
        """``uavs.energy``: the joules each UAV has drawn so far (the battery less what is left,
        plus what it charged); None without batteries."""
        if self.energy is None or world.energy is None:
            return None
        b, charged = self.energy.battery_j, world.energy_charged
        if charged is None:
            return [b - e for e in world.energy]
        return [b - e + c for e, c in zip(world.energy, charged, strict=True)]

    def energy_fields(self, world: WorldState) -> dict[str, Any] | None:
        """``uavs.energy``: an episode's energy fields for the results (``docs/airspace.md``),
        in file order; None without batteries."""
        used = self.energy_used(world)
        if used is None or world.energy is None or world.landed_slots is None:
            return None
        out: dict[str, Any] = {"energy_used_j": used, "energy_left_j": list(world.energy)}
        if world.energy_charged is not None:
            out["energy_charged_j"] = list(world.energy_charged)
        out["landed_slot"] = list(world.first_landed or [])
        out["landed_slots"] = list(world.landed_slots)
        return out

    def energy_fractions(self, world: WorldState) -> list[float] | None:
        """``uavs.energy``: each UAV's battery left as a fraction; None without batteries."""
        if self.energy is None or world.energy is None:
            return None
        return self.energy.fractions(world.energy)

    def emptying(self, world: WorldState, k: int) -> list[bool] | None:
        """Per action: whether it would land UAV ``k`` (empty its battery) while a stay would
        keep it flying (:meth:`uavmulti.sim.energy.EnergyModel.empties`), the planners' energy
        rule; None without batteries and in the episode's last slot (after it nothing is
        flown, so emptying the battery costs nothing)."""
        e = self.energy
        if e is None or world.energy is None or world.t + 1 >= world.slots:
            return None
        left, node = world.energy[k], world.nodes[k]
        refused = self.refusals[world.level[k]][node]
        return [e.empties(left, node, a, refused[a]) for a in range(self.n_actions)]

    def energy_safe(self, world: WorldState, k: int, action: int) -> int:
        """``action`` for UAV ``k``, or a stay where it would land the UAV and a stay would not
        (:meth:`emptying`)."""
        bad = self.emptying(world, k)
        return 0 if bad is not None and bad[action] else action

    def sinr_figures(self, world: WorldState) -> dict[str, float] | None:
        """``coverage.model: sinr``: the episode's rate figures so far
        (:meth:`uavmulti.sim.sinr.SinrLog.figures`); None without the model."""
        log = world.sinr_log
        return None if self.sinr is None or log is None else log.figures()

    # ------------------------------------------------------------------ episode start
    def reset(self, rng: np.random.Generator) -> WorldState:
        """A new episode drawn from ``rng``: users, their motion, the start points if random.

        Draw order (fixed, part of the seeding contract): users and clusters, random start
        points, the users' random walk, then (only where the scenario has them) the users'
        tracks (:func:`uavmulti.sim.mobility.draw_track`) and the line-of-sight draws
        ``u`` (T+1, N) of ``los: random``.
        """
        k, n_users, T = self.n_uavs, self.n_users, self.slots
        mix = self.mixture
        xy0, comp = sample_users(rng, n_users, mix)
        if self.start_halfcell is None:  # random start: a uniform hover point per UAV
            points = self.points_halfcell
            pos = [points[i] for i in rng.integers(0, len(points), size=k)]
        else:
            pos = list(self.start_halfcell)
        drift = mix.moving
        velocity = mix.velocities[comp] if drift else None
        jitter = jitter_offsets(rng, n_users, T, mix.jitter_std) if drift else None
        track = None
        if self.track_mobility is not None:
            track = draw_track(rng, xy0, self.track_mobility, T, self.lattice.side)
        los_u = rng.random((T + 1, n_users)) if self.los_radii is not None else None
        coverages = self.episode_coverages(xy0, velocity, jitter, track, los_u)
        n = self.lattice.n
        level = [self.start_level] * k
        return WorldState(
            t=0,
            slots=T,
            pos=pos,
            nodes=[node_id(x, y, n) for x, y in pos],
            xy0=xy0,
            velocity=velocity,
            jitter_cum=jitter,
            cluster=comp,
            visited=set(),
            tally=Tally(n_users),
            newly=[],
            curve=[],
            last_cov=[],
            last_revisit=[False] * k,
            trajectory=[pos],
            coverage=coverages[0],
            level=level,
            track=track,
            los_u=los_u,
            coverages=coverages,
            levels_trajectory=[level],
            energy=None if self.energy is None else [self.energy.battery_j] * k,
            energy_charged=None if self.energy is None or not self.energy.charging else [0.0] * k,
            first_landed=None if self.energy is None else [None] * k,
            landed_slots=None if self.energy is None else [0] * k,
            sinr_log=None if self.sinr is None else SinrLog(),
        )

    def user_radii(self, los_u: np.ndarray, level: int) -> np.ndarray:
        """``los: random``: each user's effective radius per slot (T+1, N) at ``level``,
        ``max(R_NLoS, min(R_LoS, los_distance(u, h)))`` (``docs/model.md``). Where the NLoS
        loss is above the threshold even directly below the UAV, a user whose draw gives no
        line of sight at any distance is covered nowhere: its radius is NaN (a comparison
        with NaN is false), not 0.0 (which would still cover a user exactly below)."""
        ch = self.channel
        assert self.los_radii is not None and ch is not None
        r_los, r_nlos = self.los_radii[level]
        h = self.altitudes[level]
        d = los_distance(los_u, h, ch)
        eff = np.maximum(r_nlos, np.minimum(r_los, d))
        if r_nlos == 0.0 and path_loss_db(0.0, h, ch, "nlos") > ch.threshold_db:
            eff[d == 0.0] = np.nan
        return eff

    def episode_coverages(
        self,
        xy0: np.ndarray,
        velocity: np.ndarray | None,
        jitter: np.ndarray | None,
        track: np.ndarray | None,
        los_u: np.ndarray | None,
    ) -> tuple[EpisodeCoverage, ...]:
        """One :class:`EpisodeCoverage` per altitude level for these users (what :meth:`reset`
        builds; tests build hand-made worlds with it)."""
        lat, T = self.lattice, self.slots
        shade = self.shade
        if shade is not None:  # among buildings: R_LoS is the farthest a user is covered
            reach = [s.r_los for s in shade.levels]
            if track is None and velocity is None and jitter is None:  # a table per level
                return tuple(
                    EpisodeCoverage(lat, r, T, xy0, None, None, table=tab, shade=s)
                    for r, tab, s in zip(reach, shade.tables(xy0), shade.levels, strict=True)
                )
            return tuple(
                EpisodeCoverage(lat, r, T, xy0, velocity, jitter, track=track, shade=s)
                for r, s in zip(reach, shade.levels, strict=True)
            )
        if los_u is None:
            if track is None and self.n_levels == 1:
                return (EpisodeCoverage(lat, self.radii[0], T, xy0, velocity, jitter),)
            if track is None and velocity is None and jitter is None:  # stationary: a table each
                tables = coverage_tables(lat, xy0, self.radii)
                return tuple(
                    EpisodeCoverage(lat, r, T, xy0, None, None, table=tab)
                    for r, tab in zip(self.radii, tables, strict=True)
                )
            return tuple(
                EpisodeCoverage(lat, r, T, xy0, velocity, jitter, track=track) for r in self.radii
            )
        return tuple(
            EpisodeCoverage(
                lat, r, T, xy0, velocity, jitter, track=track, radii=self.user_radii(los_u, lv)
            )
            for lv, r in enumerate(self.radii)
        )
