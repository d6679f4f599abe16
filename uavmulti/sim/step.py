"""The world's rules for one scenario: start an episode, play a slot, score the next slot's actions.

:class:`WorldRules` holds what does not change during a run (lattice, radius, slots, users'
mixture, reward coefficients, start points, the move table) and advances a
:class:`~uavmulti.sim.state.WorldState` in place. No PettingZoo here: the env
(:mod:`uavmulti.envs.coverage`) checks actions and builds its dictionaries around these calls, and a
planner can drive the same rules on a copy of the env's world::

    rules = env.rules
    world = copy.deepcopy(env.world)          # the coverage tables are shared, not copied
    rewards = rules.step(world, [3, 1])       # one slot for K = 2 UAVs: SlotRewards

A slot: 1. every UAV moves (:func:`uavmulti.lattice.apply_moves`'s rule, tabulated), or climbs
or descends one altitude level (actions :data:`CLIMB` and :data:`DESCEND`, with altitude levels;
refused at the top and the bottom like a move out of the area: the UAV stays, the penalty
applies; the ground node is kept, so it is no new hover point); 2. the users move to slot t;
3. each UAV covers the users within its level's radius (per user with a line-of-sight draw);
with a capacity each UAV serves at most C of them (:func:`uavmulti.sim.capacity.serve`), and the
served sets are the coverage from here on; the reward terms follow
(:func:`uavmulti.sim.rewards.slot_rewards`); 4. the state records the slot.

Without altitude levels and without a capacity (every scenario of the paper) :meth:`step` and
:meth:`action_rewards` take the nine-action path, unchanged.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np

from ..channel import Channel, los_distance, path_loss_db
from ..lattice import N_ACTIONS, Lattice, MoveTable, move_table, node_id
from ..scenario import Scenario
from .coverage import EpisodeCoverage, coverage_tables
from .levels import CLIMB, DESCEND, action_names, action_rewards_levels, move, step_levels
from .mobility import draw_track
from .rewards import (
    RewardCoefficients,
    SlotRewards,
    Tally,
    candidate_totals,
    overlap_flags,
    slot_rewards,
)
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


class _Radio(NamedTuple):
    """A scenario's radio and motion settings, as the rules keep them (:func:`_radio`)."""

    n_actions: int
    radii: tuple[float, ...]
    altitudes: tuple[float, ...]
    start_level: int
    capacity: int | None
    channel: Channel | None
    los_radii: tuple[tuple[float, float], ...] | None
    track_mobility: Any


def _radio(scenario: Scenario) -> _Radio:
    """The derived radio values of a scenario (the scenario layer computes them) and the
    mobility section when users follow tracks (a model other than drift)."""
    mob = scenario.users.mobility
    return _Radio(
        n_actions=scenario.n_actions,
        radii=tuple(float(r) for r in scenario.radii),
        altitudes=scenario.altitude_levels,
        start_level=scenario.start_level,
        capacity=scenario.capacity,
        channel=scenario.channel,
        los_radii=scenario.los_radii,
        track_mobility=mob if mob is not None and mob.model != "drift" else None,
    )


@dataclass(frozen=True, eq=False)
class WorldRules:
    """Everything fixed for a run of one scenario; :meth:`reset`, :meth:`step`, :meth:`action_rewards`."""

    lattice: Lattice
    radius: float  # the coverage radius at the start level (the disk's R)
    slots: int  # T
    n_users: int  # N
    n_uavs: int  # K
    mixture: Mixture
    moving: bool  # whether users move (cluster drift, a random walk or tracks), computed once
    coef: RewardCoefficients
    start_h: tuple[tuple[int, int], ...] | None  # K start points, or None for a random start
    points_h: tuple[tuple[int, int], ...]  # every hover point (random starts draw from these)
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
    #: one level and no capacity: the nine-action path of :meth:`step` and :meth:`action_rewards`
    plain: bool = field(init=False, repr=False)

    def __post_init__(self) -> None:
        if not self.radii:
            object.__setattr__(self, "radii", (self.radius,))
        if len(self.radii) != self.n_levels:
            raise ValueError(f"radii: {len(self.radii)} values for {self.n_levels} levels")
        object.__setattr__(self, "plain", self.n_levels == 1 and self.capacity is None)

    @classmethod
    def from_scenario(cls, scenario: Scenario, shared: WorldRules | None = None) -> WorldRules:
        """The rules of a (validated, overrides applied) scenario; K = ``uavs.count``. With
        ``shared`` (rules of a scenario on the same area and lattice), its lattice, hover points
        and move table are reused instead of built again."""
        if shared is None:
            lattice = Lattice(scenario.area.side, scenario.area.cells_per_side)
            points_h = tuple((int(x), int(y)) for x, y in lattice.points())
            moves = move_table(lattice.n)
        else:
            lattice, points_h, moves = shared.lattice, shared.points_h, shared.moves
        k = scenario.uavs.count
        mix = mixture_of(scenario)
        radio = _radio(scenario)
        return cls(
            lattice=lattice,
            radius=scenario.coverage_radius,
            slots=scenario.uavs.slots,
            n_users=scenario.users.count,
            n_uavs=k,
            mixture=mix,
            moving=mix.moving or radio.track_mobility is not None,
            coef=RewardCoefficients.from_config(scenario.reward),
            start_h=start_points(scenario, lattice, k),
            points_h=points_h,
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
        )

    def for_scenario(self, scenario: Scenario) -> WorldRules:
        """The rules of another scenario (a scenario family's draw), sharing this one's lattice,
        hover points and move table when the area and lattice are the same."""
        lat = self.lattice
        same = (scenario.area.side, scenario.area.cells_per_side) == (lat.side, lat.cells)
        return WorldRules.from_scenario(scenario, shared=self if same else None)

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
        if self.start_h is None:  # random start: a uniform hover point per UAV
            pos = [self.points_h[i] for i in rng.integers(0, len(self.points_h), size=k)]
        else:
            pos = list(self.start_h)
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

    # ------------------------------------------------------------------ one slot
    def step(self, world: WorldState, actions: Sequence[int]) -> SlotRewards:
        """Play one slot: K valid actions (ints in action order) -> the slot's reward terms.

        ``world`` is advanced in place. An out-of-area action leaves its UAV where it is (the
        move table's refusal flag sets the penalty term); so does a climb at the top level or a
        descent at the bottom one.
        """
        if world.t >= world.slots:
            raise RuntimeError("the episode is over: reset first")
        if not self.plain:
            return step_levels(self, world, actions)
        mv = self.moves
        target, refused, node_h = mv.target, mv.refused, mv.node_h
        visited = world.visited
        if len(actions) == 1:  # one UAV: the same lists, built without a loop
            p, a = world.nodes[0], actions[0]
            q = target[p][a]
            nodes, out, pos, new_point = [q], [refused[p][a]], [node_h[q]], [q not in visited]
        else:
            nodes, out, pos, new_point = [], [], [], []
            for p, a in zip(world.nodes, actions, strict=True):
                q = target[p][a]
                nodes.append(q)
                out.append(refused[p][a])
                pos.append(node_h[q])
                new_point.append(q not in visited)
        t = world.t + 1
        cover = world.coverage
        table = cover.table
        cov = [table[q] for q in nodes] if table is not None else cover.nodes(nodes, t)
        coef = self.coef
        overlap = overlap_flags(nodes) if self.n_uavs > 1 and coef.overlap_penalty else None
        r = slot_rewards(cov, new_point, out, overlap, world.tally, coef)
        world.tally = tally = r.tally  # type: ignore[assignment]
        visited.update(nodes)
        world.newly.append(r.newly)
        world.curve.append(tally.covered.bit_count())  # type: ignore[union-attr]
        world.t, world.pos, world.nodes, world.last_cov = t, pos, nodes, cov
        world.last_revisit = (
            [not new_point[0]] if len(new_point) == 1 else [not v for v in new_point]
        )
        world.trajectory.append(pos)
        world.levels_trajectory.append(world.level)  # unchanged: never edited in place
        return r

    def move(self, node: int, level: int, action: int) -> tuple[int, int, bool]:
        """(ground node, level, refused) after ``action`` from ``node`` at ``level``
        (:func:`uavmulti.sim.levels.move`)."""
        return move(self, node, level, action)

    # ------------------------------------------------------------------ look-ahead
    def action_rewards(
        self, world: WorldState, k: int, committed: Mapping[int, int] | None = None
    ) -> list[float]:
        """The reward UAV ``k`` would get for each of its ``n_actions`` actions in the coming slot.

        Computed by :func:`uavmulti.sim.rewards.candidate_totals`, which is :meth:`step`'s
        :func:`uavmulti.sim.rewards.slot_rewards` term by term (the same floats), on the state at
        the start of the slot with the users where they will be in that slot (altitude levels and
        the capacity rule applied as :meth:`step` applies them). ``committed`` maps other UAV
        indices to the actions they will take (``greedy-seq``); UAVs not in it are left out
        (``greedy``: each UAV scores its actions alone).
        """
        if not self.plain:
            return action_rewards_levels(self, world, k, committed)
        mv = self.moves
        t = world.t + 1
        visited = world.visited
        cover = world.coverage
        node = world.nodes[k]
        c_nodes = mv.target[node]
        c_out = mv.refused[node]
        others = sorted(j for j in committed if j != k) if committed else []
        if not others:  # greedy, or the first UAV of greedy-seq
            table = cover.table
            cov = [table[q] for q in c_nodes] if table is not None else cover.nodes(c_nodes, t)
            return candidate_totals(
                (),
                (),
                (),
                (),
                cov,
                [q not in visited for q in c_nodes],
                c_out,
                c_nodes,
                world.tally,
                self.coef,
            )
        assert committed is not None
        o_nodes = [mv.target[world.nodes[j]][committed[j]] for j in others]
        o_out = [mv.refused[world.nodes[j]][committed[j]] for j in others]
        cov = cover.nodes([*o_nodes, *c_nodes], t)
        m = len(others)
        return candidate_totals(
            cov[:m],
            [p not in visited for p in o_nodes],
            o_out,
            o_nodes,
            cov[m:],
            [p not in visited for p in c_nodes],
            c_out,
            c_nodes,
            world.tally,
            self.coef,
        )
