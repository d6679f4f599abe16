"""The mutable state of one episode (:class:`WorldState`), which the world's step advances.

Sets of users are bitsets (Python ints, user n = bit n; :mod:`uavmulti.sim.bitsets`); positions
are half-cell coordinates and grid-node ids (:mod:`uavmulti.lattice`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .bitsets import bools_of
from .coverage import EpisodeCoverage
from .rewards import Tally
from .sinr import SinrLog
from .users import users_at

__all__ = ["WorldState"]


@dataclass
class WorldState:
    """One episode's state. The env owns it; observation modes, policies, planners, metrics read it.

    What a planner reads: the users of slot t, ``users_at(t)``; the users a grid node covers in
    slot t at altitude level l, ``coverages[l].nodes([node], t)`` (bitsets; ``coverage`` is
    level 0, the only one without altitude levels); the users covered so far, ``tally.covered``;
    the UAVs' nodes, ``nodes``, their levels, ``level``, and the nodes hovered so far,
    ``visited`` (ground nodes: a climb or a descent hovers at the same point). Whether one
    coverage table serves every slot is ``coverage.static`` (not ``moving``: a line-of-sight
    draw per slot changes coverage with the users standing still).
    """

    t: int  # slots played so far (0 after reset)
    slots: int  # T
    pos: list[tuple[int, int]]  # K hover points, half-cell coordinates
    nodes: list[int]  # K grid-node ids of ``pos``
    xy0: np.ndarray  # (N, 2) users before slot 1, metres
    velocity: np.ndarray | None  # (N, 2) m/slot, None for stationary users
    jitter_cum: np.ndarray | None  # (T+1, N, 2) cumulative random walk, or None
    cluster: np.ndarray  # (N,) mixture component of each user
    visited: set[int]  # grid nodes hovered in a slot so far, by any UAV
    tally: Tally  # who was covered, the counts c_n, Jain's index
    newly: list[int]  # per slot played: the users first covered in it
    curve: list[int]  # per slot played: distinct users covered so far
    last_cov: list[int]  # per UAV: users it covered (served, with a capacity) in slot t
    last_revisit: list[bool]  # per UAV: its hover point of slot t had been visited before
    trajectory: list[list[tuple[int, int]]]  # start and each slot's K hover points
    coverage: EpisodeCoverage  # which users each grid node covers in each slot (level 0)
    #: per UAV: its altitude level (an index into the scenario's altitude levels); all 0 with
    #: one. The step replaces the list, never edits it (``levels_trajectory`` shares it)
    level: list[int] = field(default_factory=list)
    #: users on tracks (a mobility model): (T+1, N, 2) positions per slot, else None
    track: np.ndarray | None = None
    #: ``los: random``: the uniform draw u[t, n] per slot and user, (T+1, N), else None
    los_u: np.ndarray | None = None
    #: one coverage per altitude level (same users, that level's radius); ``(coverage,)`` with one
    coverages: tuple[EpisodeCoverage, ...] = ()
    #: the start and each slot's K levels
    levels_trajectory: list[list[int]] = field(default_factory=list)
    #: ``uavs.energy``: each UAV's battery left, joules (0: landed), else None
    energy: list[float] | None = None
    #: ``uavs.energy`` with charging points: the joules each UAV has charged so far, else None
    energy_charged: list[float] | None = None
    #: ``uavs.energy``: per UAV the first slot it spent landed (None: never), else None
    first_landed: list[int | None] | None = None
    #: ``uavs.energy``: per UAV the slots it spent landed so far, else None
    landed_slots: list[int] | None = None
    #: ``coverage.model: sinr``: the rates of the slots played (:mod:`uavmulti.sim.sinr`), else None
    sinr_log: SinrLog | None = None

    def __post_init__(self) -> None:
        if not self.level:
            self.level = [0] * len(self.pos)
        if not self.coverages:
            self.coverages = (self.coverage,)
        if not self.levels_trajectory:
            self.levels_trajectory = [self.level]

    @property
    def n_users(self) -> int:
        return int(self.xy0.shape[0])

    @property
    def n_uavs(self) -> int:
        return len(self.pos)

    @property
    def moving(self) -> bool:
        """Whether the users move in this episode (cluster drift, a random walk or a track)."""
        return self.velocity is not None or self.track is not None

    def landed(self) -> list[bool]:
        """Per UAV: its battery is empty (it covers nobody and only stays); all False without
        ``uavs.energy``."""
        e = self.energy
        return [False] * len(self.pos) if e is None else [x <= 0.0 for x in e]

    @property
    def distinct_users(self) -> int:
        return self.curve[-1] if self.curve else 0

    def users_at(self, t: int) -> np.ndarray:
        """Users' positions (N, 2) in slot t (any t: the whole episode is drawn at reset)."""
        return users_at(self.xy0, self.velocity, t, self.jitter_cum, self.track)

    @property
    def user_xy(self) -> np.ndarray:
        """Users' positions (N, 2) in slot t."""
        return self.users_at(self.t)

    def pos_array(self) -> np.ndarray:
        """(K, 2) int64 half-cell coordinates."""
        return np.array(self.pos, dtype=np.int64).reshape(-1, 2)

    def first_slot(self) -> np.ndarray:
        """(N,) int64: the slot in which each user was first covered, 0 = never."""
        out = np.zeros(self.n_users, dtype=np.int64)
        for t, b in enumerate(self.newly, start=1):
            if b:
                out[bools_of(b, self.n_users)] = t
        return out
