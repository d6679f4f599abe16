"""argparse types: each refuses a bad value with a one-line message; imports nothing from the package.

The lowest layer, so that every command-line parser (``uavmulti`` in :mod:`uavmulti.cli` and the
``sweep`` commands of :mod:`uavmulti.experiments.command`) shares one definition. argparse puts
the option's name in front (``--seed: expected a non-negative integer, got -5``, see
:class:`uavmulti.cli.app._Parser`), so every type error names its option.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable

__all__ = ["non_negative_float", "non_negative_int", "positive_float", "positive_int"]


def _int(text: str, what: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}") from None


def positive_int(text: str) -> int:
    """An integer >= 1 (a count of episodes, UAVs, workers)."""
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


def _float(text: str, parse_what: str, range_what: str, ok: Callable[[float], bool]) -> float:
    """``text`` as a finite float for which ``ok`` holds (NaN fails every comparison)."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected {parse_what}, got {text!r}") from None
    if not ok(v) or math.isinf(v):
        raise argparse.ArgumentTypeError(f"expected {range_what}, got {text!r}")
    return v


def positive_float(text: str) -> float:
    """A finite number > 0."""
    return _float(text, "a positive number", "a positive number", lambda v: v > 0)


def non_negative_float(text: str) -> float:
    """A finite number >= 0 (a weight that may be zero)."""
    return _float(text, "a number >= 0", "a finite number >= 0", lambda v: v >= 0)
