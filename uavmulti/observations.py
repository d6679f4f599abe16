"""Observations per UAV (SPEC §3), one class per named mode.

A mode builds its (shared) observation space once and turns the world's state into a stacked
array (K, *shape) at reset and after every slot; the env hands each UAV a view of its row.
Each call returns a *fresh* array (never mutated later), so the views given out stay valid.

``paper`` (the default): H rows, newest last, each row
``(x/L, y/L, users covered by this UAV in that slot / N, visited-before flag, remaining slots / T)``;
before H slots exist the window repeats its oldest row (the start state, covering nothing).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from gymnasium import spaces

from .config import Scenario
from .rewards import Tally, bools_of
from .users import users_at
from .world import Lattice

__all__ = ["WorldState", "ObservationMode", "PaperObservation", "OBSERVATION_MODES", "make_observation_mode"]


@dataclass
class WorldState:
    """The mutable state of one episode. The env owns it; observation modes, policies, metrics read it.

    Sets of users are bitsets (Python ints, user n = bit n); see :mod:`uavmulti.rewards`.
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
    last_cov: list[int]  # per UAV: users it covered in slot t (empty at t = 0)
    last_revisit: list[bool]  # per UAV: its hover point of slot t had been visited before
    trajectory: list[list[tuple[int, int]]]  # start and each slot's K hover points

    @property
    def n_users(self) -> int:
        return int(self.xy0.shape[0])

    @property
    def n_uavs(self) -> int:
        return len(self.pos)

    @property
    def distinct_users(self) -> int:
        return self.curve[-1] if self.curve else 0

    @property
    def user_xy(self) -> np.ndarray:
        """Users' positions (N, 2) in slot t."""
        return users_at(self.xy0, self.velocity, self.t, self.jitter_cum)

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


class ObservationMode:
    """Base of the observation modes. Subclasses set ``name`` and ``space``."""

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


class PaperObservation(ObservationMode):
    """The paper's state: the last H slots of (x/L, y/L, covered/N, visited-before, remaining/T).

    The rows of the whole episode live in one buffer (K, H-1+T+1, 5) allocated at reset, the
    first H rows being the start state; the observation after slot t is the view of rows
    t..t+H-1, so a step writes one row and copies nothing.
    """

    name = "paper"
    n_features = 5

    def __init__(self, scenario: Scenario, n_uavs: int, lattice: Lattice) -> None:
        super().__init__(scenario, n_uavs, lattice)
        self.history = scenario.observation.history
        # x/L, y/L, covered/N, visited ∈ {0,1}, remaining/T: all in [0, 1]
        self.space = spaces.Box(0.0, 1.0, shape=(self.history, self.n_features), dtype=np.float32)
        self._scale_xy = lattice.half / lattice.side
        self._buf = np.zeros((n_uavs, 0, self.n_features), dtype=np.float32)

    def reset(self, state: WorldState) -> np.ndarray:
        h, k = self.history, state.n_uavs
        self._buf = np.empty((k, h + state.slots, self.n_features), dtype=np.float32)
        sc = self._scale_xy
        self._buf[:, :h] = np.array([[x * sc, y * sc, 0.0, 0.0, 1.0] for x, y in state.pos], dtype=np.float32)[:, None, :]
        return self._buf[:, :h]

    def step(self, state: WorldState) -> np.ndarray:
        t, h, sc = state.t, self.history, self._scale_xy
        inv_n, rem = 1.0 / state.n_users, (state.slots - t) / state.slots
        self._buf[:, h - 1 + t] = [
            (x * sc, y * sc, c.bit_count() * inv_n, float(v), rem)
            for (x, y), c, v in zip(state.pos, state.last_cov, state.last_revisit)
        ]
        return self._buf[:, t : t + h]


#: Registered modes by name; extra modes register here.
OBSERVATION_MODES: dict[str, type[ObservationMode]] = {"paper": PaperObservation}


def make_observation_mode(scenario: Scenario, n_uavs: int, lattice: Lattice) -> ObservationMode:
    mode = scenario.observation.mode
    try:
        cls = OBSERVATION_MODES[mode]
    except KeyError:
        raise ValueError(
            f"observation.mode: {mode!r} is not available (known: {', '.join(sorted(OBSERVATION_MODES))})"
        ) from None
    return cls(scenario, n_uavs, lattice)
