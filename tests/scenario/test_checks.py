"""The rules that relate several fields of a scenario (uavmulti.scenario.checks), at their edges."""

from __future__ import annotations

import pytest

from uavmulti.scenario import Scenario


def with_start(x: float, y: float) -> Scenario:
    """10 m side, 5 cells: the half cell is exactly 1 m, so x m is x half cells."""
    return Scenario.model_validate(
        {
            "name": "t/start",
            "area": {"side": 10, "cells_per_side": 5},
            "uavs": {"start": [[x, y]]},
            "users": {"count": 5, "clusters": [{"weight": 1.0, "mean": [5, 5], "std": 1}]},
        }
    )


def test_a_start_point_within_the_tolerance_of_a_hover_point_is_accepted() -> None:
    """A start point is a hover point when it lies less than 1e-6 half cells from one (on each
    axis): 0.5e-6 m from the corner (0, 0) is accepted; exactly 1e-6 m, and beyond, is not."""
    assert with_start(0.5e-6, 0.0).uavs.start == [(0.5e-6, 0.0)]
    assert with_start(1.0, 1.0 - 0.5e-6).uavs.start == [(1.0, 1.0 - 0.5e-6)]  # a centre
    for x, y in ((1e-6, 0.0), (0.0, 1e-6), (2e-6, 0.0)):
        with pytest.raises(ValueError, match=r"uavs.start\[0\]: .* is not a hover point"):
            with_start(x, y)
