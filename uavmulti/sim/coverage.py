"""Coverage: which users a UAV at a hover point covers, as pure functions over arrays.

A user is covered in a slot when its horizontal (Euclidean, ground-plane) distance to a UAV's
hover point is at most the coverage radius. The radius is one number (the disk model, and the
air-to-ground channel with its mean path loss: the ground radius of the UAV's altitude), or one
number per user and slot (the channel with a line-of-sight draw per user and slot: each user's
own effective radius, ``docs/model.md``). :func:`coverage` is the definition; the tables below
compute the same float comparison for every grid node at once (one slot's users) or for users
moving on straight lines, and :class:`EpisodeCoverage` answers "which users does node p cover in
slot t" for one episode from whichever of them applies.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from itertools import accumulate
from operator import xor
from typing import Any

import numpy as np

from ..lattice import Lattice, node_id
from .bitsets import bits_of
from .users import users_at

__all__ = [
    "EpisodeCoverage",
    "coverage",
    "coverage_table",
    "moving_coverage_events",
    "node_timeline",
]


@functools.lru_cache(maxsize=16)
def _box_offsets(m: int) -> np.ndarray:
    off = np.arange(-m, m + 2)
    ox, oy = np.meshgrid(off, off, indexing="ij")
    return np.stack([ox.ravel(), oy.ravel()], axis=1)


#: Above this many (user, node) hits a table is filled by rows of a bool matrix packed into ints
#: (:func:`~uavmulti.sim.bitsets.bits_of`) rather than one Python ``|=`` per hit: the same bits.
_DENSE_HITS = 1024
#: Most bool cells of one such matrix (rows are filled a block of nodes at a time).
_DENSE_CELLS = 1 << 22


def _fill(table: list[int], users: np.ndarray, nodes: np.ndarray, n_users: int) -> None:
    """``table[nodes[i]] |= 1 << users[i]`` for every hit i."""
    n_nodes = len(table)
    if users.size <= _DENSE_HITS or n_nodes * n_users > _DENSE_CELLS:
        for u, node in zip(users.tolist(), nodes.tolist(), strict=True):
            table[node] |= 1 << u
        return
    mask = np.zeros((n_nodes, n_users), dtype=bool)
    mask[nodes, users] = True
    table[:] = bits_of(mask)


@functools.lru_cache(maxsize=16)
def _grid_xy(lattice: Lattice) -> tuple[np.ndarray, np.ndarray]:
    h = lattice.grid_h() * lattice.half
    return np.ascontiguousarray(h[:, 0:1]), np.ascontiguousarray(h[:, 1:2])


@functools.lru_cache(maxsize=16)
def _grid_floats(lattice: Lattice) -> tuple[list[float], list[float]]:
    """The grid nodes' x and y in metres as Python floats (the values of :func:`_grid_xy`)."""
    gx, gy = _grid_xy(lattice)
    return gx[:, 0].tolist(), gy[:, 0].tolist()


def _grid_table(lattice: Lattice, user_xy: np.ndarray, radius: float | np.ndarray) -> list[int]:
    """:func:`coverage_table` by testing every (node, user) pair: ``bits_of(coverage(...))``
    with x and y as separate arrays (faster when the radius spans much of the grid)."""
    gx, gy = _grid_xy(lattice)
    dx = gx - user_xy[:, 0]  # (nodes, N): coverage()'s (uav − user), squared and summed
    dy = gy - user_xy[:, 1]
    dx *= dx
    dy *= dy
    dx += dy
    return bits_of(dx <= radius * radius)


def coverage_table(lattice: Lattice, user_xy: np.ndarray, radius: float | np.ndarray) -> list[int]:
    """Coverage bitset of every grid node ((n+1)² ints, node order) for users ``user_xy`` (N, 2).

    ``radius``: one radius, or one per user ((N,) array; NaN: covered nowhere). Equal to
    ``bits_of(coverage(grid_xy, user_xy, radius))`` (the same float comparison), but it only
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
    close = dx <= r2 if per_user else dx <= radius * radius
    hit = close & (cx >= 0) & (cx <= n) & (cy >= 0) & (cy <= n)
    users = np.nonzero(hit)[0]
    table = [0] * lattice.n_nodes
    _fill(table, users, node_id(cx[hit], cy[hit], n), int(user_xy.shape[0]))
    return table


def coverage(uav_xy: np.ndarray, user_xy: np.ndarray, radius: float | np.ndarray) -> np.ndarray:
    """(..., K, 2) UAV positions and (N, 2) users -> (..., K, N) bool: distance ≤ radius.

    ``radius``: one radius, or one per user ((N,) array: user n is compared with its own;
    NaN compares false, covered nowhere)."""
    d = uav_xy[..., :, None, :] - user_xy
    return (d[..., 0] * d[..., 0] + d[..., 1] * d[..., 1]) <= radius * radius


@functools.lru_cache(maxsize=16)
def _span_offsets(span: int) -> tuple[np.ndarray, np.ndarray]:
    off = np.arange(span)
    ox, oy = np.meshgrid(off, off, indexing="ij")
    return ox.ravel(), oy.ravel()


def moving_coverage_events(
    lattice: Lattice, xy0: np.ndarray, velocity: np.ndarray, slots: int, radius: float
) -> dict[int, list[tuple[int, int, int]]] | None:
    """Coverage of every grid node over slots 0..T for users moving in straight lines.

    User n is at ``xy0[n] + t·velocity[n]`` in slot t (no jitter). Returns, per grid node, a list of
    ``(first, last, 1 << n)``: the node covers user n exactly in the slots first..last. The
    comparison is :func:`coverage`'s, evaluated in float64 on the same ``xy0 + t·v`` for every slot
    of every (user, node) pair that can come within the radius (closest approach of the segment
    with a margin). The squared distance is convex in t, so each pair covers one run of slots;
    should rounding ever break a run, the function returns ``None`` and callers fall back to
    :func:`coverage` slot by slot.
    """
    half, n = lattice.half, lattice.n
    T = slots
    if xy0.shape[0] == 0:
        return {}
    # x and y are kept as separate contiguous arrays: numpy is several times slower on a trailing
    # axis of 2 or on strided column views
    x0, y0 = np.ascontiguousarray(xy0[:, 0]), np.ascontiguousarray(xy0[:, 1])
    vx, vy = np.ascontiguousarray(velocity[:, 0]), np.ascontiguousarray(velocity[:, 1])
    xT, yT = x0 + T * vx, y0 + T * vy
    # candidate nodes: the bounding box of each user's segment, widened by the radius
    fx = np.clip(np.floor((np.minimum(x0, xT) - radius) / half).astype(np.int64), 0, n)
    fy = np.clip(np.floor((np.minimum(y0, yT) - radius) / half).astype(np.int64), 0, n)
    lx = np.clip(np.ceil((np.maximum(x0, xT) + radius) / half).astype(np.int64), 0, n)
    ly = np.clip(np.ceil((np.maximum(y0, yT) + radius) / half).astype(np.int64), 0, n)
    span = int(max((lx - fx).max(), (ly - fy).max())) + 1
    ox, oy = _span_offsets(span)  # (C,), (C,)
    cx = fx[:, None] + ox  # (N, C)
    cy = fy[:, None] + oy
    ok = (cx <= lx[:, None]) & (cy <= ly[:, None])
    # closest approach of user n's segment (t in [0, T]) to each candidate node
    ex = x0[:, None] - cx * half
    ey = y0[:, None] - cy * half
    vv = vx * vx + vy * vy  # (N,)
    ev = ex * vx[:, None] + ey * vy[:, None]
    with np.errstate(divide="ignore", invalid="ignore"):
        ts = np.where(vv[:, None] > 0, np.clip(-ev / vv[:, None], 0.0, T), 0.0)
    dx = ex + ts * vx[:, None]
    dy = ey + ts * vy[:, None]
    near = ok & (dx * dx + dy * dy <= (radius + 1.0) ** 2)  # 1 m of slack for rounding
    users, c = np.nonzero(near)
    if users.size == 0:
        return {}
    hx, hy = cx[users, c], cy[users, c]  # (P,) half-cell coordinates of each pair's node
    t = np.arange(T + 1, dtype=np.float64)
    # exactly users_at()'s xy0 + t·v, then coverage()'s (uav − user)² sum and comparison, where
    # the UAV position is h · half as coverage() sees it
    px = np.multiply(t, vx[users][:, None])  # (P, T+1); in place from here (fewer big temporaries)
    px += x0[users][:, None]
    np.subtract((hx * half)[:, None], px, out=px)
    py = np.multiply(t, vy[users][:, None])
    py += y0[users][:, None]
    np.subtract((hy * half)[:, None], py, out=py)
    px *= px
    py *= py
    px += py
    hit = px <= radius * radius  # (P, T+1)
    count = hit.sum(axis=1)
    keep = count > 0
    first = np.argmax(hit, axis=1)
    last = T - np.argmax(hit[:, ::-1], axis=1)
    if np.any(count[keep] != (last - first + 1)[keep]):
        return None
    out: dict[int, list[tuple[int, int, int]]] = {}
    sel = np.flatnonzero(keep)
    node_ids = node_id(hx[sel], hy[sel], n).tolist()
    for u, node, a, b in zip(
        users[sel].tolist(), node_ids, first[sel].tolist(), last[sel].tolist(), strict=True
    ):
        lst = out.get(node)
        if lst is None:
            lst = out[node] = []
        lst.append((a, b, 1 << u))
    return out


def node_timeline(events: Sequence[tuple[int, int, int]], slots: int) -> list[int]:
    """A node's coverage bitset in every slot 0..T from its ``(first, last, bit)`` intervals
    (one entry of :func:`moving_coverage_events`): XOR marks each interval's ends, a running XOR
    fills them in."""
    toggles = [0] * (slots + 1)
    for first, last, bit in events:  # one interval per user and node
        toggles[first] ^= bit
        if last < slots:
            toggles[last + 1] ^= bit
    return list(accumulate(toggles, xor))


class EpisodeCoverage:
    """Which users each grid node covers in each slot of one episode.

    Users are ``users_at(xy0, velocity, t, jitter_cum, track)``
    (:func:`uavmulti.sim.users.users_at`); the radius is ``radius``, or with ``radii`` (T+1, N)
    user n's own radius ``radii[t, n]`` in slot t (a line-of-sight draw per user and slot).

    - Stationary users and one radius (:attr:`static`): one table for all slots
      (:func:`coverage_table`, ``table``).
    - Users moving in straight lines without jitter, one radius: per node its coverage
      intervals (:func:`moving_coverage_events`, ``events``), turned into a per-slot timeline
      on a node's first use.
    - Otherwise (users on tracks, per-user radii, a random walk): slot by slot, with a memo
      per slot. The nodes asked for are tested with :func:`coverage`'s comparison and kept;
      once a slot has been asked for more than an eighth of the grid (or by
      :meth:`slot_table`), its whole table is built (:func:`coverage_table` on that slot's
      users and radii) and kept instead.
    - A slot outside 0..T: :func:`coverage` on the users of that slot (for tracks and
      stationary users, slot T's memo: they stay where they are after T).

    Every path gives the same bitsets (the same float comparison).

    Built once per episode; the tables are never edited, and the timelines and per-slot tables
    are a memo that any copy of the episode may share, so a deep copy returns the object itself.
    """

    __slots__ = (
        "lattice",
        "radius",
        "slots",
        "xy0",
        "velocity",
        "jitter_cum",
        "track",
        "radii",
        "table",
        "events",
        "_per_slot",
        "_r2",
        "_tables",
        "_found",
        "_cols",
        "_grid",
        "_lines",
        "_zero",
    )

    def __init__(
        self,
        lattice: Lattice,
        radius: float,
        slots: int,
        xy0: np.ndarray,
        velocity: np.ndarray | None,
        jitter_cum: np.ndarray | None,
        *,
        track: np.ndarray | None = None,
        radii: np.ndarray | None = None,
        cached: bool = True,
    ) -> None:
        self.lattice, self.radius, self.slots = lattice, radius, slots
        self.xy0, self.velocity, self.jitter_cum = xy0, velocity, jitter_cum
        #: users on tracks: (T+1, N, 2) positions per slot, else None
        self.track = track
        #: per-user radii: (T+1, N) metres per slot, else None (``radius`` for everyone)
        self.radii = radii
        #: stationary users: the coverage bitset of every grid node (node order), else None
        self.table: list[int] | None = None
        #: moving users without jitter: per node its (first, last, bit) intervals, else None
        self.events: dict[int, list[tuple[int, int, int]]] | None = None
        if cached and track is None and radii is None and jitter_cum is None:
            if velocity is None:
                self.table = coverage_table(lattice, xy0, radius)
            else:
                self.events = moving_coverage_events(lattice, xy0, velocity, slots, radius)
        #: tracks, per-user radii, a random walk: answered slot by slot, with a memo per slot
        self._per_slot = cached and self.table is None and self.events is None
        self._r2 = None if radii is None else radii * radii  # coverage()'s radius * radius
        self._tables: dict[int, list[int]] = {}  # per slot: the whole table
        self._found: dict[int, dict[int, int]] = {}  # per slot: nodes tested one by one
        self._cols: tuple[np.ndarray, np.ndarray] | None = None  # users' x, y per slot
        self._grid = (*_grid_floats(lattice), *_grid_xy(lattice)) if self._per_slot else None
        self._lines: dict[int, list[int]] = {}
        self._zero = [0] * (slots + 1)

    @property
    def static(self) -> bool:
        """True when one table serves every slot: stationary users, one radius."""
        return (
            self.velocity is None
            and self.track is None
            and self.radii is None
            and self.jitter_cum is None
        )

    def uncached(self) -> EpisodeCoverage:
        """The same episode answered by :func:`coverage` slot by slot (tests compare the paths)."""
        return EpisodeCoverage(
            self.lattice,
            self.radius,
            self.slots,
            self.xy0,
            self.velocity,
            self.jitter_cum,
            track=self.track,
            radii=self.radii,
            cached=False,
        )

    def users_at(self, t: int) -> np.ndarray:
        """Users' positions (N, 2) in slot t."""
        return users_at(self.xy0, self.velocity, t, self.jitter_cum, self.track)

    def radius_at(self, t: int) -> float | np.ndarray:
        """The coverage radius in slot t: one number, or (N,) per user."""
        radii = self.radii
        if radii is None:
            return self.radius
        return radii[min(t, self.slots)]

    def _memo_slot(self, t: int) -> int | None:
        """The slot whose memo answers slot t (per-slot mode): t itself in 0..T; slot T's beyond
        T where the users stop there (tracks, stationary users); else None (computed directly)."""
        if 0 <= t <= self.slots:
            return t
        return self.slots if t > self.slots and self.velocity is None else None

    def slot_table(self, t: int) -> list[int]:
        """The coverage bitset of every grid node (node order) in slot t (do not edit it)."""
        if self.table is not None:
            return self.table
        s = self._memo_slot(t) if self._per_slot else None
        if s is None:
            return self.nodes(range(self.lattice.n_nodes), t)
        tab = self._tables.get(s)
        if tab is None:
            tab = self._tables[s] = coverage_table(
                self.lattice, self.users_at(s), self.radius_at(s)
            )
        return tab

    def nodes(self, nodes: Sequence[int], t: int) -> list[int]:
        """Coverage bitsets of the grid nodes ``nodes`` in slot t."""
        table = self.table
        if table is not None:
            return [table[p] for p in nodes]
        if self.events is not None and 0 <= t <= self.slots:
            lines = self._lines
            out = []
            for p in nodes:
                line = lines.get(p)
                if line is None:
                    line = self.timeline(p)
                out.append(line[t])
            return out
        if self._per_slot:
            s = t if 0 <= t <= self.slots else self._memo_slot(t)
            if s is not None:
                tab = self._tables.get(s)
                if tab is None:
                    return self._few(nodes, s)
                return [tab[p] for p in nodes]
        n1 = self.lattice.n + 1
        h = np.array([divmod(p, n1) for p in nodes], dtype=np.float64).reshape(-1, 2)
        return bits_of(coverage(h * self.lattice.half, self.users_at(t), self.radius_at(t)))

    def _few(self, nodes: Sequence[int], s: int) -> list[int]:
        """Per-slot mode, slot s without its table: the nodes not tested yet in this slot are
        tested directly (and kept); once more than an eighth of the grid is asked for, the
        slot's whole table is built instead."""
        found = self._found.get(s)
        if found is None:
            found = self._found[s] = {}
        if len(nodes) == 1:  # the env's step: one UAV, one node
            p = nodes[0]
            bits = found.get(p)
            if bits is None:
                if 8 * (len(found) + 1) > self.lattice.n_nodes:
                    return [self.slot_table(s)[p]]
                bits = found[p] = self._direct([p], s)[0]
            return [bits]
        missing = [p for p in nodes if p not in found]
        if missing:
            if 8 * (len(found) + len(missing)) > self.lattice.n_nodes:
                tab = self.slot_table(s)
                return [tab[p] for p in nodes]
            missing = list(dict.fromkeys(missing))
            found.update(zip(missing, self._direct(missing, s), strict=True))
        return [found[p] for p in nodes]

    def _columns(self) -> tuple[np.ndarray, np.ndarray]:
        """The users' x and y in every slot 0..T, (T+1, N) each: ``users_at(t)``'s values."""
        if self._cols is None:
            T, xy0 = self.slots, self.xy0
            if self.track is not None:
                x = np.ascontiguousarray(self.track[:, :, 0])
                y = np.ascontiguousarray(self.track[:, :, 1])
            elif self.velocity is None:
                x = np.broadcast_to(np.ascontiguousarray(xy0[:, 0]), (T + 1, xy0.shape[0]))
                y = np.broadcast_to(np.ascontiguousarray(xy0[:, 1]), (T + 1, xy0.shape[0]))
            else:  # users_at: xy0 + t·v, then + jitter_cum[t]
                t = np.arange(T + 1, dtype=np.float64)[:, None]
                v, jit = self.velocity, self.jitter_cum
                x = xy0[:, 0] + t * v[:, 0]
                y = xy0[:, 1] + t * v[:, 1]
                if jit is not None:
                    x += jit[:, :, 0]
                    y += jit[:, :, 1]
            self._cols = (x, y)
        return self._cols

    def _direct(self, nodes: list[int], s: int) -> list[int]:
        """:func:`coverage`'s comparison for grid nodes in slot s (0..T): (node − user)² summed
        over x and y, against radius² (the user's own with per-user radii)."""
        xs, ys = self._cols or self._columns()
        ux, uy = xs[s], ys[s]
        r2 = self._r2
        lim = self.radius * self.radius if r2 is None else r2[s]
        gx, gy, ax, ay = self._grid  # type: ignore[misc]
        if len(nodes) == 1:
            p = nodes[0]
            dx = gx[p] - ux
            dy = gy[p] - uy
            dx *= dx
            dy *= dy
            dx += dy
            return [int.from_bytes(np.packbits(dx <= lim, bitorder="little").tobytes(), "little")]
        dx = ax[nodes] - ux  # (k, N)
        dy = ay[nodes] - uy
        dx *= dx
        dy *= dy
        dx += dy
        return bits_of(dx <= lim)

    def points(self, pos: Sequence[tuple[int, int]], t: int) -> list[int]:
        """Coverage bitsets of hover points ``pos`` (half-cell coordinates, any, even outside the
        grid) in slot t."""
        n = self.lattice.n
        if all(0 <= x <= n and 0 <= y <= n for x, y in pos):
            return self.nodes([node_id(x, y, n) for x, y in pos], t)
        xy = np.array(pos, dtype=np.float64).reshape(-1, 2) * self.lattice.half
        return bits_of(coverage(xy, self.users_at(t), self.radius_at(t)))

    def timeline(self, node: int) -> list[int]:
        """The coverage bitset of ``node`` in every slot 0..T (moving users without jitter)."""
        assert self.events is not None
        events = self.events.get(node)
        if events:
            line = node_timeline(events, self.slots)
        else:  # most nodes cover nobody: one shared line (lines are never edited)
            line = self._zero
        self._lines[node] = line
        return line

    def __deepcopy__(self, memo: dict[int, Any]) -> EpisodeCoverage:
        return self
