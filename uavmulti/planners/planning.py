"""What a search-based planner reads of one episode, as packed-word arrays: the move rule per UAV
state, and the users each state covers in each slot.

A UAV's *state* is its grid node and, with altitude levels, its level: state ``l·G + node`` for
``G = (n+1)²`` grid nodes (with one level, the node id itself). The moves keep the level; with
several levels action 9 climbs one level and action 10 descends one (refused at the top and at the
bottom: the UAV stays, the env's rule).

A planner that scores many candidate trajectories needs, for a grid node p and a slot t, the set
of users a UAV at p covers in t. :class:`PlanningView` takes it, for all grid nodes of a slot at
once, from the episode's own coverage (``env.world.coverage``, an
:class:`uavmulti.sim.coverage.EpisodeCoverage`: the tables the env steps with), and stores it as
``W = ceil(N / 64)`` little-endian ``uint64`` words per node (user n = bit n, the same numbering
as the env's Python-int bitsets), so that unions and counts over thousands of candidates are a
few numpy operations; with levels, a slot's array stacks the levels' tables
(``env.world.coverages``), level 0 first. One exception: for users that jitter the episode has no
table and answers each slot with the all-pairs test, about 13 times slower for a whole grid; there
the view calls :func:`uavmulti.sim.coverage.coverage_table` on the users of the slot (the same
bitsets, testing only the nodes near each user). The moves are the slot's move table
(:func:`uavmulti.sim.legality.legal_move_table`: the lattice's moves with the env's refusal
rule, no-fly zones included) as an index array, indexed by the lattice's node ids
(:func:`uavmulti.lattice.node_id`), stacked per level.

With a capacity (``capacity``: at most C users served by one UAV in a slot), :meth:`PlanningView.serve`
keeps, of the users each candidate would newly cover, those the env would serve (all of them, or
the C nearest: :func:`uavmulti.oracle.instance.serve_words`).
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from ..oracle.instance import serve_words
from ..sim.coverage import coverage_table
from ..sim.energy import EnergyModel
from ..sim.legality import legal_move_table
from ..sim.slot import level_move_targets

if TYPE_CHECKING:
    from ..envs.coverage import CoverageParallelEnv
    from ..sim.coverage import EpisodeCoverage

__all__ = [
    "PlanningView",
    "int_of_words",
    "level_moves",
    "move_targets",
    "unpack_users",
    "words_of",
    "words_of_many",
]


def words_of(bits: int, words: int) -> np.ndarray:
    """A Python-int bitset -> (words,) uint64."""
    return words_of_many([bits], words)[0]


def words_of_many(bits: Sequence[int], words: int) -> np.ndarray:
    """Python-int bitsets -> (len(bits), words) uint64, one row per bitset."""
    size = words * 8
    raw = b"".join(b.to_bytes(size, "little") for b in bits)
    return np.frombuffer(raw, dtype="<u8").reshape(len(bits), words).astype(np.uint64)


def int_of_words(w: np.ndarray) -> int:
    """(words,) uint64 -> the Python-int bitset."""
    return int.from_bytes(np.ascontiguousarray(w, dtype="<u8").tobytes(), "little")


def unpack_users(w: np.ndarray, n_users: int) -> np.ndarray:
    """(..., words) uint64 -> (..., n_users) bool."""
    b = np.ascontiguousarray(w, dtype="<u8").view(np.uint8)
    return np.unpackbits(b, axis=-1, count=n_users, bitorder="little").astype(bool)


@functools.lru_cache(maxsize=8)
def move_targets(n: int, blocked: tuple[int, ...] = ()) -> np.ndarray:
    """(n+1)² × 9 int64, read-only: ``legal_move_table(n, blocked).target`` as an array for
    fancy indexing (the node each action leads to from each grid node, the env's move rule;
    ``blocked``: the no-fly zones' grid nodes)."""
    table = np.array(legal_move_table(n, blocked).target, dtype=np.int64)
    table.setflags(write=False)
    return table


@functools.lru_cache(maxsize=8)
def level_moves(n: int, n_levels: int, blocked: tuple[int, ...] = ()) -> np.ndarray:
    """(L·(n+1)², 11) int64, read-only: the state each action leads to from each state (state
    ``l·(n+1)² + node``): :func:`uavmulti.sim.slot.level_move_targets` over the lattice's moves
    (a UAV at the top that climbs, or at the bottom that descends, stays)."""
    table = level_move_targets(move_targets(n, blocked), n_levels)
    table.setflags(write=False)
    return table


class PlanningView:
    """The users of the env's current episode, as a planner reads them (privileged: it knows
    where every user will be in every slot, as the greedy baselines and the oracle do).

    Built for one episode (one ``env.world``); :meth:`matches` tells whether it still is.
    """

    def __init__(self, env: CoverageParallelEnv) -> None:
        world = env.world
        if world is None:
            raise RuntimeError("reset() first")
        self._world = world
        lattice = env.lattice
        rules = env.rules
        self.n_levels = levels = rules.n_levels
        self.n_actions = rules.n_actions
        self.n_nodes = lattice.n_nodes
        self.capacity: int | None = rules.capacity
        grid_xy = lattice.grid_h() * lattice.half  # ((n+1)², 2) metres, node order
        blocked = rules.no_fly
        #: (L·(n+1)²,) bool: the states inside a no-fly zone (no move enters them)
        self.forbidden = np.zeros(levels * lattice.n_nodes, dtype=bool)
        ids = np.asarray(blocked, dtype=np.int64)
        self.forbidden[(np.arange(levels)[:, None] * lattice.n_nodes + ids).ravel()] = True
        if levels == 1:
            self.moves = move_targets(lattice.n, blocked)
            self.grid_xy = grid_xy
        else:
            self.moves = level_moves(lattice.n, levels, blocked)
            self.grid_xy = np.tile(grid_xy, (levels, 1))  # (L·(n+1)², 2): per state
        self.slots = int(world.slots)
        #: ``uavs.energy``: the batteries' rule (None: none)
        self.energy: EnergyModel | None = rules.energy
        self.n_users = world.n_users
        self.words = max(1, (self.n_users + 63) // 64)
        #: one coverage table serves every slot (stationary users, no random line of sight)
        self.stationary = all(c.static for c in self._coverages())
        self._nodes = range(lattice.n_nodes)
        #: among buildings, users no hover point covers (indoors, say) are left out of the
        #: look-ahead's distance tie-break (:meth:`coverable`); elsewhere every user counts
        self.shaded = rules.shade is not None
        self._cov: dict[int, np.ndarray] = {}
        self._users: dict[int, np.ndarray] = {}

    def matches(self, env: CoverageParallelEnv) -> bool:
        return env.world is self._world

    def _coverages(self) -> tuple[EpisodeCoverage, ...]:
        """The episode's coverage per level (``world.coverage`` itself with one level)."""
        w = self._world
        return (w.coverage,) if self.n_levels == 1 else w.coverages

    def states(self) -> list[int]:
        """Every UAV's current state (``level · (n+1)² + node``)."""
        w = self._world
        if self.n_levels == 1:
            return list(w.nodes)
        return [lv * self.n_nodes + node for node, lv in zip(w.nodes, w.level, strict=True)]

    def energy_left(self) -> list[float] | None:
        """``uavs.energy``: every UAV's joules left now; None without batteries."""
        e = self._world.energy
        return None if e is None else list(e)

    def users(self, t: int) -> np.ndarray:
        """Users' positions (N, 2) in slot t."""
        key = 0 if self.stationary else t
        xy = self._users.get(key)
        if xy is None:
            xy = self._users[key] = self._world.users_at(t)
        return xy

    def cov(self, t: int) -> np.ndarray:
        """(L·(n+1)², W) uint64: the users each state covers in slot t."""
        key = 0 if self.stationary else t
        c = self._cov.get(key)
        if c is None:
            bits: list[int] = []
            for cov in self._coverages():
                if cov.table is None and cov.events is None and cov.track is None and cov.disk:
                    # users that jitter: the episode answers with the all-pairs test, slot by
                    # slot; coverage_table (the same bitsets) only tests the nodes near each user
                    bits += coverage_table(cov.lattice, self.users(t), cov.radius)
                else:
                    bits += cov.nodes(self._nodes, t)
            c = self._cov[key] = words_of_many(bits, self.words)
        return c

    def coverable(self, t: int) -> np.ndarray | None:
        """Among buildings, (W,) uint64: the users some state covers in slot t; None elsewhere
        (every user is a target)."""
        if not self.shaded:
            return None
        return np.bitwise_or.reduce(self.cov(t), axis=0)

    def serve(self, new: np.ndarray, states: np.ndarray, t: int) -> np.ndarray:
        """Of ``new`` ((m, W): users each of m UAVs at ``states`` covers in slot t that nobody has
        served yet), the users the env would serve: all, or with a capacity the nearest ones."""
        if self.capacity is None:
            return new
        return serve_words(new, self.grid_xy[states], self.users(t), self.capacity)

    def covered(self) -> int:
        """Users covered in some slot so far (bitset)."""
        return self._world.tally.covered
