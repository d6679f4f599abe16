"""Altitude levels as agents see them: the normalised altitude of each level.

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
from ..sim.step import WorldRules

__all__ = ["altitude_fractions", "radio_setup", "setup_text"]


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
