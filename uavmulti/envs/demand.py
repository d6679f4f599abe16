"""The ``demand`` observation: an *informed* observation that shows each UAV where the users
nobody has served yet will be in the next slot.

``observation.mode: demand``. Unlike ``paper``, ``team`` and ``map`` (which know only what the
team has served), this mode reads privileged knowledge, the same that the greedy baselines and
the oracle use: the users' positions in the next slot (their straight-line motion *and* the
episode's random walk, both drawn at reset) and who has been covered so far. Reports must say
that a DQN trained on it is *informed*.

**Demand map.** ``d(p)``, for every node p of the (n+1)×(n+1) half-cell grid (valid hover points
and nodes of the other parity alike): the number of users not covered so far that lie within
the coverage radius of p in slot s = t + 1 (slot T in the final observation, which has no next
slot); kept by :class:`uavmulti.envs.demand_counts.DemandCounter` with the coverage test of
:func:`uavmulti.sim.coverage.coverage`.

**Teammates' users.** With several UAVs, UAV i's demand *window* leaves out the users its
teammates claim: users a teammate would cover in slot s from where it stands now, when the
lowest-indexed UAV covering them is not i (users i itself covers from its node stay). So two
UAVs side by side do not both see the same users, and the lower index keeps them. The block grid
and the max scalar show the team-wide map: a claim lasts one slot (the claimed users are covered
next slot if the teammate stays), so it matters close by. ``exclude_teammates=False`` shows the
team-wide map in the window too.

**Layout** (egocentric, multi-scale; a flat float32 ``Box`` an MLP takes). ``W = 5``, ``S = 5``,
B = the smallest odd number with B·S ≥ 2n + 1. Windows hold the (2W+1)² nodes at offsets −W..W
from the UAV's node (±250 m on the paper's lattice), row-major (x offset, then y offset); blocks
are B×B squares of S×S nodes (250 m) centred on the UAV, covering the whole grid from any node,
row-major; nodes outside the grid count 0. Index ranges for the paper's lattice (n = 20, B = 9,
734 floats; :func:`demand_layout` gives them for any n):

==========  ===================================================================  ========
index       content                                                              range
==========  ===================================================================  ========
0–120       demand window, ``min(d/10, 10)`` (teammates' claimed users left out)  [0, 10]
121–201     demand block sums (of the clipped node values, team-wide)            [0, 250]
202–282     demand block maxima                                                  [0, 10]
283–403     teammates window: OTHER UAVs at each node, ``min(count, 4)``          [0, 4]
404–484     teammates block sums (of the clipped counts)                         [0, 100]
485–605     inside window: 1 for nodes inside the area (and outside no-fly zones) {0, 1}
606–726     visited window: 1 where any UAV hovered in a slot so far             {0, 1}
727–732     remaining slots / T; ``min(remaining slots, 100) / 100``; x / L;      [0, 1]
            y / L; uncovered users / N; max of the team-wide demand map          [0, 10]
733         rank at the node: lower-indexed UAVs on this UAV's node, ``min(r, 4)/4``  [0, 1]
==========  ===================================================================  ========

The rank tells UAVs that stand on one node apart (without it UAVs started together see the same
vector and, under one shared network, stay together for good); it is 0 for one UAV.

**Bounds and exactness.** A node's count is clipped at 100 users (beyond any bundled scenario)
and every demand value is an integer sum or maximum of clipped counts times 0.1, rounded once to
float32 (a window value ``float32(min(d, 100) · 0.1)``, a block sum ``float32(Σ min(d, 100) ·
0.1)``), so the figures do not depend on how they were added up. Teammate counts are clipped at
4. Every value lies in the space's bounds whatever N and K are.

**Altitude levels** (``uavs.altitudes``, A ≥ 2 levels). A UAV's demand is what it would cover at
its *current* level: one map per level (the coverage of that level, ``world.coverages[level]``),
and each UAV's window, blocks and max scalar show its own level's map (teammates' claims are
users a teammate covers at *its* level). Two parts follow the scalars, before the rank (the
indices up to 732 keep their meaning): ``team_altitude_window`` ((2W+1)² floats), per node the highest normalised
altitude (h / max(altitudes), :mod:`uavmulti.envs.altitudes`; 0: no other UAV there) of the
OTHER UAVs there, in [0, 1]; and ``altitude_scalars``: this UAV's normalised altitude, then the
demand at its own node one level up and one level down (``min(d/10, 10)`` of the team-wide map
of that level; 0 at the top / bottom), the cheap hint of what climbing or descending would gain.
Coverage follows the channel (a random line of sight per user and slot, users on tracks): the
counts are read from the episode's coverage tables (:mod:`uavmulti.envs.demand_counts`). A
capacity is not applied: the demand counts users a UAV would *cover*, not the ones it would
serve.

**What the shape depends on.** The lattice (n) and ``uavs.energy`` (one entry ``battery``
after the rank: this UAV's battery fraction left, :mod:`uavmulti.envs.observations`): not K
(teammates are a map, not a slot per UAV), not T (remaining slots as a fraction and as a capped
count), not N (absolute counts, clipped). A model trained on one scenario runs on any other with the same lattice, for any team
size. All UAVs share one space object.

**Arrays.** Each slot builds a fresh read-only (K, F) array; later slots never touch it.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np
from gymnasium import spaces

from ..lattice import Lattice
from ..scenario import Scenario
from ..sim.state import WorldState
from .altitudes import EnergyView, altitude_fractions
from .demand_counts import DemandCounter, bit_indices
from .demand_grid import (
    BLOCK,
    WINDOW,
    block_groups,
    index_tables,
    inside_table,
    n_blocks,
    offset_lists,
    offset_tables,
)

__all__ = ["ALTITUDE_SCALARS", "DemandObservation", "demand_layout"]

#: A node's count is clipped at ``USER_CAP`` users; demand values are counts times ``SCALE``.
USER_CAP = 100
SCALE = 0.1
DEMAND_CAP = USER_CAP * SCALE
_SCALE = np.float64(SCALE)  # float64 products, rounded once to float32 when stored
#: Teammates per node are clipped at this count.
TEAM_CAP = 4
#: The absolute remaining-energy scalar is ``min(T − t, HORIZON) / HORIZON``.
HORIZON = 100.0
SCALARS = ("remaining", "remaining_abs", "x", "y", "uncovered", "max_demand")


#: The scalars after ``team_altitude_window`` with altitude levels.
ALTITUDE_SCALARS = ("altitude", "demand_up", "demand_down")


def demand_layout(n: int, levels: bool = False, energy: bool = False) -> dict[str, slice]:
    """The named index ranges of the vector for a lattice with largest half-cell coordinate n
    (``levels``: with the altitude parts of a scenario with altitude levels; ``energy``: with
    the battery entry of ``uavs.energy``)."""
    w2, b2 = (2 * WINDOW + 1) ** 2, n_blocks(n) ** 2
    sizes = [
        ("demand_window", w2),
        ("demand_block_sum", b2),
        ("demand_block_max", b2),
        ("team_window", w2),
        ("team_block_sum", b2),
        ("inside_window", w2),
        ("visited_window", w2),
        ("scalars", len(SCALARS)),
    ]
    if levels:
        sizes += [("team_altitude_window", w2), ("altitude_scalars", len(ALTITUDE_SCALARS))]
    sizes.append(("team_rank", 1))
    sizes += [("battery", 1)] if energy else []
    out, i = {}, 0
    for name, size in sizes:
        out[name] = slice(i, i + size)
        i += size
    return out


class DemandObservation:
    """The ``demand`` mode (module docstring): ``Box(0, high, (F,), float32)``, F = 733 on the
    paper's lattice. Implements the observation-mode interface of
    :class:`uavmulti.envs.observations.ObservationMode` (``name``, ``space``, ``reset``, ``step``).

    With one UAV, its demand part (window, block sums and maxima of the team-wide map) is cached
    per node until the counts change; with several, the parts are computed together each slot.
    """

    name: ClassVar[str] = "demand"

    def __init__(
        self,
        scenario: Scenario,
        n_uavs: int,
        lattice: Lattice,
        *,
        exclude_teammates: bool = True,
    ) -> None:
        self.scenario = scenario
        self.n_uavs = n_uavs
        self.lattice = lattice
        self.exclude_teammates = bool(exclude_teammates)
        self._n = n = lattice.n
        self.n_nodes = lattice.n_nodes
        #: the inside window per node: 0 outside the area and, with zones, on a no-fly node
        self._inside = inside_table(n, scenario.no_fly_nodes)
        #: normalised altitude per level, or None without altitude levels (no altitude parts)
        self._alt = altitude_fractions(scenario) or None
        self._energy = EnergyView(scenario)
        self._init_layout(n)
        lay = self.layout
        self._slices = {k: (v.start, v.stop) for k, v in lay.items()}
        self._scale_xy = lattice.half / lattice.side
        # one counter per altitude level (one without levels), each with that level's radius
        radii = scenario.radii if self._alt is not None else (scenario.coverage_radius,)
        reach_m = max(radii)
        if scenario.los_radii:  # a random line of sight covers up to the LoS radius
            reach_m = max(reach_m, *(r_los for r_los, _ in scenario.los_radii))
        m = int(np.ceil(reach_m / lattice.half))
        self._reach = WINDOW + 2 * m  # teammates farther away cannot change the window
        self._counters = [DemandCounter(lattice, r, level=lv) for lv, r in enumerate(radii)]
        self._counter = self._counters[0]
        self._visited = np.zeros(self.n_nodes + 1, dtype=np.float32)
        self._seen: set[int] = set()
        n_lv = len(radii)
        # per level: the counter's version the maps below were built for, the clipped counts
        # (a zero appended), the scaled ones, their maximum, the per-node demand parts
        self._version = [-1] * n_lv
        self._clipped: list[np.ndarray] = [np.zeros(0, dtype=np.float32)] * n_lv
        self._scaled: list[np.ndarray] = [np.zeros(0, dtype=np.float32)] * n_lv
        self._max = [0.0] * n_lv
        self._cache: list[dict[int, np.ndarray]] = [{} for _ in range(n_lv)]
        self._in0, self._vis0 = lay["inside_window"].start, lay["visited_window"].start
        self._sc0, self._sc1 = lay["scalars"].start, lay["scalars"].stop
        self._rank = lay["team_rank"].start

    def _init_layout(self, n: int) -> None:
        """Set ``layout``, ``n_features`` and ``space`` for largest half-cell coordinate n (and
        build the lattice's shared tables); a mode with another layout overrides this."""
        self.layout = lay = demand_layout(n, self._alt is not None, self._energy.on)
        self.n_features = max(v.stop for v in lay.values())
        high = np.ones(self.n_features, dtype=np.float32)
        high[lay["demand_window"]] = DEMAND_CAP
        high[lay["demand_block_sum"]] = BLOCK * BLOCK * DEMAND_CAP
        high[lay["demand_block_max"]] = DEMAND_CAP
        high[lay["team_window"]] = TEAM_CAP
        high[lay["team_block_sum"]] = BLOCK * BLOCK * TEAM_CAP
        high[lay["scalars"].stop - 1] = DEMAND_CAP
        if self._alt is not None:
            high[lay["altitude_scalars"].start + 1 : lay["altitude_scalars"].stop] = DEMAND_CAP
        self.space = spaces.Box(0.0, high, dtype=np.float32)
        index_tables(n)  # built once per lattice size; looked up, not stored (cheap copies)
        block_groups(n)
        self._de = lay["demand_block_max"].stop

    # ------------------------------------------------------------------ demand maps
    def _levels(self, state: WorldState) -> list[int]:
        """Each UAV's altitude level (all 0 without levels)."""
        return state.level if self._alt is not None else [0] * state.n_uavs

    def team_counts(self, state: WorldState, level: int = 0) -> np.ndarray:
        """(n_nodes,) int64, a copy: the team-wide demand map in users, node order, at altitude
        level ``level``."""
        return self._counters[level].counts(state).copy()

    def window_counts(self, state: WorldState) -> np.ndarray:
        """(K, n_nodes) int64: for each UAV the team-wide map of its level less the users its
        teammates claim (its demand window shows this map around its node), in users, node
        order."""
        levels = self._levels(state)
        out = np.empty((state.n_uavs, self.n_nodes), dtype=np.int64)
        for i, lv in enumerate(levels):
            out[i] = self._counters[lv].counts(state)
        if state.n_uavs > 1 and self.exclude_teammates:
            counter = self._counter
            ex = counter.excluded(state, state.nodes, counter.slot_of(state))
            n = state.n_users
            for i, e in enumerate(ex):
                if e:
                    out[i] -= self._counters[levels[i]].counts_of([bit_indices(e, n)], state)[0]
        return out

    def _update_maps(self, state: WorldState, level: int = 0) -> np.ndarray:
        """Bring the per-version maps of altitude level ``level`` up to date (and empty its
        per-node cache when the counts changed); returns its team-wide counts."""
        counter = self._counters[level]
        counts = counter.counts(state)
        if counter.version == self._version[level]:
            return counts
        self._version[level] = counter.version
        ext = np.zeros(self.n_nodes + 1, dtype=np.float32)  # exact integers
        np.minimum(counts, USER_CAP, out=ext[:-1], casting="unsafe")
        self._clipped[level] = ext
        self._scaled[level] = (ext * _SCALE).astype(np.float32)
        self._max[level] = float(np.float32(float(ext.max()) * SCALE))
        self._cache[level] = {}
        return counts

    def _part(self, p: int, level: int = 0) -> np.ndarray:
        """The demand part of the row of a UAV at node p and altitude level ``level`` (window,
        block sums, block maxima of that level's team-wide map), cached per node until the counts
        change."""
        de, (_, w), (_, wb) = (
            self._de,
            self._slices["demand_window"],
            self._slices["demand_block_sum"],
        )
        part = np.zeros(de, dtype=np.float32)
        part[:w] = self._scaled[level][index_tables(self._n)[0][p]]
        order, starts, blocks = block_groups(self._n)[p]
        v = self._clipped[level][order]
        part[w + blocks] = np.add.reduceat(v, starts) * _SCALE
        part[wb + blocks] = np.maximum.reduceat(v, starts) * _SCALE
        self._cache[level][p] = part
        return part

    def _parts(self, nodes: list[int], levels: list[int] | None = None) -> np.ndarray:
        """(K, demand part) float32: the demand part of each UAV's row (:meth:`_part`), computed
        for all of them at once (per altitude level, ``levels`` giving each UAV's)."""
        if levels is not None and any(levels):
            rows = np.empty((len(nodes), self._de), dtype=np.float32)
            for lv in sorted(set(levels)):
                who = [i for i, x in enumerate(levels) if x == lv]
                rows[who] = self._parts_at([nodes[i] for i in who], lv)
            return rows
        return self._parts_at(nodes, 0)

    def _parts_at(self, nodes: list[int], level: int) -> np.ndarray:
        """:meth:`_parts` of UAVs all at altitude level ``level``."""
        k = len(nodes)
        de, (_, w), (_, wb) = (
            self._de,
            self._slices["demand_window"],
            self._slices["demand_block_sum"],
        )
        rows = np.zeros((k, de), dtype=np.float32)
        rows[:, :w] = self._scaled[level][index_tables(self._n)[0][nodes]]
        groups = block_groups(self._n)
        nn = self.n_nodes
        order = np.concatenate([groups[p][0] for p in nodes])
        starts = np.concatenate([groups[p][1] + i * nn for i, p in enumerate(nodes)])
        cells = np.concatenate([groups[p][2] + i * de for i, p in enumerate(nodes)])
        v = self._clipped[level][order]
        flat = rows.reshape(-1)
        flat[w + cells] = np.add.reduceat(v, starts) * _SCALE
        flat[wb + cells] = np.maximum.reduceat(v, starts) * _SCALE
        return rows

    # ------------------------------------------------------------------ vector
    def _sync_visited(self, state: WorldState) -> None:
        seen = self._seen
        for q in state.nodes if state.t else ():
            if q not in seen:
                seen.add(q)
                self._visited[q] = 1.0
        if len(seen) != len(state.visited):  # slots played without us: rebuild from the state
            self._seen = set(state.visited)
            self._visited[:] = 0.0
            if state.visited:
                self._visited[list(state.visited)] = 1.0

    def _build(self, state: WorldState) -> np.ndarray:
        if self._alt is not None:
            return self._build_levels(state)
        k, nodes = state.n_uavs, state.nodes
        counts = self._update_maps(state)
        win, inside = index_tables(self._n)[0], self._inside
        de, in0, vis0, sc0 = self._de, self._in0, self._vis0, self._sc0
        left = state.slots - state.t
        rem, rem_abs = left / state.slots, min(left, HORIZON) / HORIZON
        unc = 1.0 - state.tally.covered.bit_count() / state.n_users
        sc = self._scale_xy
        out = np.empty((k, self.n_features), dtype=np.float32)
        if k == 1:  # the paper's case, 1-D
            p, (x, y) = nodes[0], state.pos[0]
            o = out[0]
            part = self._cache[0].get(p)
            o[:de] = self._part(p) if part is None else part
            o[de:in0] = 0.0
            o[in0:vis0] = inside[p]
            o[vis0:sc0] = self._visited[win[p]]
            o[sc0 : self._sc1] = (rem, rem_abs, x * sc, y * sc, unc, self._max[0])
            o[self._rank] = 0.0
        else:
            out[:, :de] = self._parts(nodes)
            out[:, de:in0] = 0.0
            out[:, in0:vis0] = inside[nodes]
            out[:, vis0:sc0] = self._visited[win[nodes]]
            out[:, sc0 : self._sc1] = (rem, rem_abs, 0.0, 0.0, unc, self._max[0])
            out[:, sc0 + 2 : sc0 + 4] = np.array(state.pos, dtype=np.float64) * sc
            if self.exclude_teammates:
                self._claims(out, state, [counts])
            self._teammates(out, state)
        return out

    def _build_levels(self, state: WorldState) -> np.ndarray:
        """:meth:`_build` with altitude levels: each UAV's demand parts at its own level, then
        the altitude parts (module docstring)."""
        k, nodes, levels = state.n_uavs, state.nodes, state.level
        counts = [self._update_maps(state, lv) for lv in range(len(self._counters))]
        win, inside = index_tables(self._n)[0], self._inside
        de, in0, vis0, sc0, sc1 = self._de, self._in0, self._vis0, self._sc0, self._sc1
        left = state.slots - state.t
        rem, rem_abs = left / state.slots, min(left, HORIZON) / HORIZON
        unc = 1.0 - state.tally.covered.bit_count() / state.n_users
        out = np.zeros((k, self.n_features), dtype=np.float32)
        out[:, :de] = self._parts(nodes, levels)
        out[:, in0:vis0] = inside[nodes]
        out[:, vis0:sc0] = self._visited[win[nodes]]
        out[:, sc0:sc1] = (rem, rem_abs, 0.0, 0.0, unc, 0.0)
        out[:, sc0 + 2 : sc0 + 4] = np.array(state.pos, dtype=np.float64) * self._scale_xy
        out[:, sc1 - 1] = [self._max[lv] for lv in levels]
        if k > 1:
            if self.exclude_teammates:
                self._claims(out, state, counts)
            self._teammates(out, state)
            self._team_altitudes(out, state)
        self._altitude_scalars(out, state)
        return out

    def _altitude_scalars(self, out: np.ndarray, state: WorldState) -> None:
        """``altitude_scalars`` of every UAV: its normalised altitude, the team-wide demand at its
        node one level up and one level down (0 at the top / bottom); maps up to date."""
        alt, top = self._alt, len(self._counters) - 1
        assert alt is not None
        a0 = self._slices["altitude_scalars"][0]
        for i, (p, lv) in enumerate(zip(state.nodes, state.level, strict=True)):
            out[i, a0] = alt[lv]
            if lv < top:
                out[i, a0 + 1] = self._scaled[lv + 1][p]
            if lv > 0:
                out[i, a0 + 2] = self._scaled[lv - 1][p]

    def _team_altitudes(self, out: np.ndarray, state: WorldState) -> None:
        """Teammates' altitude window of K ≥ 2 UAVs: for UAV i, per node the highest normalised
        altitude of the OTHER UAVs there (0 where none is)."""
        alt = self._alt
        assert alt is not None
        cell, _ = offset_tables(self._n)
        n, t0 = self._n, self._slices["team_altitude_window"][0]
        pos, levels = state.pos, state.level
        for i, (px, py) in enumerate(pos):
            row = out[i]
            for j, (qx, qy) in enumerate(pos):
                if j == i:
                    continue
                w = cell[(qx - px + n) * (2 * n + 1) + qy - py + n]
                if w >= 0 and alt[levels[j]] > row[t0 + w]:
                    row[t0 + w] = alt[levels[j]]

    def _claims(self, out: np.ndarray, state: WorldState, counts: list[np.ndarray]) -> None:
        """Rewrite the demand window of each UAV whose nearby teammates claim users."""
        xy = np.array(state.pos, dtype=np.int64)
        close = (np.abs(xy[None, :, :] - xy[:, None, :]) <= self._reach).all(axis=2)
        rows, cols = np.nonzero(close)  # row-major: each UAV's teammates in index order
        if len(rows) == len(close):  # each UAV alone
            return
        flat, near, i = cols.tolist(), [], 0
        for c in np.bincount(rows, minlength=len(close)).tolist():
            near.append(flat[i : i + c])
            i += c
        counter = self._counter
        ex = counter.excluded(state, state.nodes, counter.slot_of(state), near)
        who = [i for i, e in enumerate(ex) if e]
        if not who:
            return
        n = state.n_users
        levels = self._levels(state)
        for lv in sorted({levels[i] for i in who}):  # one level without altitude levels
            group = [i for i in who if levels[i] == lv]
            own = counts[lv] - self._counters[lv].counts_of(
                [bit_indices(ex[i], n) for i in group], state
            )
            scaled = np.zeros((len(group), self.n_nodes + 1), dtype=np.float32)
            scaled[:, :-1] = np.minimum(own, USER_CAP) * _SCALE
            wi = index_tables(self._n)[0][[state.nodes[i] for i in group]]
            a, b = self._slices["demand_window"]
            out[group, a:b] = np.take_along_axis(scaled, wi, axis=1)

    def _teammates(self, out: np.ndarray, state: WorldState) -> None:
        """Teammates window and block sums of K ≥ 2 UAVs: for UAV i, per node the number of
        OTHER UAVs there, clipped at ``TEAM_CAP``."""
        n, f = self._n, self.n_features
        cell, block = offset_lists(n)
        t0, s0 = self._slices["team_window"][0], self._slices["team_block_sum"][0]
        here: dict[tuple[int, int], int] = {}
        for xy in state.pos:
            here[xy] = here.get(xy, 0) + 1
        sums: dict[int, int] = {}  # flat index of a block-sum entry -> its value
        flat = out.reshape(-1)
        side = 2 * n + 1
        for i, (px, py) in enumerate(state.pos):
            row = i * f
            for (qx, qy), c in here.items():
                if qx == px and qy == py:
                    c -= 1
                    if c == 0:
                        continue
                v = c if c < TEAM_CAP else TEAM_CAP
                code = (qx - px + n) * side + qy - py + n
                w = cell[code]
                if w >= 0:
                    flat[row + t0 + w] = v
                k = row + s0 + block[code]
                sums[k] = sums.get(k, 0) + v
        for k, v in sums.items():
            flat[k] = v
        below: dict[tuple[int, int], int] = {}  # lower-indexed UAVs at each node so far
        for i, xy in enumerate(state.pos):
            r = below.get(xy, 0)
            below[xy] = r + 1
            out[i, self._rank] = (r if r < TEAM_CAP else TEAM_CAP) / TEAM_CAP

    def reset(self, state: WorldState) -> np.ndarray:
        for counter in self._counters:
            counter.reset(state)
        self._version = [-1] * len(self._counters)
        self._visited = np.zeros(self.n_nodes + 1, dtype=np.float32)
        self._seen = set()
        self._sync_visited(state)
        return self._emit(self._build(state), state)

    def step(self, state: WorldState) -> np.ndarray:
        self._sync_visited(state)
        return self._emit(self._build(state), state)

    def _emit(self, out: np.ndarray, state: WorldState) -> np.ndarray:
        """The built (K, F) rows with the battery entry (``uavs.energy``), read-only."""
        if self._energy.on:
            out[:, self._slices["battery"][0]] = self._energy.fractions(state)
        out.flags.writeable = False
        return out
