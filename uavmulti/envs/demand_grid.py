"""Grid geometry of the ``demand`` observation (:mod:`uavmulti.envs.demand`): the window and
block sizes and, per grid node, the index tables that shift a per-node map so that a UAV at that
node is the centre (built once per lattice size, read-only, shared)."""

from __future__ import annotations

import functools

import numpy as np

__all__ = [
    "BLOCK",
    "WINDOW",
    "block_groups",
    "index_tables",
    "inside_table",
    "n_blocks",
    "offset_lists",
    "offset_tables",
]

#: Window half-width in grid nodes (±250 m on the paper's lattice).
WINDOW = 5
#: Block side in grid nodes (250 m on the paper's lattice).
BLOCK = 5


def n_blocks(n: int) -> int:
    """B: the smallest odd number of blocks with B·S ≥ 2n + 1 (the whole grid from any node)."""
    b = -(-(2 * n + 1) // BLOCK)
    return b if b % 2 else b + 1


def _read_only(*arrays: np.ndarray) -> None:
    for a in arrays:
        a.setflags(write=False)


@functools.lru_cache(maxsize=8)
def _geometry(n: int) -> tuple[int, int, int]:
    """(B, pad, padded side): the grid is padded by ``pad`` zero nodes a side for the blocks."""
    b = n_blocks(n)
    pad = (b * BLOCK) // 2
    return b, pad, n + 1 + 2 * pad


@functools.lru_cache(maxsize=8)
def index_tables(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Per grid node p (read-only, shared per lattice size): ``win[p]`` ((2W+1)²,), the window's
    nodes (n_nodes, a zero entry appended to per-node arrays, where outside the grid), and
    ``inside[p]`` ((2W+1)²,) float32, 1 inside the grid."""
    n1 = n + 1
    nn = n1 * n1
    _, pad, sp = _geometry(n)
    padmap = np.full((sp, sp), nn, dtype=np.intp)
    padmap[pad : pad + n1, pad : pad + n1] = np.arange(nn).reshape(n1, n1)
    hx, hy = np.divmod(np.arange(nn), n1)
    off = np.arange(-WINDOW, WINDOW + 1)
    wx = (hx + pad)[:, None, None] + off[None, :, None]
    wy = (hy + pad)[:, None, None] + off[None, None, :]
    win = padmap[wx, wy].reshape(nn, -1)
    inside = (win != nn).astype(np.float32)
    _read_only(win, inside)
    return win, inside


@functools.lru_cache(maxsize=8)
def inside_table(n: int, blocked: tuple[int, ...] = ()) -> np.ndarray:
    """``inside[p]`` of :func:`index_tables` with the grid nodes ``blocked`` (the no-fly zones',
    :attr:`uavmulti.scenario.Scenario.no_fly_nodes`) 0 as well: a UAV can no more go there than
    outside the area. Without zones, :func:`index_tables`' own array."""
    win, inside = index_tables(n)
    if not blocked:
        return inside
    free = np.ones((n + 1) * (n + 1) + 1, dtype=np.float32)  # the padding entry last
    free[np.asarray(blocked, dtype=np.intp)] = 0.0
    out = inside * free[win]
    _read_only(out)
    return out


@functools.lru_cache(maxsize=8)
def block_groups(n: int) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """Per grid node p, the grid's nodes grouped by the block they fall in, seen from p:
    ``(order, starts, blocks)``: ``order`` lists every grid node, block by block; group g starts
    at ``order[starts[g]]`` and is block ``blocks[g]`` (blocks holding no grid node are left out).
    A block's sum and maximum are then one ``reduceat`` over the map's values in that order."""
    n1 = n + 1
    b, pad, _ = _geometry(n)
    hx, hy = np.divmod(np.arange(n1 * n1), n1)
    out = []
    for p in range(n1 * n1):
        px, py = divmod(p, n1)
        blk = ((hx - px + pad) // BLOCK) * b + (hy - py + pad) // BLOCK
        order = np.argsort(blk, kind="stable")
        blocks, starts = np.unique(blk[order], return_index=True)
        _read_only(order, starts, blocks)
        out.append((order, starts, blocks))
    return out


@functools.lru_cache(maxsize=8)
def offset_tables(n: int) -> tuple[np.ndarray, np.ndarray]:
    """For an offset (dx, dy) ∈ [−n, n]², code ``(dx + n)(2n + 1) + dy + n``: its window cell
    (−1 outside the window) and its block."""
    b, pad, _ = _geometry(n)
    d = np.arange(-n, n + 1)
    dx, dy = d[:, None], d[None, :]
    inw = (np.abs(dx) <= WINDOW) & (np.abs(dy) <= WINDOW)
    cell = np.where(inw, (dx + WINDOW) * (2 * WINDOW + 1) + dy + WINDOW, -1).ravel()
    block = (((dx + pad) // BLOCK) * b + (dy + pad) // BLOCK).ravel()
    _read_only(cell, block)
    return cell, block


@functools.cache
def offset_lists(n: int) -> tuple[list[int], list[int]]:
    """:func:`offset_tables` as Python lists (cheaper to index one entry at a time)."""
    cell, block = offset_tables(n)
    return cell.tolist(), block.tolist()
