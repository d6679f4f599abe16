"""Helpers for the radio tests: small scenarios with a channel, and hand-made worlds on them."""

from __future__ import annotations

from typing import Any

import numpy as np

from uavmulti.scenario import Scenario
from uavmulti.sim.rewards import Tally
from uavmulti.sim.state import WorldState
from uavmulti.sim.step import WorldRules


def merge(base: dict[str, Any], extra: dict[str, Any]) -> dict[str, Any]:
    out = dict(base)
    for k, v in extra.items():
        out[k] = merge(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else v
    return out


def radio_scenario(**sections: Any) -> Scenario:
    """12 users in two clusters (std 80 m) near the centre, L = 1000 m, 10 cells, T = 8; the
    ``sections`` are merged in (``coverage={"model": "a2g"}``, ``uavs={"altitude": 100}``...)."""
    data: dict[str, Any] = {
        "name": "test/radio",
        "uavs": {"slots": 8},
        "users": {
            "count": 12,
            "clusters": [
                {"weight": 0.5, "mean": [450.0, 480.0], "std": 80.0},
                {"weight": 0.5, "mean": [580.0, 540.0], "std": 80.0},
            ],
        },
    }
    return Scenario.model_validate(merge(data, sections))


def a2g(los: str = "mean", environment: str = "urban", **uavs: Any) -> dict[str, Any]:
    """The sections of an air-to-ground scenario (100 dB at 2 GHz)."""
    uavs = uavs or {"altitude": 100}
    return {"coverage": {"model": "a2g", "environment": environment, "los": los}, "uavs": uavs}


def hand_world(
    rules: WorldRules,
    xy0: np.ndarray,
    pos: list[tuple[int, int]],
    *,
    level: list[int] | None = None,
    track: np.ndarray | None = None,
    los_u: np.ndarray | None = None,
) -> WorldState:
    """A reset world of ``rules`` with these users (stationary, or on ``track``), UAVs at ``pos``
    (half-cell coordinates) and levels, and these line-of-sight draws."""
    world = rules.reset(np.random.default_rng(0))
    xy0 = np.asarray(xy0, dtype=np.float64)
    n = rules.lattice.n
    covs = rules.episode_coverages(xy0, None, None, track, los_u)
    world.xy0, world.velocity, world.jitter_cum, world.track, world.los_u = (
        xy0,
        None,
        None,
        track,
        los_u,
    )
    world.cluster = np.zeros(len(xy0), dtype=np.int64)
    world.tally = Tally(len(xy0))
    world.coverages, world.coverage = covs, covs[0]
    world.pos = list(pos)
    world.nodes = [x * (n + 1) + y for x, y in pos]
    world.trajectory = [world.pos]
    world.level = list(level) if level is not None else [rules.start_level] * len(pos)
    world.levels_trajectory = [world.level]
    world.last_revisit = [False] * len(pos)
    return world


#: Three altitude levels (metres) of the level tests.
LEVELS = [60, 100, 140]


def level_rules(**extra: Any) -> WorldRules:
    """The rules of an air-to-ground scenario with :data:`LEVELS` (start at 100 m); ``extra``
    sections are merged into it (``uavs={"count": 2}``)."""
    sections = a2g("mean", altitudes=LEVELS, altitude=100)
    for key, value in extra.items():
        sections.setdefault(key, {}).update(value)
    return WorldRules.from_scenario(radio_scenario(**sections))
