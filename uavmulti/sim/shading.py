"""Coverage among buildings (``area.buildings``): the line of sight by ray casting, as tables.

With buildings a UAV at altitude level ℓ (altitude ``h``) over grid node p covers user u when

    r ≤ R_NLoS(ℓ)   or   (r ≤ R_LoS(ℓ) and no building blocks the segment u → (p, h))

``r`` the horizontal distance (:func:`uavmulti.sim.coverage.coverage`'s float comparison, against
R²), ``R_LoS`` / ``R_NLoS`` where the LoS / NLoS path loss reaches the threshold
(``Scenario.los_radii``), and the blocking rule that of :mod:`uavmulti.scenario.raycast`. So
users with a line of sight get the LoS path loss, blocked ones the NLoS loss, exactly the rule
of ``los: random`` with the draw replaced by the geometry.

Only the pairs with ``R_NLoS < r ≤ R_LoS`` are ray cast, and for each only the buildings that
can reach it: a building of height H blocks the segment, if at all, within its first fraction
``t = (H − z_u) / (h − z_u)`` from the user, so a user's candidates are the buildings whose box
lies within ``t_max·R_LoS`` of it (``t_max`` that of the tallest building), and a pair's those
whose box meets the box of its own first fraction (widened by a metre; the culling only skips
work, the exact test of :func:`~uavmulti.scenario.raycast.blocked_pairs` decides). The same
pairs give the same answers whichever path asks (a whole table, a few nodes, a SINR slot).

:class:`BuildingShade` holds a scenario's buildings and levels; :meth:`BuildingShade.level`
gives the object an :class:`~uavmulti.sim.coverage.EpisodeCoverage` of one level builds its
tables with (stationary users: once per episode, every hover point and level at once; moving
users: per slot, when asked for).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..lattice import Lattice
from ..scenario import Scenario
from ..scenario.raycast import Footprints, blocked_pairs, reach_fraction
from .bitsets import bits_of
from .tables import fill_table, grid_xy, near_pairs

__all__ = ["BuildingShade", "ShadeLevel"]

#: Metres added around every box of the culling (far above rounding; the exact test decides).
_PAD = 1.0
#: The most entries of one temporary array (a users × buildings candidate matrix, a chunk of
#: links × candidate buildings × edges).
_CELLS = 1 << 22


def _candidates(
    fp: Footprints, ux: np.ndarray, uy: np.ndarray, reach: float
) -> tuple[np.ndarray, np.ndarray]:
    """Per user, the buildings whose box lies within ``reach`` (plus the pad) of it, as CSR:
    ``(starts (N+1,), buildings)``."""
    n, b = len(ux), len(fp)
    x0, y0, x1, y1 = fp.boxes
    r = reach + _PAD
    rows: list[np.ndarray] = []
    cols: list[np.ndarray] = []
    step = max(1, _CELLS // max(b, 1))
    for lo in range(0, n, step):
        x = ux[lo : lo + step, None]
        y = uy[lo : lo + step, None]
        near = (x0 <= x + r) & (x1 >= x - r) & (y0 <= y + r) & (y1 >= y - r)
        i, j = np.nonzero(near)
        rows.append(i + lo)
        cols.append(j)
    users = np.concatenate(rows) if rows else np.zeros(0, dtype=np.int64)
    blds = np.concatenate(cols) if cols else np.zeros(0, dtype=np.int64)
    return np.searchsorted(users, np.arange(n + 1)), blds


def blocked_links(
    fp: Footprints,
    ux: np.ndarray,
    uy: np.ndarray,
    users: np.ndarray,
    px: np.ndarray,
    py: np.ndarray,
    h: float,
    reach: float,
) -> np.ndarray:
    """(P,) bool: whether a building blocks the link between user ``users[i]`` (at
    ``ux[users[i]], uy[users[i]]``) and the UAV at ``(px[i], py[i])``, altitude ``h``, for links
    of ground length at most ``reach`` (module docstring: the culling, then the exact test).
    Links are taken in chunks so that no temporary array exceeds :data:`_CELLS` entries."""
    p = len(users)
    out = np.zeros(p, dtype=bool)
    t_max = float(reach_fraction(np.float64(fp.tallest), h))
    if p == 0 or len(fp) == 0 or t_max < 0.0:
        return out
    step = max(1, _CELLS // (len(fp) * fp.edges[0].shape[1]))
    for lo in range(0, p, step):
        sl = slice(lo, lo + step)
        links = (users[sl], px[sl], py[sl])
        out[sl] = _blocked_chunk(fp, (ux, uy), links, h, t_max * reach)
    return out


def _blocked_chunk(
    fp: Footprints,
    users_xy: tuple[np.ndarray, np.ndarray],
    links: tuple[np.ndarray, np.ndarray, np.ndarray],
    h: float,
    reach: float,
) -> np.ndarray:
    """:func:`blocked_links` of one chunk of links ``(users, px, py)``; ``users_xy``: every
    user's x and y; ``reach``: the farthest from its user a blocking building can lie (the
    tallest building's fraction of the longest link)."""
    (ux, uy), (users, px, py) = users_xy, links
    p = len(users)
    uniq, inv = np.unique(users, return_inverse=True)
    starts, blds = _candidates(fp, ux[uniq], uy[uniq], reach)
    first = starts[inv]
    count = starts[inv + 1] - first
    total = int(count.sum())
    if total == 0:
        return np.zeros(p, dtype=bool)
    rows = np.repeat(np.arange(p), count)
    b = blds[np.repeat(first - (np.cumsum(count) - count), count) + np.arange(total)]
    u = users[rows]
    ax, ay, qx, qy = ux[u], uy[u], px[rows], py[rows]
    t = np.maximum(reach_fraction(fp.heights[b], h), 0.0)
    ex = ax + t * (qx - ax)
    ey = ay + t * (qy - ay)
    x0, y0, x1, y1 = fp.boxes
    keep = np.minimum(ax, ex) <= x1[b] + _PAD
    keep &= np.maximum(ax, ex) >= x0[b] - _PAD
    keep &= np.minimum(ay, ey) <= y1[b] + _PAD
    keep &= np.maximum(ay, ey) >= y0[b] - _PAD
    keep = np.flatnonzero(keep)
    rows, b = rows[keep], b[keep]
    hit = blocked_pairs(fp, b, ax[keep], ay[keep], qx[keep], qy[keep], h)
    return np.bincount(rows[hit], minlength=p) > 0


@dataclass(frozen=True, eq=False)
class ShadeLevel:
    """One altitude level's coverage among buildings (module docstring), for
    :class:`~uavmulti.sim.coverage.EpisodeCoverage`."""

    lattice: Lattice
    fp: Footprints
    altitude: float
    r_los: float
    r_nlos: float

    def covered(
        self,
        d2: np.ndarray,
        ux: np.ndarray,
        uy: np.ndarray,
        users: np.ndarray,
        px: np.ndarray,
        py: np.ndarray,
    ) -> np.ndarray:
        """(P,) bool for pairs (user ``users[i]`` at ``ux, uy``, the UAV at ``px[i], py[i]``) at
        squared ground distance ``d2`` (all within R_LoS²)."""
        out = d2 <= self.r_nlos * self.r_nlos
        far = np.flatnonzero(~out)
        blocked = blocked_links(
            self.fp, ux, uy, users[far], px[far], py[far], self.altitude, self.r_los
        )
        out[far] = ~blocked
        return out

    def table(self, user_xy: np.ndarray) -> list[int]:
        """The coverage bitset of every grid node (node order) for users ``user_xy`` (N, 2)."""
        return self._table(user_xy, *near_pairs(self.lattice, user_xy, self.r_los))

    def _table(
        self, user_xy: np.ndarray, users: np.ndarray, nodes: np.ndarray, d2: np.ndarray
    ) -> list[int]:
        within = d2 <= self.r_los * self.r_los
        if not within.all():
            users, nodes, d2 = users[within], nodes[within], d2[within]
        gx, gy = grid_xy(self.lattice)
        ux, uy = np.ascontiguousarray(user_xy[:, 0]), np.ascontiguousarray(user_xy[:, 1])
        ok = self.covered(d2, ux, uy, users, gx[nodes, 0], gy[nodes, 0])
        table = [0] * self.lattice.n_nodes
        fill_table(table, users[ok], nodes[ok], int(user_xy.shape[0]))
        return table

    def bits(self, uav_xy: np.ndarray, user_xy: np.ndarray) -> list[int]:
        """The coverage bitsets of UAVs at ground points ``uav_xy`` (K, 2), metres, for users
        ``user_xy`` (N, 2)."""
        uav_xy = np.asarray(uav_xy, dtype=np.float64).reshape(-1, 2)
        d = uav_xy[:, None, :] - user_xy  # coverage()'s (uav − user), squared and summed
        d2 = d[..., 0] * d[..., 0] + d[..., 1] * d[..., 1]
        k, users = np.nonzero(d2 <= self.r_los * self.r_los)
        ux, uy = np.ascontiguousarray(user_xy[:, 0]), np.ascontiguousarray(user_xy[:, 1])
        ok = self.covered(d2[k, users], ux, uy, users, uav_xy[k, 0], uav_xy[k, 1])
        mask = np.zeros(d2.shape, dtype=bool)
        mask[k[ok], users[ok]] = True
        return bits_of(mask)


@dataclass(frozen=True, eq=False)
class BuildingShade:
    """A scenario's buildings on its lattice, one :class:`ShadeLevel` per altitude level."""

    levels: tuple[ShadeLevel, ...]

    @classmethod
    def of(cls, scenario: Scenario, lattice: Lattice) -> BuildingShade | None:
        """The shade of a scenario with ``area.buildings``; None without."""
        fp, radii = scenario.buildings, scenario.los_radii
        if fp is None or radii is None:
            return None
        alts = scenario.altitude_levels
        return cls(
            tuple(
                ShadeLevel(lattice, fp, h, r_los, r_nlos)
                for h, (r_los, r_nlos) in zip(alts, radii, strict=True)
            )
        )

    def level(self, lv: int) -> ShadeLevel:
        return self.levels[lv]

    def tables(self, user_xy: np.ndarray) -> list[list[int]]:
        """:meth:`ShadeLevel.table` at every level, from one set of candidate pairs."""
        lat = self.levels[0].lattice
        pairs = near_pairs(lat, user_xy, max(s.r_los for s in self.levels))
        return [s._table(user_xy, *pairs) for s in self.levels]

    def los(
        self, uav_xy: np.ndarray, uav_h: Sequence[float] | np.ndarray, user_xy: np.ndarray
    ) -> np.ndarray:
        """(K, M) bool: whether UAV k (ground point ``uav_xy[k]``, altitude ``uav_h[k]``) has a
        line of sight to user m (for the SINR's path losses: every pair, at any distance)."""
        k, m = len(uav_xy), len(user_xy)
        out = np.ones((k, m), dtype=bool)
        if m == 0:
            return out
        ux, uy = np.ascontiguousarray(user_xy[:, 0]), np.ascontiguousarray(user_xy[:, 1])
        fp = self.levels[0].fp
        heights = np.asarray(uav_h, dtype=np.float64)
        for h in np.unique(heights).tolist():  # the UAVs at one altitude in one call
            ks = np.flatnonzero(heights == h)
            px = np.repeat(uav_xy[ks, 0], m)
            py = np.repeat(uav_xy[ks, 1], m)
            users = np.tile(np.arange(m), len(ks))
            dx, dy = px - ux[users], py - uy[users]
            reach = float(np.sqrt((dx * dx + dy * dy).max()))
            blocked = blocked_links(fp, ux, uy, users, px, py, h, reach)
            out[ks] = ~blocked.reshape(len(ks), m)
        return out
