"""A hand-made results file of a scenario family, shared by the tests of its readers: two
episodes, N = 40 (all covered, T = 5, one UAV) and N = 100 (50 covered, T = 9, two UAVs), so
Pr(U = N) = 1/2 and the mean covered share U / N = 3/4."""

from __future__ import annotations

from typing import Any

FAMILY = {
    "n_uavs": {"min": 1, "max": 2},
    "n_users": {"min": 40, "max": 100},
    "slots": {"min": 5, "max": 9},
}


def family_per() -> dict[str, list[Any]]:
    """The two episodes' per-episode lists, as ``evaluate`` writes a family's."""
    return {
        "seed": [0, 1],
        "scenario": ["fam#0", "fam#1"],
        "n_clusters": [1, 2],
        "n_users": [40, 100],
        "slots": [5, 9],
        "n_uavs": [1, 2],
        "distinct_users": [40, 50],
        "avg_delay": [3.0, 5.0],
        "fairness": [1.0, 0.5],
        "coverage_curve": [[10, 20, 30, 40, 40], [5, 10, 20, 30, 40, 45, 50, 50, 50]],
    }
