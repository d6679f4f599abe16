"""The hover lattice, grid-node ids and the move rule (pure geometry; imports nothing from the package).

Positions of UAVs are kept as integer *half-cell* coordinates ``h = 2·x / l``, so that a hover
point is exact (no float drift after many moves): corners have both coordinates even, cell
centres both odd, and the area is ``0 ≤ h ≤ n = 2√M``. Metres are ``h · l / 2``.

Grid nodes: every half-cell point ``(hx, hy)`` of ``[0, n]²`` (valid hover points and points of
invalid parity alike) has the id ``hx·(n+1) + hy`` (:func:`node_id`, the one place it is written);
coverage tables and move tables are indexed by it.

The move rule (:func:`apply_moves`, the one place it is written): an action moves a UAV by
:data:`MOVES`; an action that would leave the area is not carried out (the UAV stays where it is)
and is flagged, so the reward can add its penalty. :func:`move_table` tabulates the rule per node.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TypeVar

import numpy as np

__all__ = [
    "ACTION_NAMES",
    "MOVES",
    "MOVE_CODE",
    "N_ACTIONS",
    "Lattice",
    "MoveTable",
    "apply_moves",
    "move_table",
    "node_id",
]

#: Action index -> name, in the fixed action order (``docs/model.md``).
ACTION_NAMES: tuple[str, ...] = ("stay", "N", "NE", "E", "SE", "S", "SW", "W", "NW")
#: Action index -> displacement in half-cell units (N = (0, +l) = (0, +2) half cells).
MOVES: np.ndarray = np.array(
    [(0, 0), (0, 2), (1, 1), (2, 0), (1, -1), (0, -2), (-1, -1), (-2, 0), (-1, 1)], dtype=np.int64
)
MOVES.setflags(write=False)
_MOVES_T: tuple[tuple[int, int], ...] = tuple((int(a), int(b)) for a, b in MOVES)
N_ACTIONS = len(ACTION_NAMES)
#: Displacement -> action: entry ``(dx + 2) · 5 + (dy + 2)`` (|dx|, |dy| ≤ 2 half cells) holds
#: the action whose displacement it is, 0 (``stay``) for one that no action makes.
MOVE_CODE: np.ndarray = np.zeros(25, dtype=np.int64)
MOVE_CODE[(MOVES[:, 0] + 2) * 5 + MOVES[:, 1] + 2] = np.arange(len(MOVES))
MOVE_CODE.setflags(write=False)

_I = TypeVar("_I", int, np.ndarray)


def node_id(hx: _I, hy: _I, n: int) -> _I:
    """Grid-node id ``hx·(n+1) + hy`` of half-cell coordinates (ints, or int arrays elementwise)."""
    return hx * (n + 1) + hy


@dataclass(frozen=True)
class Lattice:
    """The 2√M(√M+1)+1 hover points of a square area of side ``side`` with ``cells`` cells a side."""

    side: float
    cells: int

    @property
    def cell(self) -> float:
        return self.side / self.cells

    @property
    def half(self) -> float:
        """Metres per half-cell unit."""
        return self.side / (2 * self.cells)

    @property
    def n(self) -> int:
        """Largest half-cell coordinate (2√M)."""
        return 2 * self.cells

    @property
    def n_points(self) -> int:
        return 2 * self.cells * (self.cells + 1) + 1

    def points(self) -> np.ndarray:
        """All hover points in half-cell units (P, 2): corners (i·l, j·l) first, then centres."""
        c = self.cells
        corners = np.array([(2 * i, 2 * j) for i in range(c + 1) for j in range(c + 1)])
        centres = np.array([(2 * i + 1, 2 * j + 1) for i in range(c) for j in range(c)])
        return np.concatenate([corners, centres]).astype(np.int64)

    def points_m(self) -> np.ndarray:
        """All hover points in metres (P, 2), the order of :meth:`points`."""
        return self.points() * self.half

    def to_metres(self, h: np.ndarray) -> np.ndarray:
        return np.asarray(h, dtype=np.float64) * self.half

    def to_half(self, xy_m: np.ndarray) -> np.ndarray:
        """Metres -> half-cell units; the points must be hover points."""
        h = np.rint(np.asarray(xy_m, dtype=np.float64) / self.half).astype(np.int64)
        return h

    @property
    def n_nodes(self) -> int:
        """Nodes of the (n+1)×(n+1) half-cell grid, valid hover points or not."""
        return (self.n + 1) * (self.n + 1)

    def node(self, hx: int, hy: int) -> int:
        """Id of a half-cell point in the (n+1)×(n+1) grid (:func:`node_id`)."""
        return node_id(hx, hy, self.n)

    def grid_h(self) -> np.ndarray:
        """Every grid node in half-cell units ((n+1)², 2), in node-id order (invalid parities too)."""
        r = np.arange(self.n + 1)
        hx, hy = np.meshgrid(r, r, indexing="ij")
        return np.stack([hx.ravel(), hy.ravel()], axis=1)

    def on_lattice(self, h: np.ndarray) -> np.ndarray:
        h = np.asarray(h)
        inside = ((h >= 0) & (h <= self.n)).all(axis=-1)
        return inside & ((h[..., 0] - h[..., 1]) % 2 == 0)


def apply_moves(
    pos: Sequence[tuple[int, int]], actions: Sequence[int], n: int
) -> tuple[list[tuple[int, int]], list[bool]]:
    """Move K UAVs (half-cell coordinates) by ``actions``.

    An action that would leave the area [0, n]² is not carried out: that UAV stays, and its flag in
    the returned ``out_of_area`` list is set (the reward adds P for it).
    """
    new: list[tuple[int, int]] = []
    out: list[bool] = []
    for (hx, hy), a in zip(pos, actions, strict=True):
        dx, dy = _MOVES_T[a]
        x, y = hx + dx, hy + dy
        if 0 <= x <= n and 0 <= y <= n:
            new.append((x, y))
            out.append(False)
        else:
            new.append((hx, hy))
            out.append(True)
    return new, out


@dataclass(frozen=True)
class MoveTable:
    """:func:`apply_moves` tabulated for every grid node of a lattice of size n (see :func:`move_table`).

    ``node_halfcell[p]``: the half-cell coordinates of node p; ``target[p][a]``: the node that action a
    leads to from p; ``refused[p][a]``: whether a would have left the area (then ``target[p][a]
    == p``). Tuples of Python ints: a step is two lookups per UAV.
    """

    n: int
    node_halfcell: tuple[tuple[int, int], ...]
    target: tuple[tuple[int, ...], ...]
    refused: tuple[tuple[bool, ...], ...]


@functools.lru_cache(maxsize=8)
def move_table(n: int) -> MoveTable:
    """The move rule for every node of the (n+1)² half-cell grid, built once per lattice size."""
    n1 = n + 1
    node_halfcell = tuple((x, y) for x in range(n1) for y in range(n1))
    target, refused = [], []
    for x, y in node_halfcell:
        new, out = apply_moves([(x, y)] * N_ACTIONS, range(N_ACTIONS), n)
        target.append(tuple(node_id(a, b, n) for a, b in new))
        refused.append(tuple(out))
    return MoveTable(n, node_halfcell, tuple(target), tuple(refused))
