"""argparse types of the command line: each refuses a bad value with a one-line message.

argparse puts the option's name in front (``--seed: expected a non-negative integer, got -5``,
see :class:`uavmulti.cli.app._Parser`), so every type error names its option.
:func:`check_team_size` is the one check of ``--n-uavs`` against a scenario family.
"""

from __future__ import annotations

import argparse
import math
from typing import Any

from .errors import CLIError

__all__ = ["check_team_size", "non_negative_int", "positive_float", "positive_int"]


def _int(text: str, what: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}") from None


def positive_int(text: str) -> int:
    v = _int(text, "a positive integer")
    if v < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {v}")
    return v


def non_negative_int(text: str) -> int:
    """An integer >= 0 (a seed, a count that may be zero)."""
    v = _int(text, "a non-negative integer")
    if v < 0:
        raise argparse.ArgumentTypeError(f"expected a non-negative integer, got {v}")
    return v


def positive_float(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}") from None
    if not v > 0 or math.isinf(v):
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}")
    return v


def check_team_size(scenario: Any, n_uavs: int | None, option: str = "--n-uavs") -> None:
    """Refuse a team size that a scenario family never draws (a one-line
    :class:`~uavmulti.cli.errors.CLIError` naming ``option`` and the family's range). A single
    scenario takes any team size >= 1, and so does a family when ``n_uavs`` is None."""
    from ..scenario import ScenarioFamily

    if n_uavs is None or not isinstance(scenario, ScenarioFamily):
        return
    team = scenario.family.uavs
    if team.why_not(n_uavs) is not None:
        raise CLIError(
            f"{option} {n_uavs}: the scenario family {scenario.name} draws {team.describe()} "
            "UAVs; give one of those team sizes"
        )
