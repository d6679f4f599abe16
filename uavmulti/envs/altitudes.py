"""Altitude levels and batteries as agents see them: the normalised altitude of each level,
the battery fraction left (:class:`EnergyView`).

With a list of A ≥ 2 altitudes (``uavs.altitudes``) every observation mode and the state show a
UAV's altitude as h / max(altitudes) ∈ (0, 1]: the ratio of the physical heights survives, and
0 never names a level, so a map can use it for "no UAV here". With fewer than two levels nothing
is shown (the spaces are those of a scenario without altitudes).

:func:`radio_setup` names what the env's spaces and ``info`` are built on (the action count,
the altitude levels shown, whether a capacity is reported): every draw of a scenario family must
have the same.
"""

from __future__ import annotations

from ..scenario import Scenario
from ..sim.energy import battery_fractions, battery_joules
from ..sim.state import WorldState
from ..sim.step import WorldRules

__all__ = ["EnergyView", "altitude_fractions", "radio_setup", "setup_text"]


class EnergyView:
    """The batteries as the observation modes show them (``uavs.energy``): each UAV's battery
    left as a fraction of the battery, in [0, 1]. ``on`` is False without ``uavs.energy``
    (nothing is shown)."""

    def __init__(self, scenario: Scenario) -> None:
        cfg = scenario.uavs.energy
        self.on = cfg is not None
        #: the battery, joules (1.0 without ``uavs.energy``)
        self.battery = battery_joules(cfg) if cfg is not None else 1.0

    def fractions(self, state: WorldState) -> list[float]:
        """Per UAV its battery fraction left (1.0 each without batteries in the state)."""
        if state.energy is None:
            return [1.0] * state.n_uavs
        return battery_fractions(state.energy, self.battery)


def altitude_fractions(scenario: Scenario) -> tuple[float, ...]:
    """Per altitude level the normalised altitude h / max(altitudes); empty with fewer than two
    levels (nothing is shown)."""
    if scenario.n_levels < 2:
        return ()
    levels = scenario.altitude_levels
    top = max(levels)
    return tuple(float(h) / top for h in levels)


def radio_setup(scn: Scenario, rules: WorldRules) -> tuple[int, tuple[float, ...], bool]:
    """What the spaces and ``info`` are built on: the number of actions, the altitude levels
    (none shown with one), whether a capacity is reported."""
    levels = scn.altitude_levels if rules.n_levels > 1 else ()
    return rules.n_actions, levels, rules.capacity is not None


def setup_text(setup: tuple[int, tuple[float, ...], bool]) -> str:
    """``radio_setup`` in words, for error messages."""
    n, levels, capacity = setup
    alt = f"altitudes {list(levels)}" if levels else "one altitude"
    return f"{n} actions, {alt}, {'a' if capacity else 'no'} capacity"
