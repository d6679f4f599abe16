"""Which actions a UAV may take: :func:`legal_actions`, the one place the refusal rule is decided.

An action is *legal* when the slot carries it out and *refused* when it is not (the UAV stays
where it is and the penalty P applies, :mod:`uavmulti.sim.slot`): a move whose target leaves the
area ``[0, n]²`` (half-cell units), a climb at the top level, a descent at the bottom one. The
rule depends on a UAV's own position and level only (not on the slot or the other UAVs; a
capacity limits what a UAV serves, never where it may fly).

Everything that needs the rule reads it from here: the slot's refusal flags
(:func:`legal_move_table` for the nine moves, :func:`refusal_table` with altitude levels), the
planners' successor tables (:func:`uavmulti.sim.slot.level_move_targets` through
:func:`level_legal`) and the env's action masks (:func:`mask_table`, PettingZoo's
``action_mask``: 1 = legal), so a mask and a refusal cannot disagree.
"""

from __future__ import annotations

import functools

import numpy as np

from ..lattice import MOVES, N_ACTIONS, MoveTable, move_table

__all__ = [
    "legal_actions",
    "legal_move_table",
    "level_legal",
    "mask_table",
    "refusal_table",
]


def level_legal(level: np.ndarray, n_levels: int) -> tuple[np.ndarray, np.ndarray]:
    """(climb legal, descend legal), bool arrays shaped like ``level`` (levels 0..A-1): a climb
    below the top level, a descent above the bottom one. With one level both are never legal."""
    lv = np.asarray(level, dtype=np.int64)
    return lv + 1 < n_levels, lv > 0


def legal_actions(pos: np.ndarray, level: np.ndarray, n: int, n_levels: int = 1) -> np.ndarray:
    """(K, A) bool: whether each of K UAVs at half-cell positions ``pos`` (K, 2) and altitude
    levels ``level`` (K,) may take each action (A = 9, or 11 with ``n_levels`` > 1: climb,
    descend) on a lattice whose largest half-cell coordinate is ``n``. Pure: arrays in, a
    fresh array out."""
    p = np.asarray(pos, dtype=np.int64).reshape(-1, 2)
    to = p[:, None, :] + MOVES[None, :, :]
    planar = ((to >= 0) & (to <= n)).all(axis=-1)
    if n_levels == 1:
        return planar
    climb, descend = level_legal(np.asarray(level).reshape(-1), n_levels)
    return np.concatenate([planar, climb[:, None], descend[:, None]], axis=1)


@functools.lru_cache(maxsize=16)
def mask_table(n: int, n_levels: int = 1) -> np.ndarray:
    """(A levels, (n+1)² grid nodes, actions) int8, read-only: :func:`legal_actions` of a UAV at
    every grid node (node-id order, :func:`uavmulti.lattice.node_id`) and level, 1 = legal."""
    r = np.arange(n + 1)
    hx, hy = np.meshgrid(r, r, indexing="ij")
    grid = np.stack([hx.ravel(), hy.ravel()], axis=1)
    rows = [
        legal_actions(grid, np.full(len(grid), lv), n, n_levels).astype(np.int8)
        for lv in range(n_levels)
    ]
    table = np.stack(rows)
    table.setflags(write=False)
    return table


@functools.lru_cache(maxsize=16)
def refusal_table(n: int, n_levels: int = 1) -> tuple[tuple[tuple[bool, ...], ...], ...]:
    """``refused[level][node][action]``: :func:`mask_table` negated, as Python bools (a slot
    reads a flag with three lookups)."""
    return tuple(
        tuple(tuple(not v for v in row) for row in level.tolist())
        for level in mask_table(n, n_levels)
    )


@functools.lru_cache(maxsize=16)
def legal_move_table(n: int) -> MoveTable:
    """The lattice's :func:`~uavmulti.lattice.move_table` with the refusal flags of
    :func:`legal_actions` (level 0): a refused move's target is the node itself (the UAV
    stays). What the slot and the planners move with."""
    base = move_table(n)
    refused = refusal_table(n, 1)[0]
    target = tuple(
        tuple(p if ref else q for q, ref in zip(row, refs, strict=True))
        for p, (row, refs) in enumerate(zip(base.target, refused, strict=True))
    )
    return MoveTable(n, base.node_halfcell, target, tuple(r[:N_ACTIONS] for r in refused))
