"""Coverage: which users a UAV at a hover point covers, as pure functions over arrays.

A user is covered in a slot when its horizontal (Euclidean, ground-plane) distance to a UAV's
hover point is at most the coverage radius. The radius is one number (the disk model, and the
air-to-ground channel with its mean path loss: the ground radius of the UAV's altitude), or one
number per user and slot (the channel with a line-of-sight draw per user and slot: each user's
own effective radius, ``docs/model.md``). Among buildings (``area.buildings``) coverage is no
disk: :mod:`uavmulti.sim.shading` builds the tables by ray casting, and an
:class:`EpisodeCoverage` with a ``shade`` asks it wherever a disk would be tested.
:func:`coverage` is the definition of the disk; the tables
(:mod:`uavmulti.sim.tables`: every grid node at once for one slot's users) and the runs of
:mod:`uavmulti.sim.motion_events` (users moving on straight lines) compute the same float
comparison, and :class:`EpisodeCoverage` answers "which users does node p cover in
slot t" for one episode from whichever of them applies.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from ..lattice import Lattice, node_id
from .bitsets import bits_of
from .motion_events import moving_coverage_events, node_timeline
from .shading import ShadeLevel
from .tables import coverage_table, coverage_tables, grid_floats, row_bits
from .users import users_at

__all__ = [
    "EpisodeCoverage",
    "coverage",
    "coverage_table",
    "coverage_tables",
    "moving_coverage_events",
    "node_timeline",
]


def coverage(uav_xy: np.ndarray, user_xy: np.ndarray, radius: float | np.ndarray) -> np.ndarray:
    """(..., K, 2) UAV positions and (N, 2) users -> (..., K, N) bool: distance ≤ radius.

    ``radius``: one radius, or one per user ((N,) array: user n is compared with its own;
    NaN compares false, covered nowhere)."""
    d = uav_xy[..., :, None, :] - user_xy
    return (d[..., 0] * d[..., 0] + d[..., 1] * d[..., 1]) <= radius * radius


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
      per slot. A node that no user comes within the largest radius (plus 1 m) of, in x and
      in y, in any slot of the episode covers nobody and is answered without a test; the
      other nodes asked for are tested with :func:`coverage`'s comparison and kept;
      once a slot has been asked for more than an eighth of the grid (or by
      :meth:`slot_table`), its whole table is built (:func:`coverage_table` on that slot's
      users and radii) and kept instead.
    - A slot outside 0..T: :func:`coverage` on the users of that slot (for tracks and
      stationary users, slot T's memo: they stay where they are after T).
    - Among buildings (``shade``, :class:`~uavmulti.sim.shading.ShadeLevel`; ``radius`` is then
      R_LoS): stationary users get the one table from the caller (every level at once,
      :meth:`~uavmulti.sim.shading.BuildingShade.tables`); moving users, drifting ones too, are
      answered slot by slot as above, every test and table by the shade's rule.

    Every path gives the same bitsets (the same float comparison).

    ``table``: the stationary users' table when the caller has it already (one set of users
    at several altitudes: :func:`coverage_tables`). Built once per episode; the tables are
    never edited, and the timelines and per-slot tables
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
        "_near",
        "_n1",
        "_n_nodes",
        "_lines",
        "_zero",
        "shade",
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
        table: list[int] | None = None,
        shade: ShadeLevel | None = None,
    ) -> None:
        self.lattice, self.radius, self.slots = lattice, radius, slots
        self.xy0, self.velocity, self.jitter_cum = xy0, velocity, jitter_cum
        #: users on tracks: (T+1, N, 2) positions per slot, else None
        self.track = track
        #: per-user radii: (T+1, N) metres per slot, else None (``radius`` for everyone)
        self.radii = radii
        #: buildings: the level's coverage among them (tables built by it; ``radius`` is its
        #: R_LoS, the farthest a user is covered), else None
        self.shade = shade
        #: stationary users: the coverage bitset of every grid node (node order), else None
        self.table: list[int] | None = None
        #: moving users without jitter: per node its (first, last, bit) intervals, else None
        self.events: dict[int, list[tuple[int, int, int]]] | None = None
        if cached and track is None and radii is None and jitter_cum is None:
            if velocity is None:  # ``table``: this one, computed by the caller
                self.table = self._table_of(xy0, radius) if table is None else table
            elif shade is None:  # users on lines: intervals (among buildings: per slot instead)
                self.events = moving_coverage_events(lattice, xy0, velocity, slots, radius)
        #: tracks, per-user radii, a random walk: answered slot by slot, with a memo per slot
        self._per_slot = cached and self.table is None and self.events is None
        self._r2 = None if radii is None else radii * radii  # coverage()'s radius * radius
        self._tables: dict[int, list[int]] = {}  # per slot: the whole table
        self._found: dict[int, dict[int, int]] = {}  # per slot: nodes tested one by one
        self._cols: tuple[np.ndarray, np.ndarray] | None = None  # users' x, y per slot
        self._grid = grid_floats(lattice) if self._per_slot else None
        self._near: tuple[list[int], list[int]] | None = None  # users near each grid column, row
        self._n1, self._n_nodes = lattice.n + 1, lattice.n_nodes
        self._lines: dict[int, list[int]] = {}
        self._zero = [0] * (slots + 1)

    def _table_of(self, users: np.ndarray, radius: float | np.ndarray) -> list[int]:
        """The coverage table of users ``users`` (N, 2): the disk of ``radius``, or the
        buildings' rule (:mod:`uavmulti.sim.shading`)."""
        shade = self.shade
        return coverage_table(self.lattice, users, radius) if shade is None else shade.table(users)

    def _bits_at(self, uav_xy: np.ndarray, t: int) -> list[int]:
        """Coverage bitsets of UAVs at ground points ``uav_xy`` (K, 2), metres, in slot t."""
        users = self.users_at(t)
        shade = self.shade
        if shade is not None:
            return shade.bits(uav_xy, users)
        return bits_of(coverage(uav_xy, users, self.radius_at(t)))

    @property
    def disk(self) -> bool:
        """True when a node covers exactly the users within ``radius`` of it (no per-user radii,
        no buildings)."""
        return self.radii is None and self.shade is None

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
            shade=self.shade,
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
            tab = self._tables[s] = self._table_of(self.users_at(s), self.radius_at(s))
        return tab

    def nodes(self, nodes: Sequence[int], t: int) -> list[int]:
        """Coverage bitsets of the grid nodes ``nodes`` in slot t."""
        table = self.table
        if table is not None:
            return [table[p] for p in nodes]
        if self._per_slot and 0 <= t <= self.slots:
            if len(nodes) == 1:  # the env's step with one UAV: most nodes have nobody near
                xb, yb = self._near or self._near_users()
                ix, iy = divmod(nodes[0], self._n1)
                if not xb[ix] & yb[iy]:
                    return [0]
            tab = self._tables.get(t)
            if tab is None:
                return self._few(nodes, t)
            return [tab[p] for p in nodes]
        if self.events is not None and 0 <= t <= self.slots:
            lines = self._lines
            out = []
            for p in nodes:
                line = lines.get(p)
                if line is None:
                    line = self.timeline(p)
                out.append(line[t])
            return out
        if self._per_slot:  # a slot outside 0..T
            s = self._memo_slot(t)
            if s is not None:
                tab = self._tables.get(s)
                if tab is None:
                    return self._few(nodes, s)
                return [tab[p] for p in nodes]
        n1 = self._n1
        h = np.array([divmod(p, n1) for p in nodes], dtype=np.float64).reshape(-1, 2)
        return self._bits_at(h * self.lattice.half, t)

    def _few(self, nodes: Sequence[int], s: int) -> list[int]:
        """Per-slot mode, slot s without its table: the nodes not tested yet in this slot are
        tested directly (and kept); once more than an eighth of the grid is asked for, the
        slot's whole table is built instead. A node that no user comes near in the whole
        episode (:meth:`_near_users`) covers nobody, without a test."""
        xb, yb = self._near or self._near_users()
        n1 = self._n1
        found = self._found.get(s)
        if found is None:
            found = self._found[s] = {}
        if len(nodes) == 1:  # the env's step: one UAV, one node
            p = nodes[0]
            ix, iy = divmod(p, n1)
            if not xb[ix] & yb[iy]:
                return [0]
            bits = found.get(p)
            if bits is None:
                if 8 * (len(found) + 1) > self._n_nodes:
                    return [self.slot_table(s)[p]]
                bits = found[p] = self._direct([p], s)[0]
            return [bits]
        out: list[int | None] = []
        missing = []
        for p in nodes:
            bits = found.get(p)
            if bits is None:
                ix, iy = divmod(p, n1)
                if xb[ix] & yb[iy]:
                    missing.append(p)
                else:
                    bits = 0
            out.append(bits)
        if not missing:
            return out  # type: ignore[return-value]
        if 8 * (len(found) + len(missing)) > self._n_nodes:
            tab = self.slot_table(s)
            return [tab[p] for p in nodes]
        if len(missing) > 1:
            missing = list(dict.fromkeys(missing))
        found.update(zip(missing, self._direct(missing, s), strict=True))
        return [found[p] if bits is None else bits for p, bits in zip(nodes, out, strict=True)]

    def _near_users(self) -> tuple[list[int], list[int]]:
        """Per grid column x and per grid row y, the bitset of the users whose positions over
        the episode (slots 0..T) come within the largest radius plus 1 m of that column (row) in
        x (y). A user outside column x's set or row y's set is farther than the radius from node
        (x, y) in every slot, so node (x, y) covers ``xb[x] & yb[y]`` at most; the 1 m margin
        is far above the rounding of the comparison."""
        lat = self.lattice
        xs, ys = self._cols or self._columns()
        radii = self.radii
        r = float(self.radius if radii is None else np.fmax.reduce(radii, axis=None, initial=-1.0))
        if not r >= 0.0 or xs.shape[1] == 0:  # nobody covered anywhere (NaN radii, no users)
            self._near = ([0] * (lat.n + 1), [0] * (lat.n + 1))
            return self._near
        if self.track is None and self.velocity is None:  # stationary users
            lo = hi = self.xy0
        elif self.track is not None:
            lo, hi = self.track.min(axis=0), self.track.max(axis=0)  # (N, 2)
        else:
            lo = np.stack([xs.min(axis=0), ys.min(axis=0)], axis=1)
            hi = np.stack([xs.max(axis=0), ys.max(axis=0)], axis=1)
        g = (np.arange(lat.n + 1, dtype=np.float64) * lat.half)[:, None, None]  # node coordinates
        pad = r + 1.0
        near = (g >= lo - pad) & (g <= hi + pad)  # (n+1, N, 2): column (x), row (y)
        bits = row_bits(near.transpose(2, 0, 1).reshape(2 * (lat.n + 1), -1))
        self._near = (bits[: lat.n + 1], bits[lat.n + 1 :])
        return self._near

    def _columns(self) -> tuple[np.ndarray, np.ndarray]:
        """The users' x and y in every slot 0..T, (T+1, N) each: ``users_at(t)``'s values."""
        if self._cols is None:
            T, xy0 = self.slots, self.xy0
            if self.track is not None:  # rows contiguous (a Gauss–Markov track already is)
                x, y = self.track[:, :, 0], self.track[:, :, 1]
                if x.strides[1] != x.itemsize:
                    x, y = np.ascontiguousarray(x), np.ascontiguousarray(y)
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
        if self.shade is not None:
            gx, gy = self._grid  # type: ignore[misc]
            at = np.array([[gx[p], gy[p]] for p in nodes], dtype=np.float64)
            return self.shade.bits(at, np.stack([ux, uy], axis=1))
        r2 = self._r2
        lim = self.radius * self.radius if r2 is None else r2[s]
        gx, gy = self._grid  # type: ignore[misc]
        if len(nodes) == 1:
            p = nodes[0]
            dx = gx[p] - ux
            dy = gy[p] - uy
            dx *= dx
            dy *= dy
            dx += dy
            return [int.from_bytes(np.packbits(dx <= lim, bitorder="little").tobytes(), "little")]
        dx = np.array([gx[p] for p in nodes])[:, None] - ux  # (k, N); faster than ax[nodes]
        dy = np.array([gy[p] for p in nodes])[:, None] - uy
        dx *= dx
        dy *= dy
        dx += dy
        return row_bits(dx <= lim)

    def points(self, pos: Sequence[tuple[int, int]], t: int) -> list[int]:
        """Coverage bitsets of hover points ``pos`` (half-cell coordinates, any, even outside the
        grid) in slot t."""
        n = self.lattice.n
        if all(0 <= x <= n and 0 <= y <= n for x, y in pos):
            return self.nodes([node_id(x, y, n) for x, y in pos], t)
        xy = np.array(pos, dtype=np.float64).reshape(-1, 2) * self.lattice.half
        return self._bits_at(xy, t)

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
