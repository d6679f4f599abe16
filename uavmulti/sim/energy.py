"""UAV energy (``uavs.energy``): the rotary-wing propulsion power and a battery drawn slot by slot.

:func:`propulsion_power` is the rotary-wing model of Zeng, Xu and Zhang ("Energy minimization
for wireless communication with rotary-wing UAV", IEEE Trans. Wireless Commun. 18(4), 2019,
Eq. 12) with their default parameters (:data:`ROTARY_WING`, their Table I)::

    P(v) = P0 (1 + 3v²/U_tip²) + Pi (√(1 + v⁴/(4v0⁴)) − v²/(2v0²))^½ + ½ d0 ρ s A v³

blade profile, induced and parasite power; ``P(0) = P0 + Pi = 168.49 W`` is hovering.

**A slot's energy** (:class:`EnergyModel`). A slot lasts τ seconds: ``uavs.energy.slot_s``, or,
when not given, the flight time of the longest move, one cell side l at ``speed_mps`` v
(τ = l / v; 10 s on the paper's 100 m cells at 10 m/s). A UAV that moves a distance d in a slot
(l axially, l/√2 diagonally, 0 for a stay, a refused move, a climb or a descent) flies d / v
seconds at P(v) and hovers the rest::

    e = P(v) · d / v + P(0) · (τ − d / v)      joules

**The battery** holds ``battery_wh`` · 3600 J. Each slot draws its e; the slot in which the
battery reaches zero is still flown in full (a reserve: the energy used is capped at the
battery). From the next slot on the UAV has landed: it covers nobody, only ``stay`` is legal
(:func:`uavmulti.sim.legality.ground_masks`) and it draws nothing; the episode goes on for the
others and still lasts T slots. Climbs and descents cost hover energy (no vertical model).

**Charging points** (``uavs.energy.charging_points``, ``charge_w``): a UAV that hovers a whole
slot at one (:meth:`EnergyModel.charges`), flying or landed there, gains ``charge_w`` · τ
instead of drawing, up to the battery; a UAV landed on one so flies again from the slot after.
The planners' rules: :meth:`EnergyModel.slots_at` (the slots a battery leaves at a destination)
and :meth:`EnergyModel.empties` (a move that lands a UAV a stay would keep flying).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..lattice import MOVES, N_ACTIONS

__all__ = [
    "ROTARY_WING",
    "EnergyModel",
    "RotaryWing",
    "battery_fractions",
    "battery_joules",
    "min_power_speed",
    "propulsion_power",
]


@dataclass(frozen=True)
class RotaryWing:
    """The parameters of the rotary-wing power model (Zeng, Xu and Zhang 2019, Table I)."""

    p0: float = 79.86  # W, blade profile power in hover
    pi: float = 88.63  # W, induced power in hover
    u_tip: float = 120.0  # m/s, rotor blade tip speed
    v0: float = 4.03  # m/s, mean rotor induced velocity in hover
    d0: float = 0.6  # fuselage drag ratio
    rho: float = 1.225  # kg/m³, air density
    s: float = 0.05  # rotor solidity
    area: float = 0.503  # m², rotor disc area


#: The paper's defaults.
ROTARY_WING = RotaryWing()


def propulsion_power(v: Any, params: RotaryWing = ROTARY_WING) -> Any:
    """P(v) in watts at horizontal speed ``v`` m/s (a float, or an array elementwise)."""
    p = params
    v2 = np.square(np.asarray(v, dtype=np.float64))
    blade = p.p0 * (1.0 + 3.0 * v2 / p.u_tip**2)
    induced = p.pi * np.sqrt(np.sqrt(1.0 + v2 * v2 / (4.0 * p.v0**4)) - v2 / (2.0 * p.v0**2))
    parasite = 0.5 * p.d0 * p.rho * p.s * p.area * v2 * np.sqrt(v2)
    out = blade + induced + parasite
    return float(out) if np.ndim(out) == 0 else out


def min_power_speed(params: RotaryWing = ROTARY_WING) -> float:
    """The speed (m/s) at which P(v) is least, by golden-section search on [0, 60] m/s (P is
    unimodal there)."""
    lo, hi = 0.0, 60.0
    r = (math.sqrt(5.0) - 1.0) / 2.0
    while hi - lo > 1e-9:
        a, b = hi - r * (hi - lo), lo + r * (hi - lo)
        if propulsion_power(a, params) < propulsion_power(b, params):
            hi = b
        else:
            lo = a
    return 0.5 * (lo + hi)


def battery_joules(cfg: Any) -> float:
    """The battery of ``uavs.energy`` in joules (``battery_wh`` · 3600)."""
    return float(cfg.battery_wh) * 3600.0


def battery_fractions(left: list[float], battery_j: float) -> list[float]:
    """Each UAV's battery left, ``left`` joules, as a fraction of ``battery_j``, in [0, 1]."""
    return [e / battery_j for e in left]


@dataclass(frozen=True)
class EnergyModel:
    """The energy rule of one scenario (module docstring): battery, slot duration, the energy
    each action draws in a slot and the charging points."""

    battery_j: float
    slot_s: float
    speed: float  # m/s
    #: joules a slot of each action draws (a move as carried out; a refused one is a stay)
    per_action: tuple[float, ...]
    #: the grid-node ids of ``uavs.energy.charging_points``
    charging: frozenset[int] = frozenset()
    #: joules a slot hovering at a charging point adds (``charge_w`` · τ; 0 without points)
    charge_j: float = 0.0

    @classmethod
    def from_config(
        cls, cfg: Any, cell: float, n_actions: int, charging: tuple[int, ...] = ()
    ) -> EnergyModel:
        """From ``uavs.energy`` (``battery_wh``, ``speed_mps``, ``slot_s``, ``charge_w``), the
        cell side l and the charging points' grid nodes."""
        v = float(cfg.speed_mps)
        tau = float(cfg.slot_s) if cfg.slot_s is not None else cell / v
        half = cell / 2.0
        dist = [float(math.hypot(*(MOVES[a] * half))) for a in range(N_ACTIONS)]
        dist += [0.0] * (n_actions - N_ACTIONS)  # climb, descend: hover energy
        p_move, p_hover = propulsion_power(v), propulsion_power(0.0)
        per = tuple(p_move * (d / v) + p_hover * (tau - d / v) for d in dist)
        charge = float(cfg.charge_w) * tau if charging and cfg.charge_w is not None else 0.0
        return cls(battery_joules(cfg), tau, v, per, frozenset(charging), charge)

    def charges(self, node: int, action: int, refused: bool) -> bool:
        """Whether a UAV at ``node`` after a slot of ``action`` (``refused``: not carried out)
        hovered the whole slot at a charging point: it stayed there (a stay, a refused move, a
        climb or a descent, or a landed UAV's slot)."""
        return node in self.charging and (refused or self.per_action[action] == self.per_action[0])

    def draw(
        self,
        left: list[float],
        actions: Any,
        refused: Any,
        nodes: Any = None,
        charged: list[float] | None = None,
    ) -> list[float]:
        """The batteries after a slot: each UAV still flying (``left`` > 0) draws its action's
        energy (a stay's where the move was refused), down to 0 at least; a landed one nothing;
        a UAV that hovered the slot at a charging point (:meth:`charges`; ``nodes``: the slot's
        grid nodes), flying or landed, gains :attr:`charge_j` instead, up to the battery, and
        ``charged`` (per UAV, joules gained so far) records what it gained."""
        if self.charging and nodes is not None and not self.charging.isdisjoint(nodes):
            return self._draw_charging(left, actions, refused, nodes, charged)
        per = self.per_action
        stay = per[0]
        out = []
        for e, a, ref in zip(left, actions, refused, strict=True):
            if e > 0.0:
                e -= stay if ref else per[a]
                if e < 0.0:
                    e = 0.0
            out.append(e)
        return out

    def _draw_charging(
        self, left: list[float], actions: Any, refused: Any, nodes: Any, charged: Any
    ) -> list[float]:
        """:meth:`draw` where some UAV is at a charging point."""
        per, gain, full, points = self.per_action, self.charge_j, self.battery_j, self.charging
        stay, out = per[0], []
        for i, (e, a, ref, q) in enumerate(zip(left, actions, refused, nodes, strict=True)):
            # hovered there (or landed there): charges (a UAV off the points asks nothing)
            if q in points and self.charges(q, a, ref or e <= 0.0):
                new = e + gain if e + gain < full else full
                if charged is not None:
                    charged[i] += new - e
                out.append(new)
            elif e > 0.0:
                cost = stay if ref else per[a]
                out.append(e - cost if e - cost > 0.0 else 0.0)
            else:
                out.append(e)
        return out

    def fractions(self, left: list[float]) -> list[float]:
        """Each UAV's battery left as a fraction of the battery (:func:`battery_fractions`)."""
        return battery_fractions(left, self.battery_j)

    def empties(self, left: float, node: int, action: int, refused: bool = False) -> bool:
        """Whether a UAV flying with ``left`` joules at ``node`` lands after a slot of
        ``action`` while hovering there would have kept it flying: the one test of the
        planners' energy rule (a landed UAV, or one that lands whatever it does, empties
        nothing)."""
        if left <= 0.0:
            return False
        stay_ok = self.charges(node, 0, False) or left - self.per_action[0] > 0.0
        cost = self.per_action[0] if refused else self.per_action[action]
        return stay_ok and left - cost <= 0.0 and not self.charges(node, action, refused)

    def slots_at(self, left: Any, travel: Any) -> np.ndarray:
        """The slots a UAV with ``left`` joules still covers at a destination ``travel``
        slots away (broadcast; int64): it moves ``travel`` slots, each drawing the dearest
        move's energy (the bound the planners take), then hovers; the slot it
        arrives in counts, and so does the slot in which the battery empties (flown in full).
        0 where it lands on the way. With ``travel`` 0: ⌈left / hover⌉. Charging on the way or
        at the destination is not counted (a lower bound with charging points)."""
        e = np.asarray(left, dtype=np.float64)
        d = np.asarray(travel, dtype=np.int64)
        move, hover = max(self.per_action[1:N_ACTIONS]), self.per_action[0]
        after = e - d * move  # joules left after the travel (the arrival slot included)
        arrive = e - np.maximum(d - 1, 0) * move > 0.0  # flying at the start of the arrival slot
        hover_slots = np.ceil(np.maximum(after, 0.0) / hover).astype(np.int64)
        out = np.where(d > 0, 1 + hover_slots, hover_slots)
        return np.where(arrive & (e > 0.0), out, 0)
