"""Per-node demand counts for the ``demand`` observation (:mod:`uavmulti.envs.demand`).

The *demand* of grid node p in slot s is the number of users not covered so far that a UAV
hovering at p would cover in slot s: user u counts when ``(p·half − x_u(s))² + (p·half − y_u(s))²
≤ R²``, the float comparison of :func:`uavmulti.sim.coverage.coverage`, with the users where
:func:`uavmulti.sim.users.users_at` puts them (straight-line motion plus the episode's random
walk, drawn at reset).

:class:`DemandCounter` keeps these counts cheaply from slot to slot:

- stationary users: the (user, node) pairs are computed once per episode; the per-node count
  starts as the number of pairs per node, and each slot subtracts the pairs of the users covered
  since the last call (a user is covered from a handful of nodes, so a slot costs almost nothing);
- users moving in straight lines (no random walk): a user is covered from a node during one run
  of slots (the world's coverage intervals, :attr:`uavmulti.sim.coverage.EpisodeCoverage.events`);
  a difference array over (slot, node) of the uncovered users' runs advances the count by one
  slot with one addition, and a newly covered user's runs are taken out of it;
- otherwise (a random walk): each slot scatters the uncovered users' positions in slot s into the
  nodes within R of them (:func:`node_pairs` and a ``bincount``);
- users on tracks (``users.mobility`` random waypoint or Gauss–Markov) or a random line of sight
  per user and slot (``coverage.los: random``), where no fixed radius describes coverage: the
  counts are read from the episode's own coverage bitsets
  (:class:`~uavmulti.sim.coverage.EpisodeCoverage`), one table for the whole episode when
  ``coverage.static`` says one serves every slot, else the table of slot s, each node's bitset
  less the users covered so far, counted (``"bitsets"``).

With altitude levels there is one counter per level (``level``): it reads the coverage of that
level (``world.coverages[level]``, whose radius is that level's).

With several UAVs each UAV's map can leave out the users its teammates will cover in slot s from
where they stand (:meth:`DemandCounter.excluded`): a user covered from several UAVs' current nodes
is *claimed* by the lowest-indexed of them, and UAV i's map drops the users claimed by others.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence

import numpy as np

from ..lattice import Lattice
from ..sim.bitsets import bools_of
from ..sim.state import WorldState

__all__ = ["DemandCounter", "bit_indices", "node_pairs"]


@functools.lru_cache(maxsize=16)
def _box_offsets(m: int) -> tuple[np.ndarray, np.ndarray]:
    off = np.arange(-m, m + 2)
    ox, oy = np.meshgrid(off, off, indexing="ij")
    return ox.ravel(), oy.ravel()


def node_pairs(
    lattice: Lattice, x: np.ndarray, y: np.ndarray, radius: float
) -> tuple[np.ndarray, np.ndarray]:
    """``(rows, nodes)``: every (user, grid node) pair within ``radius``, users given as coordinate
    arrays ``x``, ``y`` (metres, one entry per user; ``rows`` index them), sorted by row.

    Only the nodes of each user's bounding box of half-side ``radius`` are tested (a node within R
    always lies in it), with :func:`uavmulti.sim.coverage.coverage`'s float operations.
    """
    half, n = lattice.half, lattice.n
    ox, oy = _box_offsets(int(np.ceil(radius / half)))
    cx = np.floor(x / half).astype(np.int64)[:, None] + ox  # (N, C)
    cy = np.floor(y / half).astype(np.int64)[:, None] + oy
    dx = cx * half - x[:, None]
    dy = cy * half - y[:, None]
    dx *= dx
    dy *= dy
    dx += dy
    hit = dx <= radius * radius
    hit &= (cx >= 0) & (cx <= n) & (cy >= 0) & (cy <= n)
    rows, c = np.nonzero(hit)
    return rows, cx[rows, c] * (n + 1) + cy[rows, c]


def bit_indices(bits: int, n: int) -> np.ndarray:
    """Indices of the set bits of a bitset (users 0..n-1), ascending, as int64."""
    if bits.bit_count() <= 16:
        out = []
        while bits:
            low = bits & -bits
            out.append(low.bit_length() - 1)
            bits ^= low
        return np.array(out, dtype=np.int64)
    return np.flatnonzero(bools_of(bits, n))


class DemandCounter:
    """Demand counts of one episode (module docstring): :meth:`reset`, then :meth:`counts` per slot.

    ``counts(state)`` is valid for any later state of the episode reset last, however many slots
    were played in between (it works from ``state.tally.covered`` and ``state.t``).
    ``strategy`` says how the counts are kept: ``"static"``, ``"intervals"``, ``"scatter"`` or
    ``"bitsets"``. ``level``: the altitude level whose coverage (and ``radius``) it counts.
    """

    def __init__(self, lattice: Lattice, radius: float, level: int = 0) -> None:
        self.lattice = lattice
        self.radius = float(radius)
        self.level = int(level)
        self.n_nodes = lattice.n_nodes
        #: changes whenever :meth:`counts` may return different numbers (callers cache on it)
        self.version = 0
        self.strategy = "static"

    @staticmethod
    def slot_of(state: WorldState) -> int:
        """The slot the maps describe: the next one, t + 1; slot T at the end (t = T), where no
        next slot exists (the random walk is drawn for slots 0..T only)."""
        return min(state.t + 1, state.slots)

    def reset(self, state: WorldState) -> None:
        xy0 = state.xy0
        self.n_users = n = int(xy0.shape[0])
        self._removed = 0  # bitset: users already taken out of the counts
        self.version += 1
        nn = self.n_nodes
        cover = state.coverages[self.level]
        if state.track is not None or not cover.disk:  # tracks, LoS draws, buildings
            self.strategy = "bitsets"
            self._cover = cover
            self._full = (1 << n) - 1
            self._table = cover.nodes(range(nn), 0) if cover.static else None
            self._count = None  # static: the counts, kept until a user is covered
            return
        events = None
        if state.velocity is not None and state.jitter_cum is None:
            events = cover.events
        if cover.static:
            self.strategy = "static"
            x0, y0 = np.ascontiguousarray(xy0[:, 0]), np.ascontiguousarray(xy0[:, 1])
            rows, nodes = node_pairs(self.lattice, x0, y0, self.radius)
            self._pair_nodes = nodes
            self._starts = np.searchsorted(rows, np.arange(n + 1))  # user u: pairs starts[u]..
            self._count = np.bincount(nodes, minlength=nn).astype(np.int64)
        elif events is not None:
            self.strategy = "intervals"
            keys = list(events)
            runs = [run for node in keys for run in events[node]]
            first, last, bits = zip(*runs, strict=True) if runs else ((), (), ())
            u = np.fromiter(map(int.bit_length, bits), dtype=np.int64, count=len(bits)) - 1
            node = np.repeat(np.array(keys, dtype=np.int64), [len(events[q]) for q in keys])
            order = np.argsort(u, kind="stable")
            self._starts = np.searchsorted(u[order], np.arange(n + 1))
            self._run_node = node[order]
            self._run_first = np.array(first, dtype=np.int64)[order]
            self._run_last = np.array(last, dtype=np.int64)[order]
            slots = state.slots
            size = (slots + 2) * nn
            diff = np.bincount(self._run_first * nn + self._run_node, minlength=size)
            diff -= np.bincount((self._run_last + 1) * nn + self._run_node, minlength=size)
            self._diff = diff.reshape(slots + 2, nn)
            self._cur = self._diff[0].copy()  # the counts in slot self._s
            self._s = 0
        else:
            self.strategy = "scatter"
            v = state.velocity
            assert v is not None
            self._x0, self._y0 = np.ascontiguousarray(xy0[:, 0]), np.ascontiguousarray(xy0[:, 1])
            self._vx, self._vy = np.ascontiguousarray(v[:, 0]), np.ascontiguousarray(v[:, 1])
            jit = state.jitter_cum
            self._jx = None if jit is None else np.ascontiguousarray(jit[:, :, 0])
            self._jy = None if jit is None else np.ascontiguousarray(jit[:, :, 1])
            self._alive = np.arange(n)

    # ------------------------------------------------------------------ helpers
    def _span(self, users: np.ndarray) -> np.ndarray:
        """Indices of the pairs (static) or runs (intervals) of ``users``, concatenated in order."""
        st = self._starts
        first = st[users]
        length = st[users + 1] - first
        if users.size == 1:
            return np.arange(first[0], first[0] + length[0])
        ends = np.cumsum(length)
        return np.arange(int(ends[-1])) + np.repeat(first - ends + length, length)

    def _positions(self, users: np.ndarray, s: int) -> tuple[np.ndarray, np.ndarray]:
        """Scatter: coordinates of ``users`` in slot s (``users_at``'s arithmetic)."""
        x = self._x0[users] + s * self._vx[users]
        y = self._y0[users] + s * self._vy[users]
        if self._jx is not None:
            x = x + self._jx[s, users]
            y = y + self._jy[s, users]
        return x, y

    def _take_out(self, delta: int) -> None:
        """Remove the users of bitset ``delta`` (newly covered) from the running counts."""
        users = bit_indices(delta, self.n_users)
        if self.strategy == "bitsets":
            self._count = None
        elif self.strategy == "static":
            np.subtract.at(self._count, self._pair_nodes[self._span(users)], 1)
        elif self.strategy == "intervals":
            r = self._span(users)
            node, first, last = self._run_node[r], self._run_first[r], self._run_last[r]
            nn = self.n_nodes
            flat = self._diff.reshape(-1)
            np.subtract.at(flat, first * nn + node, 1)
            np.add.at(flat, (last + 1) * nn + node, 1)
            now = (first <= self._s) & (last >= self._s)
            np.subtract.at(self._cur, node[now], 1)
        else:
            full = (1 << self.n_users) - 1
            self._alive = bit_indices(full & ~(self._removed | delta), self.n_users)
        self._removed |= delta

    # ------------------------------------------------------------------ counts
    def counts(self, state: WorldState) -> np.ndarray:
        """(n_nodes,) int64 demand of every node in :meth:`slot_of` (users covered so far left
        out). May be this object's running array: read it before the next call, never write it."""
        delta = state.tally.covered & ~self._removed
        if delta:
            self._take_out(delta)
            self.version += 1
        if self.strategy == "static":
            return self._count
        s = self.slot_of(state)
        if self.strategy == "bitsets":
            return self._bitset_counts(s)
        if self.strategy == "intervals":
            if s != self._s:
                self.version += 1
                if s < self._s:  # an earlier slot: add the runs up again
                    self._cur = self._diff[: s + 1].sum(axis=0)
                    self._s = s
                while self._s < s:
                    self._s += 1
                    self._cur += self._diff[self._s]
            return self._cur
        self.version += 1
        x, y = self._positions(self._alive, s)
        _, nodes = node_pairs(self.lattice, x, y, self.radius)
        return np.bincount(nodes, minlength=self.n_nodes)

    def _slot_table(self, s: int) -> list[int]:
        """Bitsets: every node's coverage bitset in slot s (the episode's one table if static)."""
        if self._table is not None:
            return self._table
        return self._cover.nodes(range(self.n_nodes), s)

    def _bitset_counts(self, s: int) -> np.ndarray:
        """Bitsets: the per-node count of the users not covered so far in slot s."""
        if self._count is not None:  # static table, no user covered since the last count
            return self._count
        alive = self._full & ~self._removed
        table = self._slot_table(s)
        out = np.fromiter(
            ((b & alive).bit_count() for b in table), dtype=np.int64, count=self.n_nodes
        )
        if self._table is not None:
            self._count = out
        else:
            self.version += 1  # another slot's table: callers may not reuse their maps
        return out

    def counts_of(self, groups: Sequence[np.ndarray], state: WorldState) -> np.ndarray:
        """(G, n_nodes) int64: row g the demand of the users ``groups[g]`` (user indices) alone in
        :meth:`slot_of`."""
        nn, g = self.n_nodes, len(groups)
        if self.strategy == "bitsets":
            table = self._slot_table(self.slot_of(state))
            out = np.zeros((g, nn), dtype=np.int64)
            for row, users in zip(out, groups, strict=True):
                mask = 0
                for u in users.tolist():
                    mask |= 1 << u
                row[:] = np.fromiter(((b & mask).bit_count() for b in table), np.int64, count=nn)
            return out
        users = np.concatenate(groups) if g > 1 else groups[0]
        label = np.repeat(np.arange(g) * nn, [len(x) for x in groups])
        if self.strategy == "static":
            r = self._span(users)
            label = np.repeat(label, self._starts[users + 1] - self._starts[users])
            flat = label + self._pair_nodes[r]
        else:
            s = self.slot_of(state)
            if self.strategy == "intervals":
                r = self._span(users)
                label = np.repeat(label, self._starts[users + 1] - self._starts[users])
                now = (self._run_first[r] <= s) & (self._run_last[r] >= s)
                flat = label[now] + self._run_node[r][now]
            else:
                x, y = self._positions(users, s)
                rows, nodes = node_pairs(self.lattice, x, y, self.radius)
                flat = label[rows] + nodes
        return np.bincount(flat, minlength=g * nn).reshape(g, nn)

    @staticmethod
    def excluded(
        state: WorldState,
        nodes: Sequence[int],
        s: int,
        near: Sequence[Sequence[int]] | None = None,
    ) -> list[int]:
        """Per UAV the bitset of uncovered users its teammates claim in slot s from ``nodes``
        (their current nodes): covered from another UAV's node, and the lowest-indexed UAV
        covering the user is not this one. ``near[i]`` (ascending UAV indices, i among them)
        restricts UAV i's claims to those UAVs: exact for every user that only they can cover.
        Each UAV covers at its own altitude level (``state.level``)."""
        alive = ~state.tally.covered
        covers = state.coverages
        if len(covers) == 1:
            raw = state.coverage.nodes(list(nodes), s)
        else:
            raw = [covers[lv].nodes([q], s)[0] for q, lv in zip(nodes, state.level, strict=True)]
        cov = [c & alive for c in raw]
        if near is None:
            claimed = 0
            own = []
            for c in cov:
                own.append(c & ~claimed)
                claimed |= c
            return [claimed & ~o for o in own]
        out = []
        for i, group in enumerate(near):
            claimed = mine = 0
            for j in group:
                if j == i:
                    mine = cov[j] & ~claimed
                claimed |= cov[j]
            out.append(claimed & ~mine)
        return out
