"""Which actions a UAV may take: :func:`legal_actions`, the one place the refusal rule is decided.

An action is *legal* when the slot carries it out and *refused* when it is not (the UAV stays
where it is and the penalty P applies, :mod:`uavmulti.sim.slot`): a move whose target leaves the
area ``[0, n]²`` (half-cell units), a move onto a *forbidden* grid node (inside a no-fly zone,
``area.no_fly``: :attr:`uavmulti.scenario.Scenario.no_fly_nodes`), a climb at the top level, a
descent at the bottom one. The rule depends on a UAV's own position and level and on the
scenario's forbidden nodes only (not on the slot or the other UAVs; a capacity limits what a
UAV serves, never where it may fly). A stay is always legal, even on a forbidden node (where
no episode puts a UAV: its start is checked outside every zone, and moves into one are
refused), so a mask always has a legal action.

The forbidden nodes come in two forms: a ``((n+1)²,)`` bool array by node id for
:func:`legal_actions`, and, for the tables built once per scenario and cached, their sorted node
ids ``blocked`` (a hashable tuple, ``()`` without zones; :func:`forbidden_array` turns it into
the array). Without zones every table is the one it always was.

With a battery (``uavs.energy``, :mod:`uavmulti.sim.energy`) a UAV whose battery is empty has
landed: only stay is legal for it (:func:`landed_refuses`, :func:`ground_masks`).

Everything that needs the rule reads it from here: the slot's refusal flags
(:func:`legal_move_table` for the nine moves, :func:`refusal_table` with altitude levels), the
planners' successor tables (:func:`uavmulti.sim.slot.level_move_targets` through
:func:`level_legal`) and the env's action masks (:func:`mask_table`, PettingZoo's
``action_mask``: 1 = legal), so a mask and a refusal cannot disagree.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence

import numpy as np

from ..lattice import MOVES, N_ACTIONS, MoveTable, move_table, node_id

__all__ = [
    "forbidden_array",
    "ground_masks",
    "landed_refuses",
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


def forbidden_array(n: int, blocked: tuple[int, ...] = ()) -> np.ndarray | None:
    """The ``((n+1)²,)`` bool array of the forbidden node ids ``blocked``; None without any."""
    if not blocked:
        return None
    out = np.zeros((n + 1) * (n + 1), dtype=bool)
    out[np.asarray(blocked, dtype=np.int64)] = True
    return out


def legal_actions(
    pos: np.ndarray,
    level: np.ndarray,
    n: int,
    n_levels: int = 1,
    forbidden: np.ndarray | None = None,
) -> np.ndarray:
    """(K, A) bool: whether each of K UAVs at half-cell positions ``pos`` (K, 2) and altitude
    levels ``level`` (K,) may take each action (A = 9, or 11 with ``n_levels`` > 1: climb,
    descend) on a lattice whose largest half-cell coordinate is ``n``; ``forbidden``
    (``(n+1)²`` bools by node id, or None) marks the nodes no move may enter. Pure: arrays in,
    a fresh array out."""
    p = np.asarray(pos, dtype=np.int64).reshape(-1, 2)
    to = p[:, None, :] + MOVES[None, :, :]
    planar = ((to >= 0) & (to <= n)).all(axis=-1)
    if forbidden is not None:
        t = np.clip(to, 0, n)
        enters = forbidden[node_id(t[..., 0], t[..., 1], n)]
        enters[:, 0] = False  # a stay is no move: always legal
        planar &= ~enters
    if n_levels == 1:
        return planar
    climb, descend = level_legal(np.asarray(level).reshape(-1), n_levels)
    return np.concatenate([planar, climb[:, None], descend[:, None]], axis=1)


def landed_refuses(action: int) -> bool:
    """Whether a landed UAV's ``action`` is refused: every action but stay (0)."""
    return action != 0


def ground_masks(masks: np.ndarray, landed: Sequence[bool]) -> np.ndarray:
    """``masks`` (K, A) with each landed UAV's row set to stay alone (:func:`landed_refuses`),
    in place; returned."""
    for i, down in enumerate(landed):
        if down:
            masks[i] = [not landed_refuses(a) for a in range(masks.shape[1])]
    return masks


@functools.lru_cache(maxsize=16)
def mask_table(n: int, n_levels: int = 1, blocked: tuple[int, ...] = ()) -> np.ndarray:
    """(A levels, (n+1)² grid nodes, actions) int8, read-only: :func:`legal_actions` of a UAV at
    every grid node (node-id order, :func:`uavmulti.lattice.node_id`) and level, 1 = legal,
    with the forbidden node ids ``blocked``."""
    r = np.arange(n + 1)
    hx, hy = np.meshgrid(r, r, indexing="ij")
    grid = np.stack([hx.ravel(), hy.ravel()], axis=1)
    forbidden = forbidden_array(n, blocked)
    rows = [
        legal_actions(grid, np.full(len(grid), lv), n, n_levels, forbidden).astype(np.int8)
        for lv in range(n_levels)
    ]
    table = np.stack(rows)
    table.setflags(write=False)
    return table


@functools.lru_cache(maxsize=16)
def refusal_table(
    n: int, n_levels: int = 1, blocked: tuple[int, ...] = ()
) -> tuple[tuple[tuple[bool, ...], ...], ...]:
    """``refused[level][node][action]``: :func:`mask_table` negated, as Python bools (a slot
    reads a flag with three lookups)."""
    return tuple(
        tuple(tuple(not v for v in row) for row in level.tolist())
        for level in mask_table(n, n_levels, blocked)
    )


@functools.lru_cache(maxsize=16)
def legal_move_table(n: int, blocked: tuple[int, ...] = ()) -> MoveTable:
    """The lattice's :func:`~uavmulti.lattice.move_table` with the refusal flags of
    :func:`legal_actions` (level 0, forbidden node ids ``blocked``): a refused move's target is
    the node itself (the UAV stays). What the slot and the planners move with."""
    base = move_table(n)
    refused = refusal_table(n, 1, blocked)[0]
    target = tuple(
        tuple(p if ref else q for q, ref in zip(row, refs, strict=True))
        for p, (row, refs) in enumerate(zip(base.target, refused, strict=True))
    )
    return MoveTable(n, base.node_halfcell, target, tuple(r[:N_ACTIONS] for r in refused))
