"""Coverage tables: the coverage bitset of every grid node for one set of users.

:func:`coverage_table` computes, for users at given positions and a radius (one, or one per
user), :func:`uavmulti.sim.coverage.coverage`'s float comparison (squared horizontal distance
from the node's hover point against radius²) for the nodes near each user only, and
:func:`coverage_tables` does it for several radii (one set of users seen from several
altitudes) from one set of candidate pairs. Both give exactly the bitsets of the definition;
:mod:`uavmulti.sim.coverage` re-exports them.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence

import numpy as np

from ..lattice import Lattice, node_id
from .bitsets import bits_of

__all__ = [
    "coverage_table",
    "coverage_tables",
    "fill_table",
    "grid_floats",
    "near_pairs",
    "row_bits",
]


@functools.lru_cache(maxsize=16)
def _box_offsets(m: int) -> np.ndarray:
    off = np.arange(-m, m + 2)
    ox, oy = np.meshgrid(off, off, indexing="ij")
    return np.stack([ox.ravel(), oy.ravel()], axis=1)


#: Above this many (user, node) hits a table is filled by rows of a bool matrix packed into ints
#: (:func:`~uavmulti.sim.bitsets.bits_of`) rather than one Python ``|=`` per hit: the same bits.
_DENSE_HITS = 512
#: Most bool cells of one such matrix (rows are filled a block of nodes at a time).
_DENSE_CELLS = 1 << 22


def fill_table(table: list[int], users: np.ndarray, nodes: np.ndarray, n_users: int) -> None:
    """``table[nodes[i]] |= 1 << users[i]`` for every hit i."""
    n_nodes = len(table)
    if users.size <= _DENSE_HITS or n_nodes * n_users > _DENSE_CELLS:
        for u, node in zip(users.tolist(), nodes.tolist(), strict=True):
            table[node] |= 1 << u
        return
    # one row per node that has a hit (users sit in a few places: most nodes have none)
    present = np.bincount(nodes, minlength=n_nodes) > 0
    rows = np.flatnonzero(present)
    mask = np.zeros((rows.size, n_users), dtype=bool)
    mask[(np.cumsum(present) - 1)[nodes], users] = True
    for node, bits in zip(rows.tolist(), bits_of(mask), strict=True):
        table[node] |= bits


def row_bits(mask: np.ndarray) -> list[int]:
    """``bits_of`` of a (rows, N) bool mask, the rows' bytes sliced from one buffer (faster)."""
    packed = np.packbits(mask, axis=1, bitorder="little")
    raw, w = packed.tobytes(), packed.shape[1]
    return (
        [int.from_bytes(raw[i : i + w], "little") for i in range(0, len(raw), w)]
        if w
        else [0] * len(mask)
    )


@functools.lru_cache(maxsize=16)
def grid_xy(lattice: Lattice) -> tuple[np.ndarray, np.ndarray]:
    """The grid nodes' x and y in metres, ((n+1)², 1) each, node order (do not edit them)."""
    h = lattice.grid_h() * lattice.half
    return np.ascontiguousarray(h[:, 0:1]), np.ascontiguousarray(h[:, 1:2])


@functools.lru_cache(maxsize=16)
def grid_floats(lattice: Lattice) -> tuple[list[float], list[float]]:
    """The grid nodes' x and y in metres as Python floats (the values of :func:`grid_xy`)."""
    gx, gy = grid_xy(lattice)
    return gx[:, 0].tolist(), gy[:, 0].tolist()


def _grid_table(lattice: Lattice, user_xy: np.ndarray, radius: float | np.ndarray) -> list[int]:
    """:func:`coverage_table` by testing every (node, user) pair: ``bits_of(coverage(...))``
    with x and y as separate arrays (faster when the radius spans much of the grid)."""
    gx, gy = grid_xy(lattice)
    dx = gx - user_xy[:, 0]  # (nodes, N): coverage()'s (uav − user), squared and summed
    dy = gy - user_xy[:, 1]
    dx *= dx
    dy *= dy
    dx += dy
    return bits_of(dx <= radius * radius)


def coverage_table(lattice: Lattice, user_xy: np.ndarray, radius: float | np.ndarray) -> list[int]:
    """Coverage bitset of every grid node ((n+1)² ints, node order) for users ``user_xy`` (N, 2).

    ``radius``: one radius, or one per user ((N,) array; NaN: covered nowhere). Equal to
    ``bits_of(coverage(grid_xy, user_xy, radius))`` (:func:`uavmulti.sim.coverage.coverage`) (the same float comparison), but it only
    tests, for each user, the nodes of its bounding box of half-side ``radius`` (the largest
    radius for an array): O(N·(R/l)²) instead of O(N·M).
    """
    half, n = lattice.half, lattice.n
    per_user = isinstance(radius, np.ndarray)
    if per_user:
        if user_xy.shape[0] == 0:
            return [0] * lattice.n_nodes
        r2 = (radius * radius)[:, None]  # coverage()'s radius * radius, per user
        r_max = float(np.fmax.reduce(radius))  # NaN (covered nowhere) left out
        if not r_max >= 0.0:
            return [0] * lattice.n_nodes
        m = int(np.ceil(r_max / half))
    else:
        m = int(np.ceil(radius / half))
    if 4 * (2 * m + 2) ** 2 >= lattice.n_nodes:  # the boxes span much of the grid
        return _grid_table(lattice, user_xy, radius)
    cx, cy, d2 = _box_pairs(lattice, user_xy, m)
    close = d2 <= r2 if per_user else d2 <= radius * radius
    hit = close & (cx >= 0) & (cx <= n) & (cy >= 0) & (cy <= n)
    users = np.nonzero(hit)[0]
    table = [0] * lattice.n_nodes
    fill_table(table, users, node_id(cx[hit], cy[hit], n), int(user_xy.shape[0]))
    return table


def _box_pairs(
    lattice: Lattice, user_xy: np.ndarray, m: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """For each user (rows) the nodes of its box of half-side m (columns, outside the grid
    too): their x and y (half-cell coordinates) and squared distances to the user, (N, C) each."""
    half = lattice.half
    base = np.floor(user_xy / half).astype(np.int64)  # (N, 2) lower-left node of the user's cell
    off = _box_offsets(m)  # (C, 2)
    # x and y as separate (N, C) arrays: numpy is several times slower on a trailing axis of 2
    cx = base[:, 0:1] + off[:, 0]
    cy = base[:, 1:2] + off[:, 1]
    dx = cx * half - user_xy[:, 0:1]
    dy = cy * half - user_xy[:, 1:2]
    dx *= dx
    dy *= dy
    dx += dy  # the same float operations as coverage(): (node − user)², summed
    return cx, cy, dx


def near_pairs(
    lattice: Lattice, user_xy: np.ndarray, radius: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(users, nodes, d2)``: every (user, grid node) pair with squared distance ``d2 ≤
    radius²`` (:func:`uavmulti.sim.coverage.coverage`'s float operations), sorted by user."""
    half, n = lattice.half, lattice.n
    m = int(np.ceil(radius / half))
    if 4 * (2 * m + 2) ** 2 >= lattice.n_nodes:  # the boxes span much of the grid: every node
        gx, gy = grid_xy(lattice)
        dx = gx[:, 0] - user_xy[:, 0:1]  # (N, nodes)
        dy = gy[:, 0] - user_xy[:, 1:2]
        dx *= dx
        dy *= dy
        dx += dy
        users, nodes = np.nonzero(dx <= radius * radius)
        return users, nodes, dx[users, nodes]
    cx, cy, d2 = _box_pairs(lattice, user_xy, m)
    inside = (d2 <= radius * radius) & (cx >= 0) & (cx <= n) & (cy >= 0) & (cy <= n)
    users, col = np.nonzero(inside)
    return users, node_id(cx[users, col], cy[users, col], n), d2[users, col]


def coverage_tables(
    lattice: Lattice, user_xy: np.ndarray, radii: Sequence[float]
) -> list[list[int]]:
    """``coverage_table(lattice, user_xy, r)`` for each radius r of ``radii`` (one set of users
    seen from several altitudes). The candidate (user, node) pairs and their squared distances
    are computed once, for the largest radius, and compared with each r²: the same float
    comparison, so the same tables."""
    rs = [float(r) for r in radii]
    half = lattice.half
    m = int(np.ceil(max(rs) / half)) if rs else 0
    if len(rs) < 2 or user_xy.shape[0] == 0 or 4 * (2 * m + 2) ** 2 >= lattice.n_nodes:
        return [coverage_table(lattice, user_xy, r) for r in rs]
    users, nodes, d2 = near_pairs(lattice, user_xy, max(rs))
    out = []
    for r in rs:
        sel = d2 <= r * r
        table = [0] * lattice.n_nodes
        fill_table(table, users[sel], nodes[sel], int(user_xy.shape[0]))
        out.append(table)
    return out
