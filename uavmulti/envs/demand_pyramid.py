"""The ``demand_pyramid`` observation: the informed ``demand`` observation
(:mod:`uavmulti.envs.demand`) with a shape that depends on nothing about the world, so one
network can be trained on worlds of every size and run on any other.

``observation.mode: demand_pyramid``. It reads the same privileged knowledge as ``demand`` (the
users not covered so far, where they will be in the next slot: the demand map ``d(p)`` of
:class:`uavmulti.envs.demand_counts.DemandCounter` on the (n+1)×(n+1) half-cell grid) and keeps
its egocentric windows; the lattice-sized block grid of ``demand`` is replaced by a fixed
*pyramid* of coarse blocks centred on the UAV. Reports must say that a DQN trained on it is
*informed*.

**Windows** (as ``demand``, ``W = 5``): the (2W+1)² nodes at offsets −W..W from the UAV's node,
row-major (x offset, then y offset); nodes outside the grid hold 0. The demand window leaves out
the users the UAV's teammates claim (``demand``'s rule, ``exclude_teammates``).

**Pyramid.** ``LEVELS = 4`` levels l = 0..3; level l is a ``GRID × GRID`` = 5×5 grid of square
blocks of side ``b_l = 5·3^l`` nodes (5, 15, 45, 135 nodes: 250 m to 6.75 km on the 50 m
half-cell grid of 100 m cells), centred on the UAV's node: block (gx, gy), gx, gy ∈ 0..4, holds
the nodes at x offsets ``(gx − 2)·b_l − (b_l − 1)/2 .. (gx − 2)·b_l + (b_l − 1)/2`` (and so for
y). Level 3 reaches ±337 nodes, more than the largest bundled world's ±120 (6 km in 100 m cells)
from any node. Nodes outside the grid count 0. Entry ``l·25 + gx·5 + gy`` of each pyramid part:

- ``pyramid_sum``: ``Σ min(d, 100) · 0.1 / 9^l`` over the block's nodes (team-wide map), the sum
  in level-0 block units, in [0, 250] at every level;
- ``pyramid_max``: ``max min(d, 100) · 0.1`` over the block's nodes, in [0, 10];
- ``pyramid_team``: the OTHER UAVs in the block, ``min(count, 8)``;
- ``pyramid_inside``: the fraction of the block's b_l² nodes inside the grid, in [0, 1].

Sums come from an integral image (``np.cumsum``) of the clipped counts, maxima from a 2-D sparse
table (``max`` over 2^a × 2^b squares), both O(1) per block and built once per change of the
counts.

**Layout** (a flat float32 ``Box`` of F = 1033 floats, whatever the scenario):

==========  ===================================================================  ========
index       content                                                              range
==========  ===================================================================  ========
0–120       demand window, ``min(d/10, 10)`` (teammates' claimed users left out)  [0, 10]
121–241     teammates window: OTHER UAVs at each node, ``min(count, 4)``          [0, 4]
242–362     inside window: 1 for nodes inside the area (and outside no-fly zones) {0, 1}
363–483     visited window: 1 where any UAV hovered in a slot so far             {0, 1}
484–604     teammates' altitude window (``demand``'s; 0 without altitude levels)  [0, 1]
605–704     pyramid_sum                                                          [0, 250]
705–804     pyramid_max                                                          [0, 10]
805–904     pyramid_team                                                         [0, 8]
905–1004    pyramid_inside                                                       [0, 1]
1005–1012   remaining slots / T; ``min(remaining slots, 100) / 100``;            [0, 1]
            uncovered users / N; max of the team-wide demand map;                [0, 10]
            distance in nodes to the west, east, south, north edge,              [0, 1]
            ``min(d, 120) / 120``
1013–1015   altitude scalars (``demand``'s; 0 without altitude levels)           [0, 10]
1016        rank at the node: lower-indexed UAVs on this UAV's node, ``min(r, 4)/4``  [0, 1]
1017        the same rank finer: ``min(r, RANK_CAP)/RANK_CAP`` (``RANK_CAP = 31``)   [0, 1]
1018–1022   bits 0–4 of ``min(r, RANK_CAP)``                                     {0, 1}
1023        OTHER UAVs on this UAV's node, ``min(c, RANK_CAP)/RANK_CAP``           [0, 1]
1024–1032   last move: 1 at the action (``lattice.ACTION_NAMES`` order) whose     {0, 1}
            displacement took the UAV from its previous hover point to this one
            (``stay`` also for a refused move or a climb); all 0 before the first slot
(1033)      with ``uavs.energy`` only: this UAV's battery fraction left           [0, 1]
==========  ===================================================================  ========

The rank tells UAVs on one node apart: under one shared network, UAVs that see the same vector
take the same action and stay together for good. ``demand``'s rank stops at 4, so of 32 UAVs
started on one node 28 would see one vector; the finer rank and its bits tell up to 32 apart
(the family's largest team), and the node count says how many share the node. The last move
lets a network keep its way: without it a UAV between two places it rates alike can go back
and forth between two nodes for the rest of its battery.

:func:`pyramid_layout` gives the ranges by name. There is no x / L: a position as a fraction of
the side means another place on every lattice; the edge distances are counted in nodes (50 m on
every bundled lattice), so they mean the same distance everywhere, capped at the largest world's
half-width.

**Bounds and exactness** as ``demand``: a node's count is clipped at 100 users; a window value
is ``float32(min(d, 100) · 0.1)``, a block sum ``float32(S · (0.1 / 9^l))`` of the exact integer
sum S, a block maximum ``float32(M · 0.1)``, so no figure depends on how it was added up.

**Altitude levels** (``uavs.altitudes``) as ``demand``: each UAV's windows and pyramid show the
map of its own level; the teammates' altitude window and the altitude scalars are filled in. They
are always part of the vector (zeros without levels), so the shape is the same with and without.

**What the shape depends on.** Only ``uavs.energy``, which adds one entry ``battery`` at the
end (1034 floats: this UAV's battery fraction left, :mod:`uavmulti.envs.observations`); not the
area side or the lattice (the pyramid is fixed), not K (teammates are counts per node and
block), not T (remaining slots as a fraction and as a capped count), not N (clipped counts).
A model trained without batteries therefore does not run on a world with them, nor the other
way round. Each slot builds a fresh read-only (K, F) array.
"""

from __future__ import annotations

import functools
from typing import ClassVar

import numpy as np
from gymnasium import spaces

from ..lattice import MOVE_CODE, N_ACTIONS
from ..sim.state import WorldState
from .demand import (
    ALTITUDE_SCALARS,
    DEMAND_CAP,
    HORIZON,
    SCALE,
    TEAM_CAP,
    USER_CAP,
    DemandObservation,
)
from .demand_grid import WINDOW, index_tables, offset_tables

__all__ = ["GRID", "LEVELS", "PYRAMID_SCALARS", "DemandPyramidObservation", "pyramid_layout"]

#: Levels of the pyramid; level l has blocks of ``BASE · FACTOR^l`` nodes a side.
LEVELS = 4
BASE = 5
FACTOR = 3
#: Blocks per side of each level (odd: the UAV's node is the centre of the middle block).
GRID = 5
#: Teammates per pyramid block are clipped at this count.
TEAM_BLOCK_CAP = 8
#: The finer rank at the node and the node's teammate count are clipped at this count.
RANK_CAP = 31
#: Bits of the clipped rank.
RANK_BITS = 5
#: The edge distances are ``min(d, EDGE) / EDGE`` in nodes.
EDGE = 120
PYRAMID_SCALARS = (
    "remaining",
    "remaining_abs",
    "uncovered",
    "max_demand",
    "edge_west",
    "edge_east",
    "edge_south",
    "edge_north",
)
_SIDES = np.array([BASE * FACTOR**lv for lv in range(LEVELS)], dtype=np.int64)
#: Per level, the block sum's factor 0.1 / 9^l (float64; the product is rounded once to float32).
_SUM_SCALE = SCALE / (_SIDES.astype(np.float64) ** 2 / BASE**2)
#: An offset o from the UAV's node lies in block (o + _BLOCK_BASE) // side of its level.
_BLOCK_BASE = GRID // 2 * _SIDES + (_SIDES - 1) // 2
#: Per pyramid entry (l, gx, gy): the block sum's factor of its level and its level's nodes per
#: block (for the inside fractions).
_SUM_SCALE_P = np.repeat(_SUM_SCALE, GRID * GRID)
_AREAS_P = np.repeat(_SIDES**2, GRID * GRID)


def pyramid_layout(energy: bool = False) -> dict[str, slice]:
    """The named index ranges of the vector (module docstring; ``energy``: with the battery
    entry of ``uavs.energy``)."""
    w2, p = (2 * WINDOW + 1) ** 2, LEVELS * GRID * GRID
    sizes = [
        ("demand_window", w2),
        ("team_window", w2),
        ("inside_window", w2),
        ("visited_window", w2),
        ("team_altitude_window", w2),
        ("pyramid_sum", p),
        ("pyramid_max", p),
        ("pyramid_team", p),
        ("pyramid_inside", p),
        ("scalars", len(PYRAMID_SCALARS)),
        ("altitude_scalars", len(ALTITUDE_SCALARS)),
        ("team_rank", 1),
        ("rank_fine", 1),
        ("rank_bits", RANK_BITS),
        ("node_team", 1),
        ("last_move", N_ACTIONS),
    ]
    sizes += [("battery", 1)] if energy else []
    out, i = {}, 0
    for name, size in sizes:
        out[name] = slice(i, i + size)
        i += size
    return out


@functools.cache
def block_edges() -> tuple[np.ndarray, np.ndarray]:
    """(LEVELS, GRID) int64 offsets from the UAV's node of each block's first node and of the
    node after its last (the same along x and y)."""
    g = np.arange(GRID) - GRID // 2
    lo = g[None, :] * _SIDES[:, None] - (_SIDES[:, None] - 1) // 2
    hi = lo + _SIDES[:, None]
    lo.setflags(write=False)
    hi.setflags(write=False)
    return lo, hi


@functools.lru_cache(maxsize=8)
def _floor_log2(n1: int) -> np.ndarray:
    """floor(log2(m)) for m = 0..n1 (0 for m = 0)."""
    out = np.zeros(n1 + 1, dtype=np.int64)
    for m in range(2, n1 + 1):
        out[m] = out[m // 2] + 1
    out.setflags(write=False)
    return out


def _max_rows(a: np.ndarray, k: int) -> None:
    """In place, along the rows (axis −2) of ``a`` (k+1, …, s, s): level j of axis 0 (j = 1..k)
    becomes the maximum of 2^j consecutive rows of level 0 (where it fits)."""
    s = a.shape[-2]
    for j in range(1, k + 1):
        h, m = 1 << (j - 1), s - (1 << j) + 1
        np.maximum(a[j - 1, ..., :m, :], a[j - 1, ..., h : h + m, :], out=a[j, ..., :m, :])


def integral_image(grid: np.ndarray) -> np.ndarray:
    """(a+1, b+1) int32 ``I`` for an (a, b) grid of non-negative integers whose sum is below
    2^31: ``I[x, y]`` is the sum of ``grid[:x, :y]`` (``np.cumsum`` along both axes)."""
    out = np.zeros((grid.shape[0] + 1, grid.shape[1] + 1), dtype=np.int32)
    np.cumsum(grid, axis=1, dtype=np.int32, out=out[1:, 1:])
    np.cumsum(out[1:, 1:], axis=0, out=out[1:, 1:])
    return out


def sparse_table(grid: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """(k+1, k+1, s, s) of ``grid``'s dtype, k = max(floor(log2 s), 1), for a square (s, s)
    grid: ``T[b, a, x, y]`` is the maximum of ``grid[x : x + 2^a, y : y + 2^b]`` where that fits
    (x + 2^a ≤ s and y + 2^b ≤ s); ``T[·, k, s − 1, ·]`` and ``T[k, ·, ·, s − 1]`` (which do
    not fit) are 0, and the other entries that do not fit hold anything. ``out``: a table this
    function returned for a grid of the same shape and dtype, filled again."""
    s = grid.shape[0]
    k = _table_levels(s)
    t = np.zeros((k + 1, k + 1, s, s), dtype=grid.dtype) if out is None else out
    t[0, 0] = grid
    _max_rows(t[0], k)  # along x (whole rows), b = 0
    # along y, every a at once, on the flat (a, x, y) block: a shift by 2^(b−1) entries is one
    # by 2^(b−1) nodes along y where that fits; where it does not, it reads the next row (an
    # entry that does not fit, never read by a fitting one). T[·, k, s − 1, ·] stays 0: in
    # level b = 0 that row is never written, above it is the maximum of two zeros or (its last
    # 2^(b−1) entries, the end of the block) never written either.
    for b in range(1, k + 1):
        h = 1 << (b - 1)
        src, dst = t[b - 1].reshape(-1), t[b].reshape(-1)
        np.maximum(src[:-h], src[h:], out=dst[:-h])
    t[k, :, :, s - 1] = 0
    return t


def _table_levels(s: int) -> int:
    """k of :func:`sparse_table` for an (s, s) grid."""
    return max(int(_floor_log2(s)[s]), 1)


@functools.lru_cache(maxsize=8)
def _axis_codes(n1: int) -> tuple[np.ndarray, ...]:
    """Per half-cell coordinate h = 0..n1−1 along one axis (read-only, per grid side n1), the
    parts of the flat indices :func:`block_queries` reads, laid out over the P = LEVELS·GRID²
    pyramid entries (l, gx, gy) so that a UAV's x part plus its y part is the whole index
    ((n1, 8, P) int32, the x parts and the y parts): the integral image at the four corners of
    each block ((x1, y1), (x0, y1), (x1, y0), (x0, y0), the block edges clipped to the grid), then
    the sparse-table entries of the four squares of 2^ax × 2^ay nodes that cover each block
    (first or last 2^ax nodes along x, times first or last 2^ay along y; an empty range points
    at an entry that is 0); and the nodes of each block inside the grid along x and along y
    ((n1, P) each)."""
    lo, hi = block_edges()
    h = np.arange(n1)[:, None, None]
    e = np.clip(h + np.concatenate([lo, hi[:, -1:]], axis=1), 0, n1)  # (n1, LEVELS, GRID + 1)
    length = e[..., 1:] - e[..., :-1]
    k, empty = _table_levels(n1), length == 0
    a = np.where(empty, k, _floor_log2(n1)[length])
    first = np.where(empty, n1 - 1, np.minimum(e[..., :-1], n1 - 1))
    last = np.where(empty, n1 - 1, np.maximum(e[..., 1:] - (1 << a), 0))
    sq = n1 * n1
    x0, x1 = e[..., :-1] * (n1 + 1), e[..., 1:] * (n1 + 1)
    x_max = (a * sq + first * n1, a * sq + last * n1)
    y_max = (a * (k + 1) * sq + first, a * (k + 1) * sq + last)

    def along_x(*parts: np.ndarray) -> np.ndarray:  # (n1, LEVELS, GRID) each -> (n1, len, P)
        v = np.stack(parts, axis=1)[..., :, None]
        return np.broadcast_to(v, (*v.shape[:-1], GRID)).reshape(n1, len(parts), -1).copy()

    def along_y(*parts: np.ndarray) -> np.ndarray:
        v = np.stack(parts, axis=1)[..., None, :]
        return np.broadcast_to(v, (*v.shape[:-2], GRID, GRID)).reshape(n1, len(parts), -1).copy()

    e0, e1 = e[..., :-1], e[..., 1:]
    out = (  # the indices in int32: half the memory to add up per UAV (tables < 2^31 entries)
        along_x(x1, x0, x1, x0, x_max[0], x_max[0], x_max[1], x_max[1]).astype(np.int32),
        along_y(e1, e1, e0, e0, y_max[0], y_max[1], y_max[0], y_max[1]).astype(np.int32),
        along_x(length)[:, 0],
        along_y(length)[:, 0],
    )
    for v in out:
        v.setflags(write=False)
    return out


def block_queries(
    integral: np.ndarray, table: np.ndarray, hx: np.ndarray, hy: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """For UAVs at nodes (hx, hy) ((K,) int) of a square grid, with its :func:`integral_image`
    and :func:`sparse_table`, each (K, LEVELS, GRID, GRID): the exact sum (the integral image's
    dtype) and maximum (the table's dtype) of the grid over every pyramid block, and the number
    of grid nodes in it. Blocks outside the grid give 0."""
    xs, ys, lx, ly = _axis_codes(table.shape[-1])
    shape = (len(hx), LEVELS, GRID, GRID)
    at = xs.take(hx, axis=0) + ys.take(hy, axis=0)
    # the integral image at every block's four corners, then the sum inside
    c = integral.reshape(-1).take(at[:, :4])
    sums = c[:, 0] - c[:, 1] - c[:, 2] + c[:, 3]
    # each block's maximum: of the four 2^a × 2^b squares that cover it
    mx = table.reshape(-1).take(at[:, 4:]).max(axis=1)
    nodes = lx.take(hx, axis=0) * ly.take(hy, axis=0)
    return sums.reshape(shape), mx.reshape(shape), nodes.reshape(shape)


class DemandPyramidObservation(DemandObservation):
    """The ``demand_pyramid`` mode (module docstring): ``Box(0, high, (1033,), float32)`` on
    every scenario. Reuses :class:`~uavmulti.envs.demand.DemandObservation`'s demand maps,
    teammates' claims, visited nodes and altitude parts; builds its own vector."""

    name: ClassVar[str] = "demand_pyramid"

    def _init_layout(self, n: int) -> None:
        self.layout = lay = pyramid_layout(self._energy.on)
        self.n_features = max(v.stop for v in lay.values())
        high = np.ones(self.n_features, dtype=np.float32)
        high[lay["demand_window"]] = DEMAND_CAP
        high[lay["team_window"]] = TEAM_CAP
        high[lay["pyramid_sum"]] = BASE * BASE * DEMAND_CAP
        high[lay["pyramid_max"]] = DEMAND_CAP
        high[lay["pyramid_team"]] = TEAM_BLOCK_CAP
        high[lay["scalars"].start + PYRAMID_SCALARS.index("max_demand")] = DEMAND_CAP
        high[lay["altitude_scalars"].start + 1 : lay["altitude_scalars"].stop] = DEMAND_CAP
        self.space = spaces.Box(0.0, high, dtype=np.float32)
        index_tables(n)
        #: per altitude level: the clipped counts the tables were built from, the integral
        #: image and the sparse table of them
        self._pyr_of: dict[int, np.ndarray] = {}
        self._pyr: dict[int, tuple[np.ndarray, np.ndarray]] = {}

    def _tables(self, level: int) -> tuple[np.ndarray, np.ndarray]:
        """The integral image and sparse table of altitude level ``level``'s clipped counts
        (maps up to date), rebuilt when the maps were (a new clipped array)."""
        clipped = self._clipped[level]
        if self._pyr_of.get(level) is not clipped:
            n1 = self._n + 1
            grid = clipped[:-1].reshape(n1, n1).astype(np.uint8)  # ≤ USER_CAP
            old = self._pyr.get(level)
            reuse = old[1] if old is not None and old[1].shape[-1] == n1 else None
            self._pyr[level] = (integral_image(grid), sparse_table(grid, reuse))
            self._pyr_of[level] = clipped
        return self._pyr[level]

    def _rows(
        self, out: np.ndarray, who: slice | list[int], level: int, pos: np.ndarray, win: np.ndarray
    ) -> None:
        """Demand window and pyramid of the UAVs ``who`` (at ``pos``, window nodes ``win``), all
        at altitude level ``level``."""
        lay = self._slices
        a, b = lay["demand_window"]
        out[who, a:b] = self._scaled[level][win]
        sums, mx, inn = block_queries(*self._tables(level), pos[:, 0], pos[:, 1])
        m, p = len(pos), LEVELS * GRID * GRID
        a = lay["pyramid_sum"][0]
        out[who, a : a + p] = sums.reshape(m, p) * _SUM_SCALE_P
        a = lay["pyramid_max"][0]
        out[who, a : a + p] = mx.reshape(m, p) * np.float64(SCALE)
        a = lay["pyramid_inside"][0]
        out[who, a : a + p] = inn.reshape(m, p) / _AREAS_P

    def _build(self, state: WorldState) -> np.ndarray:
        k, n = state.n_uavs, self._n
        levels = self._levels(state)
        counts = [self._update_maps(state, lv) for lv in range(len(self._counters))]
        lay = self._slices
        out = np.zeros((k, self.n_features), dtype=np.float32)
        pos = np.array(state.pos, dtype=np.int64).reshape(k, 2)
        nodes = pos[:, 0] * (n + 1) + pos[:, 1]
        win = index_tables(n)[0][nodes]  # (K, (2W+1)²): each UAV's window nodes
        if self._alt is None:
            self._rows(out, slice(None), 0, pos, win)
        else:
            for lv in sorted(set(levels)):
                who = [i for i, x in enumerate(levels) if x == lv]
                self._rows(out, who, lv, pos[who], win[who])
        a, b = lay["inside_window"]
        out[:, a:b] = self._inside[nodes]
        a, b = lay["visited_window"]
        out[:, a:b] = self._visited[win]
        left = state.slots - state.t
        s0 = lay["scalars"][0]
        out[:, s0 : s0 + 3] = (
            left / state.slots,
            min(left, HORIZON) / HORIZON,
            1.0 - state.tally.covered.bit_count() / state.n_users,
        )
        out[:, s0 + 3] = self._max[0] if self._alt is None else [self._max[lv] for lv in levels]
        # west x, east n − x, south y, north n − y: min(d, EDGE) / EDGE
        out[:, s0 + 4 : s0 + 8] = _edge_fractions(n)[pos].reshape(k, 4)
        if len(state.trajectory) > 1:
            step = pos - np.array(state.trajectory[-2], dtype=np.int64).reshape(k, 2)
            a = lay["last_move"][0]
            out[np.arange(k), a + MOVE_CODE[(step[:, 0] + 2) * 5 + step[:, 1] + 2]] = 1.0
        if k > 1:
            if self.exclude_teammates:
                self._claims(out, state, counts)
            self._team_parts(out, pos)
            if self._alt is not None:
                self._team_altitudes(out, state)
        if self._alt is not None:
            self._altitude_scalars(out, state)
        return out

    def _team_parts(self, out: np.ndarray, pos: np.ndarray) -> None:
        """Teammates window, pyramid teammates and rank of K ≥ 2 UAVs at half-cell ``pos``:
        each pair (i, j) of two UAVs counts one in every entry of i's window and pyramid that
        holds j's node."""
        k, n = pos.shape[0], self._n
        lay = self._slices
        # (K, K): where j stands seen from i, (dx + n)(2n + 1) + dy + n
        at = pos[:, 0] * (2 * n + 1) + pos[:, 1]
        code = at[None, :] - at[:, None]
        code += n * (2 * n + 2)
        side2 = (2 * WINDOW + 1) ** 2
        # one count per (UAV i, entry): its window cells, then its pyramid entries
        p, f = LEVELS * GRID * GRID, side2 + LEVELS * GRID * GRID
        e = _entry_codes(n)[code]  # (K, K, 1 + LEVELS)
        hit = (e >= 0) & _apart(k)[..., None]
        rows = np.arange(0, k * f, f)[:, None, None]
        both = np.bincount((e + rows)[hit], minlength=k * f).reshape(k, f)
        a, b = lay["team_window"]
        np.minimum(both[:, :side2], TEAM_CAP, out=out[:, a:b])
        a = lay["pyramid_team"][0]
        np.minimum(both[:, side2:], TEAM_BLOCK_CAP, out=out[:, a : a + p])
        same = code == n * (2 * n + 2)  # (K, K): j on i's node (j = i included)
        lower = (same & _below(k)).sum(axis=1)  # same node, lower index
        out[:, lay["team_rank"][0]] = np.minimum(lower, TEAM_CAP) / TEAM_CAP
        fine = np.minimum(lower, RANK_CAP)
        out[:, lay["rank_fine"][0]] = fine / RANK_CAP
        a, b = lay["rank_bits"]
        out[:, a:b] = (fine[:, None] >> np.arange(RANK_BITS)) & 1
        out[:, lay["node_team"][0]] = np.minimum(same.sum(axis=1) - 1, RANK_CAP) / RANK_CAP


@functools.lru_cache(maxsize=8)
def _entry_codes(n: int) -> np.ndarray:
    """For an offset (dx, dy) ∈ [−n, n]², code ``(dx + n)(2n + 1) + dy + n`` (read-only,
    ((2n+1)², 1 + LEVELS) int16): the cell of the window that holds it (−1 outside the window),
    then per level the entry ``(2W+1)² + l·GRID² + gx·GRID + gy`` of the pyramid block that
    holds it (−1 outside the level)."""
    d = np.arange(-n, n + 1)
    g = (d[:, None] + _BLOCK_BASE) // _SIDES  # (2n+1, LEVELS): the block along one axis
    outside = (g < 0) | (g >= GRID)
    entry = (2 * WINDOW + 1) ** 2 + np.arange(LEVELS) * GRID * GRID + g[:, None] * GRID + g
    blocks = np.where(outside[:, None] | outside[None, :], -1, entry)
    cell = offset_tables(n)[0].reshape(2 * n + 1, 2 * n + 1, 1)
    out = np.concatenate([cell, blocks], axis=2).reshape(-1, 1 + LEVELS).astype(np.int16)
    out.setflags(write=False)
    return out


@functools.lru_cache(maxsize=8)
def _edge_fractions(n: int) -> np.ndarray:
    """(n+1, 2) float64, read-only: for a half-cell coordinate h, ``min(h, EDGE) / EDGE`` and
    ``min(n − h, EDGE) / EDGE``, the distances to the two edges along that axis."""
    h = np.arange(n + 1)
    out = np.minimum(np.stack([h, n - h], axis=1), EDGE) / EDGE
    out.setflags(write=False)
    return out


@functools.lru_cache(maxsize=64)
def _apart(k: int) -> np.ndarray:
    """(K, K) bool, read-only: ``j ≠ i``."""
    out = ~np.eye(k, dtype=bool)
    out.setflags(write=False)
    return out


@functools.lru_cache(maxsize=64)
def _below(k: int) -> np.ndarray:
    """(K, K) bool, read-only: ``j < i``."""
    out = np.tri(k, k, -1, dtype=bool)
    out.setflags(write=False)
    return out


#: A displacement (dx, dy) ∈ {−2..2}² of one slot, as ``(dx + 2)·5 + dy + 2``, -> its action.


assert USER_CAP < 256  # the sparse table holds clipped counts as uint8
assert 2**RANK_BITS > RANK_CAP  # the bits hold the clipped rank
