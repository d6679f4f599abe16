"""The rule of one slot: :meth:`SlotRule.step` in five named phases, and the look-ahead
:meth:`SlotRule.action_rewards` that scores a UAV's actions with the same rule.

:class:`~uavmulti.sim.step.WorldRules` inherits :class:`SlotRule`; the phases read only the
fields declared here. A slot, for K valid actions:

1. **move** (:meth:`SlotRule._move`): every UAV moves on the lattice (the move rule of
   :mod:`uavmulti.lattice`, tabulated in the move table), or, with altitude levels, climbs or
   descends one level (actions :data:`CLIMB` 9 and :data:`DESCEND` 10). A climb or a descent
   keeps the ground node, so it is no new hover point (V_t is that of a stay) and two UAVs
   overlap when they share a ground node, at any levels. A move out of the area, a climb at the
   top level and a descent at the bottom one are refused (the rule of
   :mod:`uavmulti.sim.legality`, read from its tables): the UAV stays, the penalty P applies.
2. **cover** (:meth:`SlotRule._cover`): the users each UAV covers in slot t (they are where
   the episode's draw puts them in slot t), with its level's coverage ``world.coverages[level]``
   (one per line-of-sight draw too, with ``los: random``).
   Under ``coverage.model: sinr`` (:mod:`uavmulti.sim.sinr`) these interference-free sets are
   the prefilter of :meth:`SlotRule._interfere`: the users each UAV covers by SINR, at most one
   UAV per user (the look-ahead :meth:`SlotRule.action_rewards` keeps the interference-free sets).
3. **serve** (:meth:`SlotRule._serve`): with a capacity, each UAV serves at most C of the users
   it covers (:func:`uavmulti.sim.capacity.serve`, in UAV index order); the served sets are the
   coverage from here on.
4. **score** (:meth:`SlotRule._score`): the reward terms
   (:func:`uavmulti.sim.rewards.slot_rewards`).
5. **record** (:meth:`SlotRule._record`): the state records the slot.

With batteries (``uavs.energy``, :mod:`uavmulti.sim.energy`) a UAV whose battery was empty at
the start of the slot has landed: it stays (any other action is refused,
:func:`uavmulti.sim.legality.landed_refuses`) and covers nobody; after the record every flying
UAV's battery draws the slot's energy, and a UAV that hovered the slot at a charging point
(flying or landed) charges instead (:meth:`uavmulti.sim.energy.EnergyModel.draw`): a landed UAV
there flies again from the next slot.

Without altitude levels and without a capacity (every scenario of the paper) each phase takes
its first, shortest branch: the move table alone, one coverage, nothing to serve.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from ..lattice import ACTION_NAMES, N_ACTIONS, Lattice, MoveTable
from .capacity import serve
from .energy import EnergyModel
from .legality import landed_refuses, level_legal
from .rewards import (
    RewardCoefficients,
    SlotRewards,
    Tally,
    candidate_totals,
    overlap_flags,
    slot_rewards,
)
from .shading import BuildingShade
from .sinr import SinrModel, slot_sinr
from .state import WorldState

__all__ = ["CLIMB", "DESCEND", "SlotRule", "action_names", "level_move_targets"]

#: The altitude actions, after the nine moves (only with altitude levels).
CLIMB, DESCEND = N_ACTIONS, N_ACTIONS + 1


def level_move_targets(planar: np.ndarray, n_levels: int) -> np.ndarray:
    """(L·P, 11) int64: the state each action leads to from each state ``l·P + p``, given the
    lattice's moves ``planar`` (P, 9) between P points (numbered any way): the nine moves keep
    the level, then :data:`CLIMB` and :data:`DESCEND` keep the point and change the level; a
    climb at the top and a descent at the bottom are refused (the UAV stays), as in
    :meth:`SlotRule.move` (both by :func:`uavmulti.sim.legality.level_legal`). What the planners
    and the oracle search over."""
    planar = np.asarray(planar, dtype=np.int64)
    n_p = planar.shape[0]
    here = np.arange(n_p, dtype=np.int64)
    blocks = []
    for lv in range(n_levels):
        climb, descend = level_legal(np.int64(lv), n_levels)
        block = np.empty((n_p, N_ACTIONS + 2), dtype=np.int64)
        block[:, :N_ACTIONS] = planar + lv * n_p
        block[:, CLIMB] = here + (lv + 1 if climb else lv) * n_p
        block[:, DESCEND] = here + (lv - 1 if descend else lv) * n_p
        blocks.append(block)
    return np.concatenate(blocks)


def _record_landed(world: WorldState, landed: Sequence[bool], t: int) -> None:
    """The landed UAVs of slot ``t`` into ``world.first_landed`` and ``world.landed_slots``."""
    first, count = world.first_landed, world.landed_slots
    if first is None or count is None:
        return
    for i, down in enumerate(landed):
        if down:
            count[i] += 1
            if first[i] is None:
                first[i] = t


def action_names(n_actions: int) -> tuple[str, ...]:
    """Action index -> name: the nine moves, then ``climb`` and ``descend`` with 11 actions."""
    return ACTION_NAMES + ("climb", "descend") if n_actions > N_ACTIONS else ACTION_NAMES


class SlotRule:
    """:meth:`step` and :meth:`action_rewards` on the fields below (set by ``WorldRules``)."""

    lattice: Lattice
    moves: MoveTable
    coef: RewardCoefficients
    n_actions: int  # 9, or 11 with altitude levels
    n_levels: int
    capacity: int | None  # users one UAV serves in a slot at most (None: no limit)
    #: ``refusals[level][node][action]`` (:func:`uavmulti.sim.legality.refusal_table`)
    refusals: tuple[tuple[tuple[bool, ...], ...], ...]
    energy: EnergyModel | None  # the batteries (None: none)
    sinr: SinrModel | None  # ``coverage.model: sinr`` (None: coverage without interference)
    shade: BuildingShade | None  # ``area.buildings`` (None: no buildings)

    # ------------------------------------------------------------------ one slot
    def step(self, world: WorldState, actions: Sequence[int]) -> SlotRewards:
        """Play one slot: K valid actions (ints in action order) -> the slot's reward terms.

        ``world`` is advanced in place (the phases of the module docstring).
        """
        if world.t >= world.slots:
            raise RuntimeError("the episode is over: reset first")
        t = world.t + 1
        nodes, levels, out, new_point = self._move(world, actions)
        energy = world.energy if self.energy is not None else None
        # the landed UAVs (None: every UAV flies, or no batteries)
        landed = world.landed() if energy is not None and min(energy) <= 0.0 else None
        if landed is not None:
            self._ground(world, actions, landed, nodes, levels, out, new_point)
        cov = self._cover(world, nodes, levels, t)
        if landed is not None:
            cov = [0 if down else c for c, down in zip(cov, landed, strict=True)]
        if self.sinr is not None:
            cov = self._interfere(world, cov, nodes, levels, t, landed)
        if self.capacity is not None:
            cov = self._serve(world, cov, nodes, t)
        r = self._score(world.tally, cov, new_point, out, nodes)
        self._record(world, r, nodes, levels, cov, new_point)
        if self.energy is not None and energy is not None:
            if landed is not None:
                _record_landed(world, landed, t)
            world.energy = self.energy.draw(energy, actions, out, nodes, world.energy_charged)
        return r

    def _ground(
        self,
        world: WorldState,
        actions: Sequence[int],
        landed: Sequence[bool],
        nodes: list[int],
        levels: list[int],
        out: list[bool],
        new_point: list[bool],
    ) -> None:
        """Phase 1 for the landed UAVs, in place: each stays at its node and level, and any
        action but stay is refused."""
        for i, down in enumerate(landed):
            if down:
                p = world.nodes[i]
                nodes[i], out[i], new_point[i] = (
                    p,
                    landed_refuses(actions[i]),
                    p not in world.visited,
                )
                if self.n_levels > 1:
                    levels[i] = world.level[i]

    def _move_one(
        self, world: WorldState, j: int, action: int, landed: Sequence[bool] | None
    ) -> tuple[int, int, bool]:
        """:meth:`move` for UAV j in ``world``, a landed one staying (:meth:`_ground`)."""
        if landed is not None and landed[j]:
            return world.nodes[j], world.level[j], landed_refuses(action)
        return self.move(world.nodes[j], world.level[j], action)

    def move(self, node: int, level: int, action: int) -> tuple[int, int, bool]:
        """(ground node, level, refused) after ``action`` from ``node`` at ``level``: a move of
        the lattice, or a climb / descent; a refused action (:attr:`refusals`) keeps both."""
        if not 0 <= action < self.n_actions:
            raise ValueError(f"action {action}: expected 0..{self.n_actions - 1}")
        if self.refusals[level][node][action]:
            return node, level, True
        if action < N_ACTIONS:
            return self.moves.target[node][action], level, False
        return node, level + 1 if action == CLIMB else level - 1, False

    def _move(
        self, world: WorldState, actions: Sequence[int]
    ) -> tuple[list[int], list[int], list[bool], list[bool]]:
        """Phase 1: each UAV's ground node, level, refusal flag and whether its hover point is
        new (hovered by no UAV in an earlier slot). With one level the levels are
        ``world.level`` itself (the state never edits that list)."""
        visited = world.visited
        if self.n_levels == 1:  # the nine moves: the move table alone
            mv = self.moves
            target, refused = mv.target, mv.refused
            if len(actions) == 1:  # one UAV: the same lists, built without a loop
                p, a = world.nodes[0], actions[0]
                q = target[p][a]
                return [q], world.level, [refused[p][a]], [q not in visited]
            nodes, out, new_point = [], [], []
            for p, a in zip(world.nodes, actions, strict=True):
                q = target[p][a]
                nodes.append(q)
                out.append(refused[p][a])
                new_point.append(q not in visited)
            return nodes, world.level, out, new_point
        nodes, levels, out, new_point = [], [], [], []
        for p, lv, a in zip(world.nodes, world.level, actions, strict=True):
            q, lv2, ref = self.move(p, lv, a)
            nodes.append(q)
            levels.append(lv2)
            out.append(ref)
            new_point.append(q not in visited)
        return nodes, levels, out, new_point

    def _cover(
        self, world: WorldState, nodes: Sequence[int], levels: Sequence[int], t: int
    ) -> list[int]:
        """Phase 2: the users each UAV (ground node, level) covers in slot t (a fresh list; one
        coverage query per level)."""
        if self.n_levels == 1:
            cover = world.coverage
            table = cover.table
            if table is None:
                return cover.nodes(nodes, t)
            return [table[nodes[0]]] if len(nodes) == 1 else [table[q] for q in nodes]
        covs = world.coverages
        by_level: dict[int, list[int]] = {}
        for i, lv in enumerate(levels):
            by_level.setdefault(lv, []).append(i)
        if len(by_level) == 1:
            return covs[levels[0]].nodes(nodes, t)
        out = [0] * len(nodes)
        for lv, idx in by_level.items():
            for i, bits in zip(idx, covs[lv].nodes([nodes[i] for i in idx], t), strict=True):
                out[i] = bits
        return out

    def _interfere(
        self,
        world: WorldState,
        cov: list[int],
        nodes: Sequence[int],
        levels: list[int],
        t: int,
        landed: Sequence[bool] | None,
    ) -> list[int]:
        """Phase 2 under SINR: the users each UAV covers by SINR in slot t, from the
        interference-free sets ``cov`` (:func:`uavmulti.sim.sinr.slot_sinr`; a landed UAV
        neither serves nor interferes); the slot's rates go to ``world.sinr_log``."""
        assert self.sinr is not None
        node_halfcell, half = self.moves.node_halfcell, self.lattice.half
        # the half-cell coordinates times the half cell: the floats of a float64 array times it
        xy = [(node_halfcell[q][0] * half, node_halfcell[q][1] * half) for q in nodes]
        uav_xy = np.array(xy, dtype=np.float64)
        active = [True] * len(nodes) if landed is None else [not d for d in landed]
        los_u = None if world.los_u is None else world.los_u[min(t, world.slots)]
        los_of = None if self.shade is None else self.shade.los
        users = world.users_at(t)
        out = slot_sinr(self.sinr, cov, uav_xy, levels, active, users, los_u, los_of)
        if world.sinr_log is not None:
            world.sinr_log.add(out)
        return out.cov

    def _serve(self, world: WorldState, cov: list[int], nodes: Sequence[int], t: int) -> list[int]:
        """Phase 3: the capacity rule (:func:`~uavmulti.sim.capacity.serve`) on the coverage
        sets ``cov`` of UAVs at ``nodes`` (index order) in slot t; ``cov`` itself without a
        capacity (:meth:`step` skips the call then). Where every UAV's candidates fit, each serves them all (serve's own first
        case), without building the position arrays."""
        cap = self.capacity
        if cap is None:
            return cov
        taken, out = 0, []
        for c in cov:
            c &= ~taken
            if c.bit_count() > cap:
                node_halfcell = self.moves.node_halfcell
                uav_halfcell = np.array([node_halfcell[q] for q in nodes], dtype=np.float64)
                uav_xy = uav_halfcell.reshape(-1, 2) * self.lattice.half
                return serve(cov, world.tally.covered, cap, world.users_at(t), uav_xy)
            taken |= c
            out.append(c)
        return out

    def _score(
        self,
        tally: Tally,
        cov: Sequence[int],
        new_point: Sequence[bool],
        out: Sequence[bool],
        nodes: Sequence[int],
    ) -> SlotRewards:
        """Phase 4: the slot's reward terms (:func:`~uavmulti.sim.rewards.slot_rewards`)."""
        coef = self.coef
        overlap = overlap_flags(nodes) if len(nodes) > 1 and coef.overlap_penalty else None
        return slot_rewards(cov, new_point, out, overlap, tally, coef)

    def _record(
        self,
        world: WorldState,
        r: SlotRewards,
        nodes: list[int],
        levels: list[int],
        cov: list[int],
        new_point: list[bool],
    ) -> None:
        """Phase 5: the state records the slot (the one place that writes a finished slot)."""
        world.tally = tally = r.tally  # type: ignore[assignment]
        world.visited.update(nodes)
        world.newly.append(r.newly)
        world.curve.append(tally.covered.bit_count())  # type: ignore[union-attr]
        node_halfcell = self.moves.node_halfcell
        if len(nodes) == 1:  # one UAV: the same lists, built without a loop
            pos, world.last_revisit = [node_halfcell[nodes[0]]], [not new_point[0]]
        else:
            pos = list(map(node_halfcell.__getitem__, nodes))
            world.last_revisit = [not v for v in new_point]
        world.t, world.pos, world.nodes, world.last_cov = world.t + 1, pos, nodes, cov
        world.trajectory.append(pos)
        world.level = levels
        world.levels_trajectory.append(levels)  # a new list, or the unchanged one with one level

    # ------------------------------------------------------------------ look-ahead
    def action_rewards(
        self, world: WorldState, k: int, committed: Mapping[int, int] | None = None
    ) -> list[float]:
        """The reward UAV ``k`` would get for each of its ``n_actions`` actions in the coming slot.

        Computed by :func:`uavmulti.sim.rewards.candidate_totals`, which is :meth:`step`'s
        :func:`uavmulti.sim.rewards.slot_rewards` term by term (the same floats), on the state at
        the start of the slot with the users where they will be in that slot (the move, cover and
        serve phases of :meth:`step`). ``committed`` maps other UAV indices to the actions they
        will take (``greedy-seq``); UAVs not in it are left out (``greedy``: each UAV scores its
        actions alone).
        """
        t = world.t + 1
        visited, tally, coef = world.visited, world.tally, self.coef
        landed = world.landed() if self.energy is not None else None
        if landed is not None and landed[k]:  # every action stays and covers nobody
            node, n_act = world.nodes[k], self.n_actions
            c_nodes, c_cov = [node] * n_act, [0] * n_act
            c_out: Sequence[bool] = [landed_refuses(a) for a in range(n_act)]
        else:
            c_nodes, c_out, c_cov = self._candidates(world, k, t)
        c_new = [q not in visited for q in c_nodes]
        others = sorted(j for j in committed if j != k) if committed else []
        if not others and self.capacity is None:  # greedy, or the first UAV of greedy-seq
            return candidate_totals((), (), (), (), c_cov, c_new, c_out, c_nodes, tally, coef)
        assert committed is not None or not others
        o = [self._move_one(world, j, committed[j], landed) for j in others]  # type: ignore[index]
        o_nodes = [q for q, _, _ in o]
        o_cov = self._cover(world, o_nodes, [lv for _, lv, _ in o], t)
        if landed is not None:
            o_cov = [0 if landed[j] else c for j, c in zip(others, o_cov, strict=True)]
        o_new = [q not in visited for q in o_nodes]
        o_out = [ref for _, _, ref in o]
        if self.capacity is None:
            return candidate_totals(
                o_cov, o_new, o_out, o_nodes, c_cov, c_new, c_out, c_nodes, tally, coef
            )
        if all(j < k for j in others):  # k serves last: the others' served sets are fixed
            o_served = self._serve(world, o_cov, o_nodes, t)
            taken = 0
            for c in o_served:
                taken |= c
            c_served = [
                self._serve(world, [c & ~taken], [q], t)[0]
                for c, q in zip(c_cov, c_nodes, strict=True)
            ]
            return candidate_totals(
                o_served, o_new, o_out, o_nodes, c_served, c_new, c_out, c_nodes, tally, coef
            )
        # a committed UAV serves after k: k's choice changes what it serves; a slot per action
        at = sum(j < k for j in others)
        totals = []
        for c, q, npt, ref in zip(c_cov, c_nodes, c_new, c_out, strict=True):
            nodes = [*o_nodes[:at], q, *o_nodes[at:]]
            srv = self._serve(world, [*o_cov[:at], c, *o_cov[at:]], nodes, t)
            new_point = [*o_new[:at], npt, *o_new[at:]]
            out = [*o_out[:at], ref, *o_out[at:]]
            totals.append(self._score(tally, srv, new_point, out, nodes).total[at])
        return totals

    def _candidates(
        self, world: WorldState, k: int, t: int
    ) -> tuple[Sequence[int], Sequence[bool], list[int]]:
        """UAV k's ``n_actions`` candidates in slot t: ground nodes, refusal flags, coverage
        (:meth:`move` for every action; the nine moves in one coverage query)."""
        mv = self.moves
        node = world.nodes[k]
        nodes, out = mv.target[node], mv.refused[node]
        if self.n_levels == 1:
            cover = world.coverage
            table = cover.table
            cov = [table[q] for q in nodes] if table is not None else cover.nodes(nodes, t)
            return nodes, out, cov
        covs, lv = world.coverages, world.level[k]
        cov = covs[lv].nodes(nodes, t)
        nodes, refused = list(nodes), self.refusals[lv][node]
        out = list(refused[:N_ACTIONS])
        for a, to in ((CLIMB, lv + 1), (DESCEND, lv - 1)):
            nodes.append(node)
            out.append(refused[a])
            # a refused one stays and covers what a stay covers
            cov.append(cov[0] if refused[a] else covs[to].nodes((node,), t)[0])
        return nodes, out, cov
