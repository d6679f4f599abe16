"""The env's global state (``state()``, for centralised critics): its layout and its vector.

A float32 vector in ``Box(0, 1)``: ``[0:2K]`` every UAV's position ``(x/L, y/L)`` in UAV order;
``[2K]`` distinct users covered so far by the team / N; ``[2K+1]`` the remaining energy
(T − t)/T (with ``uavs.energy``: the UAVs' mean battery fraction left); ``[2K+2 : 2K+2+P]`` a
flag per hover point (:meth:`uavmulti.lattice.Lattice.points` order): 1 once hovered; then, with
A > 1 altitude levels, every UAV's normalised altitude in UAV order (K floats); then, with
``uavs.energy``, every UAV's battery fraction left in UAV order (K floats). A scenario family's
smaller team leaves the missing UAVs' entries 0. The layout is fixed when the env is built.
"""

from __future__ import annotations

import numpy as np
from gymnasium import spaces

from ..lattice import Lattice
from ..sim.state import WorldState
from ..sim.step import WorldRules

__all__ = ["GlobalState"]


class GlobalState:
    """The layout of ``state()`` for K UAVs on a lattice of P hover points (module docstring)."""

    def __init__(
        self, k: int, n_points: int, alt_norm: tuple[float, ...], with_energy: bool
    ) -> None:
        self.k = k
        self.n_points = n_points
        #: the normalised altitude per level, or () without altitude levels
        self.alt_norm = alt_norm
        self.alt0 = 2 * k + 2 + n_points
        self.energy0 = self.alt0 + (k if alt_norm else 0)
        self.with_energy = with_energy
        size = self.energy0 + (k if with_energy else 0)
        self.space = spaces.Box(0.0, 1.0, shape=(size,), dtype=np.float32)

    def vector(
        self, st: WorldState, rules: WorldRules, lattice: Lattice, point_of_node: np.ndarray
    ) -> np.ndarray:
        """The state of ``st`` (played by ``rules`` on ``lattice``; ``point_of_node`` maps a
        grid node to its hover point's index): a fresh float32 array in :attr:`space`."""
        k = self.k
        out = np.zeros(self.space.shape, dtype=np.float32)
        out[: 2 * len(st.pos)] = np.asarray(st.pos, dtype=np.float64).ravel() * (
            lattice.half / lattice.side
        )
        out[2 * k] = st.tally.covered.bit_count() / st.n_users
        out[2 * k + 1] = rules.energy_left(st, st.slots)
        if st.visited:
            out[2 * k + 2 + point_of_node[list(st.visited)]] = 1.0
        if self.alt_norm:
            a0 = self.alt0
            out[a0 : a0 + len(st.level)] = [self.alt_norm[lv] for lv in st.level]
        if self.with_energy:
            fr = rules.energy_fractions(st)
            if fr is not None:
                out[self.energy0 : self.energy0 + len(fr)] = fr
        return out
