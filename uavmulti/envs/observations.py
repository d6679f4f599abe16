"""Observations per UAV, one class per named mode (``docs/model.md`` describes each).

A mode builds its (shared) observation space once and turns the world's state into a stacked
array (K, *shape) at reset and after every slot; the env hands each UAV a view of its row.
Every array handed out is **read-only** (writing into it raises ``ValueError``; copy it with
``np.array(obs)`` to change it), and its contents never change later: ``paper`` and ``team``
hand out read-only views of rows written once into an episode buffer, ``map`` a fresh array per
slot. So an observation stays valid after further steps, and no caller can corrupt the
observations of later slots.

``paper`` (the default): H rows, newest last, each row
``(x/L, y/L, users covered by this UAV in that slot / N, visited-before flag, remaining slots / T)``;
before H slots exist the window repeats its oldest row (the start state, covering nothing).

``team``: the paper window widened to ``5 + 2·(K−1) + 1`` features per row: the paper row of this
UAV, then the other K−1 UAVs' relative positions ``((x_j − x_i)/L, (y_j − y_i)/L)`` ∈ [−1, 1]
(nearest first, ties by UAV index), then this UAV's *index* ``i / (K − 1)`` (0 when K = 1), the
same in every row. The index is what lets one shared network send UAVs that start together
different ways: without it, UAVs at one start point see identical observations, take identical
greedy actions and move as one for the whole episode (measured: a shared DQN from the centre
start covered ≈ 20 users at every N from 1 to 8). It is not redundant with the paper's visited
flag, which already counts the whole team. Padding repeats the start row, as in ``paper``.

``map``: channel-first grids ``(C, n+1, n+1)`` on the half-cell grid (n = 2·cells_per_side;
``grid[c, hx, hy]``, node ``hx·(n+1) + hy``; nodes of invalid parity hold 0 except in the
energy plane): 0 this UAV's position (1), 1 the other UAVs (count / K), 2 hover points the team
visited (1), 3 users served so far per node: each user, when first covered, is attributed to the
node(s) of the UAV(s) covering it, split equally among them (the team shares what it has served;
a UAV only learns where users are by serving them), divided by N, 4 remaining energy (T − t)/T
as a constant plane, and, with ``observation.hotspot_prior: true``, 5 the scenario's prior: the
truncated Gaussian mixture's mass inside each node's coverage disk (at t = 0; mobile clusters are
not tracked), normalised to a maximum of 1.

**Altitude levels** (``uavs.altitudes``, A ≥ 2 levels): every mode also shows altitudes as the
*normalised altitude* h / max(altitudes) ∈ (0, 1] (:mod:`uavmulti.envs.altitudes`), after its
other features so that every index above keeps its meaning: ``paper`` rows gain a 6th feature,
this UAV's altitude; ``team`` rows gain this UAV's altitude and then the K−1 teammates' (in the
order of their relative positions), ``5 + 2·(K−1) + 1 + K`` features; ``map`` gains two planes
after the others, this UAV's altitude (a constant plane) and the teammates' altitudes (per node
the sum of the normalised altitudes of the OTHER UAVs there, / K, like channel 1); ``demand``:
:mod:`uavmulti.envs.demand`; ``demand_pyramid``: :mod:`uavmulti.envs.demand_pyramid`. With one altitude (or the disk model) nothing is added.

**Batteries** (``uavs.energy``). Every mode also shows each UAV's *battery fraction left* (joules
left / battery, in [0, 1]; 1 at reset, 0 once landed) after all its other features, altitudes
included, so every index above keeps its meaning. The rule: a mode shows this UAV's fraction,
and each teammate's where it lists teammates one by one. ``paper`` rows gain one feature, this
UAV's fraction; ``team`` rows gain this UAV's and then the K−1 teammates' (in the order of
their relative positions), K features; ``map`` gains one constant plane, this UAV's fraction
(teammates are per-node counts there); ``demand`` and ``demand_pyramid`` gain one last entry,
``battery``, this UAV's fraction (teammates are per-node counts there too). The remaining-slots
features (T − t)/T keep their meaning: the episode still lasts T slots. Without ``uavs.energy``
nothing is added (every space is unchanged).
"""

from __future__ import annotations

import functools
from collections.abc import Mapping
from typing import ClassVar

import numpy as np
from gymnasium import spaces

from ..lattice import Lattice
from ..scenario import Scenario
from ..sim.density import hotspot_prior
from ..sim.rewards import credit_new_users
from ..sim.state import WorldState
from .altitudes import EnergyView, altitude_fractions
from .demand import DemandObservation
from .demand_pyramid import DemandPyramidObservation

__all__ = [
    "ObservationMode",
    "PaperObservation",
    "TeamObservation",
    "MapObservation",
    "OBSERVATION_MODES",
    "make_observation_mode",
    "relative_positions",
    "identical_observations",
    "altitude_fractions",
]


def _read_only(a: np.ndarray) -> np.ndarray:
    """``a`` (a fresh array or a fresh view) marked read-only; views of it are read-only too."""
    a.flags.writeable = False
    return a


class ObservationMode:
    """Base of the observation modes. Subclasses set ``name`` and ``space``.

    ``reset`` and ``step`` return a read-only (K, *shape) array whose contents never change.
    """

    name: ClassVar[str]
    space: spaces.Box

    def __init__(self, scenario: Scenario, n_uavs: int, lattice: Lattice) -> None:
        self.scenario = scenario
        self.n_uavs = n_uavs
        self.lattice = lattice

    def reset(self, state: WorldState) -> np.ndarray:  # (K, *shape)
        raise NotImplementedError

    def step(self, state: WorldState) -> np.ndarray:  # (K, *shape)
        raise NotImplementedError


class _EpisodeWindow(ObservationMode):
    """A mode whose rows of the whole episode live in one buffer ``_buf`` (K, H-1+T+1, F); the
    windows handed out are slices of ``_view``, a read-only alias of it (slicing a read-only array
    costs nothing extra). Copies and pickles rebuild the alias over their own buffer."""

    history: int
    n_features: int

    def _set_buffer(self, buf: np.ndarray) -> None:
        self._buf = buf
        self._view = _read_only(buf.view())

    def _new_episode(self, k: int, slots: int) -> None:
        self._set_buffer(np.empty((k, self.history + slots, self.n_features), dtype=np.float32))

    def __getstate__(self) -> dict:
        state = self.__dict__.copy()
        state.pop("_view", None)
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._set_buffer(self._buf)


class PaperObservation(_EpisodeWindow):
    """The paper's state: the last H slots of (x/L, y/L, covered/N, visited-before, remaining/T).

    The rows of the whole episode live in one buffer (K, H-1+T+1, 5) allocated at reset, the
    first H rows being the start state; the observation after slot t is a read-only view of rows
    t..t+H-1, so a step writes one row and copies nothing. Consecutive observations therefore
    share memory (rows already written never change); wrappers that need separate arrays copy
    (the Gymnasium env does).
    """

    name = "paper"
    n_features = 5

    def __init__(self, scenario: Scenario, n_uavs: int, lattice: Lattice) -> None:
        super().__init__(scenario, n_uavs, lattice)
        self.history = scenario.observation.history
        #: normalised altitude per level, or None without altitude levels (5 features)
        self._alt = altitude_fractions(scenario) or None
        self._energy = EnergyView(scenario)
        self.n_features = 5 + (self._alt is not None) + self._energy.on
        # x/L, y/L, covered/N, visited ∈ {0,1}, remaining/T (, altitude, battery): all in [0, 1]
        self.space = spaces.Box(0.0, 1.0, shape=(self.history, self.n_features), dtype=np.float32)
        self._scale_xy = lattice.half / lattice.side
        self._set_buffer(np.zeros((n_uavs, 0, self.n_features), dtype=np.float32))

    def reset(self, state: WorldState) -> np.ndarray:
        h, k = self.history, state.n_uavs
        self._new_episode(k, state.slots)
        sc = self._scale_xy
        rows = [[x * sc, y * sc, 0.0, 0.0, 1.0] for x, y in state.pos]
        self._extend(rows, state)
        self._buf[:, :h] = np.array(rows, dtype=np.float32)[:, None, :]
        return self._view[:, :h]

    def _extend(self, rows: list[list[float]], state: WorldState) -> None:
        """Each UAV's row gains its altitude (with levels), then its battery fraction left
        (with ``uavs.energy``)."""
        if self._alt is not None:
            for row, lv in zip(rows, state.level, strict=True):
                row.append(self._alt[lv])
        if self._energy.on:
            for row, e in zip(rows, self._energy.fractions(state), strict=True):
                row.append(e)

    def step(self, state: WorldState) -> np.ndarray:
        t, h, sc = state.t, self.history, self._scale_xy
        inv_n, rem = 1.0 / state.xy0.shape[0], (state.slots - t) / state.slots
        if self._alt is None and state.energy is not None:  # batteries alone: one pass
            b = self._energy.battery
            self._buf[:, h - 1 + t] = [
                (x * sc, y * sc, c.bit_count() * inv_n, float(v), rem, e / b)
                for (x, y), c, v, e in zip(
                    state.pos, state.last_cov, state.last_revisit, state.energy, strict=True
                )
            ]
            return self._view[:, t : t + h]
        if self.n_features > 5:  # altitudes (and batteries)
            rows = [
                [x * sc, y * sc, c.bit_count() * inv_n, float(v), rem]
                for (x, y), c, v in zip(state.pos, state.last_cov, state.last_revisit, strict=True)
            ]
            self._extend(rows, state)
            self._buf[:, h - 1 + t] = rows
            return self._view[:, t : t + h]
        if len(state.pos) == 1:  # the paper's case: one tuple into one row is ~2x cheaper
            (x, y), c, v = state.pos[0], state.last_cov[0], state.last_revisit[0]
            self._buf[0, h - 1 + t] = (x * sc, y * sc, c.bit_count() * inv_n, float(v), rem)
            return self._view[:, t : t + h]
        self._buf[:, h - 1 + t] = [
            (x * sc, y * sc, c.bit_count() * inv_n, float(v), rem)
            for (x, y), c, v in zip(state.pos, state.last_cov, state.last_revisit, strict=True)
        ]
        return self._view[:, t : t + h]


@functools.lru_cache(maxsize=32)
def _self_last(k: int) -> tuple[np.ndarray, np.ndarray]:
    """(K, K) float64 with a huge diagonal (sorts each UAV after the others), (K, 1) row ids."""
    bump = np.eye(k) * 1e18
    rows = np.arange(k)[:, None]
    bump.setflags(write=False)
    rows.setflags(write=False)
    return bump, rows


def relative_positions(pos: np.ndarray, n: int) -> np.ndarray:
    """(K, 2) half-cell positions -> (K, K−1, 2) float64: for each UAV i the other UAVs' offsets
    ``(h_j − h_i) / n`` (metres / L), nearest first, ties by UAV index."""
    pos = np.asarray(pos, dtype=np.float64)
    k = pos.shape[0]
    if k < 2:
        return np.zeros((k, 0, 2))
    bump, rows = _self_last(k)
    diff = pos[None, :, :] - pos[:, None, :]  # diff[i, j] = h_j − h_i
    d2 = diff[..., 0] * diff[..., 0] + diff[..., 1] * diff[..., 1] + bump
    order = np.argsort(d2, axis=1, kind="stable")[:, : k - 1]  # stable: ties by UAV index
    return diff[rows, order] * (1.0 / n)


#: From this many UAVs on, ``team`` builds its rows with numpy (:meth:`TeamObservation._table`).
TEAM_NUMPY = 8


class TeamObservation(_EpisodeWindow):
    """The paper window plus the team: H rows of ``5 + 2·(K−1) + 1`` features (module docstring).

    Like :class:`PaperObservation`, the rows of the episode live in one buffer allocated at reset
    and a step writes one row; the window handed out is a read-only view that later steps never
    touch.
    """

    name = "team"

    def __init__(self, scenario: Scenario, n_uavs: int, lattice: Lattice) -> None:
        super().__init__(scenario, n_uavs, lattice)
        self.history = scenario.observation.history
        self.n_rel = 2 * (n_uavs - 1)
        #: normalised altitude per level, or None without altitude levels (no altitude features)
        self._alt = altitude_fractions(scenario) or None
        self._energy = EnergyView(scenario)
        n_extra = n_uavs if self._alt is not None else 0
        self.n_features = 5 + self.n_rel + 1 + n_extra + (n_uavs if self._energy.on else 0)
        low = np.zeros(self.n_features, dtype=np.float32)
        low[5 : 5 + self.n_rel] = -1.0
        low = np.broadcast_to(low, (self.history, self.n_features)).copy()
        high = np.ones((self.history, self.n_features), dtype=np.float32)
        self.space = spaces.Box(low, high, dtype=np.float32)
        self._scale_xy = lattice.half / lattice.side
        self._index = np.arange(n_uavs, dtype=np.float32) / max(n_uavs - 1, 1)
        self._index_list = self._index.tolist()  # float32 values, exactly
        self._set_buffer(np.zeros((n_uavs, 0, self.n_features), dtype=np.float32))

    def _rows(self, state: WorldState, first: bool) -> list[list[float]]:
        """K rows of the current slot (``first``: the start state, covering nothing).

        Plain Python floats (float64, rounded to float32 once on assignment), the same values as
        :func:`relative_positions`' numpy version; for a handful of UAVs a few list operations
        cost less than the dozen numpy calls.
        """
        sc, inv = self._scale_xy, 1.0 / self.lattice.n
        pos = state.pos
        if first:
            cov, rev, rem = [0.0] * len(pos), [0.0] * len(pos), 1.0
        else:
            inv_n = 1.0 / state.n_users
            cov = [c.bit_count() * inv_n for c in state.last_cov]
            rev = [1.0 if v else 0.0 for v in state.last_revisit]
            rem = (state.slots - state.t) / state.slots
        alt = self._alt
        energy = self._energy.fractions(state) if self._energy.on else None
        rows = []
        for i, (xi, yi) in enumerate(pos):
            row = [xi * sc, yi * sc, cov[i], rev[i], rem]
            # the others, nearest first, ties by UAV index (squared distances are exact integers)
            near = sorted(
                ((xj - xi) * (xj - xi) + (yj - yi) * (yj - yi), j)
                for j, (xj, yj) in enumerate(pos)
                if j != i
            )
            for _, j in near:
                xj, yj = pos[j]
                row.append((xj - xi) * inv)
                row.append((yj - yi) * inv)
            row.append(self._index_list[i])
            if alt is not None:  # this UAV's altitude, then the others' in the order above
                level = state.level
                row.append(alt[level[i]])
                row.extend(alt[level[j]] for _, j in near)
            if energy is not None:  # this UAV's battery fraction, then the others' likewise
                row.append(energy[i])
                row += [energy[j] for _, j in near]
            rows.append(row)
        return rows

    def _table(self, state: WorldState, first: bool) -> np.ndarray:
        """:meth:`_rows` as one (K, F) float64 array, built with numpy (cheaper from
        :data:`TEAM_NUMPY` UAVs on: K² pairs): the same float64 values, the teammates in the same
        order (the stable sort of :func:`relative_positions`: nearest first, ties by index)."""
        k = state.n_uavs
        pos = np.array(state.pos, dtype=np.int64).reshape(k, 2)
        out = np.empty((k, self.n_features), dtype=np.float64)
        out[:, 0:2] = pos * self._scale_xy
        if first:
            out[:, 2:4] = 0.0
            out[:, 4] = 1.0
        else:
            inv_n = 1.0 / state.n_users
            out[:, 2] = [c.bit_count() * inv_n for c in state.last_cov]
            out[:, 3] = state.last_revisit
            out[:, 4] = (state.slots - state.t) / state.slots
        diff = pos[None, :, :] - pos[:, None, :]  # diff[i, j] = h_j − h_i, exact integers
        d2 = (diff * diff).sum(axis=2)
        d2[np.arange(k), np.arange(k)] = np.iinfo(np.int64).max  # each UAV after the others
        order = np.argsort(d2, axis=1, kind="stable")[:, : k - 1]
        rows = np.arange(k)[:, None]
        c = 5 + self.n_rel
        out[:, 5:c] = (diff[rows, order] * (1.0 / self.lattice.n)).reshape(k, -1)
        out[:, c] = self._index
        c += 1
        for shown in self._extras(state):  # this UAV's value, then the others' in that order
            out[:, c] = shown
            out[:, c + 1 : c + k] = shown[order]
            c += k
        return out

    def _extras(self, state: WorldState) -> list[np.ndarray]:
        """The per-UAV features after the index, (K,) float64 each: altitudes, batteries."""
        out = []
        if self._alt is not None:
            out.append(np.array([self._alt[lv] for lv in state.level], dtype=np.float64))
        if self._energy.on:
            out.append(np.array(self._energy.fractions(state), dtype=np.float64))
        return out

    def reset(self, state: WorldState) -> np.ndarray:
        h, k = self.history, state.n_uavs
        self._new_episode(k, state.slots)
        if k >= TEAM_NUMPY:
            rows: object = self._table(state, first=True)
        else:
            rows = self._rows(state, first=True)
        self._buf[:, :h] = np.array(rows, dtype=np.float32)[:, None, :]
        return self._view[:, :h]

    def step(self, state: WorldState) -> np.ndarray:
        t, h = state.t, self.history
        if state.n_uavs >= TEAM_NUMPY:
            self._buf[:, h - 1 + t] = self._table(state, first=False)
        else:
            self._buf[:, h - 1 + t] = self._rows(state, first=False)
        return self._view[:, t : t + h]


class MapObservation(ObservationMode):
    """Channel-first grids on the half-cell grid (module docstring): ``Box(0, 1, (C, n+1, n+1))``.

    The team channels (visited, users served, energy, prior) are kept as flat per-node arrays and
    updated from the slot's UAV nodes; each step builds a fresh (K, C, n+1, n+1) array (read-only,
    like every mode's).
    """

    name = "map"
    OWN, OTHERS, VISITED, SERVED, ENERGY, PRIOR = range(6)

    def __init__(self, scenario: Scenario, n_uavs: int, lattice: Lattice) -> None:
        super().__init__(scenario, n_uavs, lattice)
        self.side_nodes = lattice.n + 1
        self.n_nodes = self.side_nodes * self.side_nodes
        self.use_prior = bool(scenario.observation.hotspot_prior)
        self.n_channels = 6 if self.use_prior else 5
        #: normalised altitude per level, or None without altitude levels (no altitude planes)
        self._alt = np.array(altitude_fractions(scenario) or (), dtype=np.float64)
        if self._alt.size:
            #: this UAV's altitude (a constant plane), the teammates' altitudes per node / K
            self.ALT_OWN, self.ALT_OTHERS = self.n_channels, self.n_channels + 1
            self.n_channels += 2
        self._energy = EnergyView(scenario)
        if self._energy.on:  #: this UAV's battery fraction left, a constant plane
            self.BATTERY = self.n_channels
            self.n_channels += 1
        shape = (self.n_channels, self.side_nodes, self.side_nodes)
        self.space = spaces.Box(0.0, 1.0, shape=shape, dtype=np.float32)
        self._prior = hotspot_prior(scenario, lattice).ravel() if self.use_prior else None
        self._visited = np.zeros(self.n_nodes, dtype=np.float32)
        self._served = np.zeros(self.n_nodes, dtype=np.float64)

    def _build(self, state: WorldState) -> np.ndarray:
        k = state.n_uavs
        nodes = np.asarray(state.nodes, dtype=np.int64)
        idx = np.arange(k)
        out = np.zeros((k, self.n_channels, self.n_nodes), dtype=np.float32)
        out[idx, self.OWN, nodes] = 1.0
        count = np.bincount(nodes, minlength=self.n_nodes).astype(np.float32)
        out[:, self.OTHERS] = count / k
        out[idx, self.OTHERS, nodes] -= 1.0 / k
        out[:, self.VISITED] = self._visited
        out[:, self.SERVED] = self._served / state.n_users
        out[:, self.ENERGY] = (state.slots - state.t) / state.slots
        if self._prior is not None:
            out[:, self.PRIOR] = self._prior
        if self._alt.size:
            alt = self._alt[np.asarray(state.level, dtype=np.int64)]  # (K,) float64
            out[:, self.ALT_OWN] = alt[:, None]
            total = np.bincount(nodes, weights=alt, minlength=self.n_nodes)
            out[:, self.ALT_OTHERS] = total / k
            out[idx, self.ALT_OTHERS, nodes] = (total[nodes] - alt) / k
        if self._energy.on:
            out[:, self.BATTERY] = np.array(self._energy.fractions(state))[:, None]
        return _read_only(out.reshape(k, self.n_channels, self.side_nodes, self.side_nodes))

    def reset(self, state: WorldState) -> np.ndarray:
        self._visited = np.zeros(self.n_nodes, dtype=np.float32)
        self._served = np.zeros(self.n_nodes, dtype=np.float64)
        return self._build(state)

    def step(self, state: WorldState) -> np.ndarray:
        nodes = np.asarray(state.nodes, dtype=np.int64)
        self._visited[nodes] = 1.0
        newly = state.newly[-1] if state.newly else 0
        if newly:
            credit = credit_new_users(state.last_cov, newly, "individual")
            np.add.at(self._served, nodes, credit)
        return self._build(state)


#: Registered modes by name; extra modes register here.
OBSERVATION_MODES: dict[str, type[ObservationMode]] = {
    "paper": PaperObservation,
    "team": TeamObservation,
    "map": MapObservation,
    "demand": DemandObservation,  # type: ignore[dict-item]  # same interface, no base class
    "demand_pyramid": DemandPyramidObservation,  # type: ignore[dict-item]  # likewise
}


def make_observation_mode(scenario: Scenario, n_uavs: int, lattice: Lattice) -> ObservationMode:
    mode = scenario.observation.mode
    try:
        cls = OBSERVATION_MODES[mode]
    except KeyError:
        raise ValueError(
            f"observation.mode: {mode!r} is not available (known: {', '.join(sorted(OBSERVATION_MODES))})"
        ) from None
    return cls(scenario, n_uavs, lattice)


def identical_observations(observations: Mapping[str, np.ndarray]) -> list[tuple[str, str]]:
    """The pairs ``(a, b)`` of agents whose observations are equal element for element (``a``
    before ``b`` in the mapping's order, pairs sorted that way): a network shared by those UAVs
    acts for them identically. Empty when every UAV sees something different."""
    agents = list(observations)
    groups: dict[tuple[tuple[int, ...], str, bytes], list[int]] = {}
    for i, agent in enumerate(agents):
        a = np.ascontiguousarray(observations[agent]) + 0  # + 0: -0.0 and 0.0 alike
        groups.setdefault((a.shape, a.dtype.str, a.tobytes()), []).append(i)
    pairs = [(i, j) for same in groups.values() for x, i in enumerate(same) for j in same[x + 1 :]]
    return [(agents[i], agents[j]) for i, j in sorted(pairs)]
