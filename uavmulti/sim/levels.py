"""A slot with altitude levels and/or a capacity: the path of :meth:`WorldRules.step` and
:meth:`WorldRules.action_rewards` beyond the paper's nine actions.

With altitude levels a UAV's state is its ground node and its level. Actions 0..8 move it on
the lattice at the same level (:mod:`uavmulti.lattice`'s move rule); :data:`CLIMB` (9) and
:data:`DESCEND` (10) change the level by one and keep the ground node, so they are no new
hover point (V_t is that of a stay) and overlap is the same ground node. A climb at the top
level or a descent at the bottom one is refused like a move out of the area: the UAV stays
and gets the penalty P. A UAV covers the users of its level's coverage
(``world.coverages[level]``). With a capacity the covered sets go through
:func:`uavmulti.sim.capacity.serve` before the reward (in UAV index order), and the served
sets are the coverage from there on.

The functions take the rules (:class:`~uavmulti.sim.step.WorldRules`) and the state
(:class:`~uavmulti.sim.state.WorldState`); the rules' methods call them.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Protocol

import numpy as np

from ..lattice import ACTION_NAMES, N_ACTIONS, Lattice, MoveTable
from .capacity import serve
from .rewards import RewardCoefficients, SlotRewards, candidate_totals, overlap_flags, slot_rewards
from .state import WorldState


class WorldRules(Protocol):
    """What these functions read of :class:`uavmulti.sim.step.WorldRules`."""

    lattice: Lattice
    moves: MoveTable
    coef: RewardCoefficients
    n_uavs: int
    n_actions: int
    n_levels: int
    capacity: int | None


__all__ = [
    "CLIMB",
    "DESCEND",
    "action_names",
    "action_rewards_levels",
    "cover",
    "move",
    "served",
    "step_levels",
]

#: The altitude actions, after the nine moves (only with altitude levels).
CLIMB, DESCEND = N_ACTIONS, N_ACTIONS + 1


def action_names(n_actions: int) -> tuple[str, ...]:
    """Action index -> name: the nine moves, then ``climb`` and ``descend`` with 11 actions."""
    return ACTION_NAMES + ("climb", "descend") if n_actions > N_ACTIONS else ACTION_NAMES


def move(rules: WorldRules, node: int, level: int, action: int) -> tuple[int, int, bool]:
    """(ground node, level, refused) after ``action`` from ``node`` at ``level``: a move of the
    lattice, or a climb / descent (refused beyond the top or the bottom level)."""
    if action < N_ACTIONS:
        mv = rules.moves
        return mv.target[node][action], level, mv.refused[node][action]
    if action >= rules.n_actions:
        raise ValueError(f"action {action}: expected 0..{rules.n_actions - 1}")
    to = level + 1 if action == CLIMB else level - 1
    if 0 <= to < rules.n_levels:
        return node, to, False
    return node, level, True


def cover(world: WorldState, nodes: Sequence[int], levels: Sequence[int], t: int) -> list[int]:
    """The users each UAV (ground node, level) covers in slot t (one query per level)."""
    covs = world.coverages
    if len(covs) == 1:
        return covs[0].nodes(nodes, t)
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


def _uav_xy(rules: WorldRules, nodes: Sequence[int]) -> np.ndarray:
    """(K, 2) hover points of grid nodes, metres."""
    node_h = rules.moves.node_h
    h = np.array([node_h[q] for q in nodes], dtype=np.float64).reshape(-1, 2)
    return h * rules.lattice.half


def served(
    rules: WorldRules, world: WorldState, cov: Sequence[int], nodes: Sequence[int], t: int
) -> list[int]:
    """The capacity rule (:func:`~uavmulti.sim.capacity.serve`) on the coverage sets ``cov`` of
    UAVs at ``nodes`` (index order) in slot t. Where every UAV's candidates fit, each serves them
    all (serve's own first case), without building the position arrays."""
    cap = rules.capacity
    assert cap is not None
    taken, out = 0, []
    for c in cov:
        c &= ~taken
        if c.bit_count() > cap:
            xy = world.users_at(t)
            return serve(cov, world.tally.covered, cap, xy, _uav_xy(rules, nodes))
        taken |= c
        out.append(c)
    return out


def step_levels(rules: WorldRules, world: WorldState, actions: Sequence[int]) -> SlotRewards:
    """:meth:`WorldRules.step` with altitude levels and/or a capacity."""
    node_h, visited = rules.moves.node_h, world.visited
    nodes, levels, out = [], [], []
    for p, lv, a in zip(world.nodes, world.level, actions, strict=True):
        q, lv2, ref = move(rules, p, lv, a)
        nodes.append(q)
        levels.append(lv2)
        out.append(ref)
    new_point = [q not in visited for q in nodes]
    pos = [node_h[q] for q in nodes]
    t = world.t + 1
    cov = cover(world, nodes, levels, t)
    if rules.capacity is not None:
        cov = served(rules, world, cov, nodes, t)
    coef = rules.coef
    overlap = overlap_flags(nodes) if rules.n_uavs > 1 and coef.overlap_penalty else None
    r = slot_rewards(cov, new_point, out, overlap, world.tally, coef)
    world.tally = tally = r.tally  # type: ignore[assignment]
    visited.update(nodes)
    world.newly.append(r.newly)
    world.curve.append(tally.covered.bit_count())  # type: ignore[union-attr]
    world.t, world.pos, world.nodes, world.last_cov = t, pos, nodes, list(cov)
    world.last_revisit = [not v for v in new_point]
    world.trajectory.append(pos)
    world.level = levels
    world.levels_trajectory.append(levels)
    return r


def _candidates(
    rules: WorldRules, world: WorldState, k: int, t: int
) -> tuple[list[int], list[bool], list[int]]:
    """UAV k's ``n_actions`` candidates in slot t: ground nodes, refusal flags, coverage
    (:func:`move` for every action, the nine moves in one coverage query)."""
    mv, covs = rules.moves, world.coverages
    node, lv = world.nodes[k], world.level[k]
    nodes = list(mv.target[node])
    out = list(mv.refused[node])
    cov = covs[lv].nodes(nodes, t)
    if rules.n_actions > N_ACTIONS:
        for to in (lv + 1, lv - 1):  # CLIMB, DESCEND
            nodes.append(node)
            if 0 <= to < rules.n_levels:
                out.append(False)
                cov.append(covs[to].nodes((node,), t)[0])
            else:  # refused: stays, covers what a stay covers
                out.append(True)
                cov.append(cov[0])
    return nodes, out, cov


def action_rewards_levels(
    rules: WorldRules, world: WorldState, k: int, committed: Mapping[int, int] | None
) -> list[float]:
    """:meth:`WorldRules.action_rewards` with altitude levels and/or a capacity: for each action,
    :func:`~uavmulti.sim.rewards.slot_rewards`'s total of UAV k in the slot :func:`step_levels`
    would play with the committed UAVs beside it (the same floats)."""
    t = world.t + 1
    visited, tally, coef = world.visited, world.tally, rules.coef
    c_nodes, c_out, c_cov = _candidates(rules, world, k, t)
    c_new = [q not in visited for q in c_nodes]
    others = sorted(j for j in committed if j != k) if committed else []
    o = [move(rules, world.nodes[j], world.level[j], committed[j]) for j in others]  # type: ignore[index]
    o_nodes = [q for q, _, _ in o]
    o_cov = cover(world, o_nodes, [lv for _, lv, _ in o], t)
    o_new = [q not in visited for q in o_nodes]
    o_out = [ref for _, _, ref in o]
    if rules.capacity is None:
        return candidate_totals(
            o_cov, o_new, o_out, o_nodes, c_cov, c_new, c_out, c_nodes, tally, coef
        )
    if all(j < k for j in others):  # k serves last: the others' served sets are fixed
        o_served = served(rules, world, o_cov, o_nodes, t)
        taken = 0
        for c in o_served:
            taken |= c
        c_served = [
            served(rules, world, [c & ~taken], [q], t)[0]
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
        srv = served(rules, world, [*o_cov[:at], c, *o_cov[at:]], nodes, t)
        new_point = [*o_new[:at], npt, *o_new[at:]]
        out = [*o_out[:at], ref, *o_out[at:]]
        ov = overlap_flags(nodes) if coef.overlap_penalty else None
        totals.append(slot_rewards(srv, new_point, out, ov, tally, coef).total[at])
    return totals
