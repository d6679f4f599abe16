"""The limits of a scenario: the memory estimate of one episode (checked against what an episode
really allocates), the budget and its variable, the float64 ranges, the truncated mixture."""

from __future__ import annotations

import gc
import math
import tracemalloc
from typing import Any

import numpy as np
import pytest

from uavmulti import lattice
from uavmulti.analysis.evaluation import run_episode
from uavmulti.envs.coverage import CoverageParallelEnv
from uavmulti.policies.base import make_policy
from uavmulti.scenario import Scenario, ScenarioError, bundled_scenarios, load_scenario
from uavmulti.scenario.checks import inside_mass
from uavmulti.scenario.limits import (
    DEFAULT_MEMORY_BUDGET_MB,
    MAX_RESAMPLE_ROUNDS,
    MEMORY_BUDGET_ENV,
    RESAMPLE_FAILURE_ODDS,
    episode_memory,
    memory_budget,
    min_inside_mass,
)
from uavmulti.sim import legality


def scenario(**kw: Any) -> Scenario:
    """One cluster at the centre; keyword sections are merged in."""
    data: dict[str, Any] = {
        "name": "t/limits",
        "users": {"count": 100, "clusters": [{"weight": 1.0, "mean": [500, 500], "std": 10}]},
    }
    for section, fields in kw.items():
        data.setdefault(section, {}).update(fields)
    return Scenario.model_validate(data)


def estimate(scn: Scenario) -> float:
    return math.fsum(p.bytes for p in episode_memory(scn))


def measured_peak(scn: Scenario) -> int:
    """Peak traced memory of building the env and playing one greedy episode."""
    lattice.move_table.cache_clear()
    for table in (legality.mask_table, legality.refusal_table, legality.legal_move_table):
        table.cache_clear()
    gc.collect()
    tracemalloc.start()
    try:
        env = CoverageParallelEnv(scn)
        run_episode(env, make_policy("greedy"), 0)
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


@pytest.mark.parametrize(
    "kw",
    [
        {},
        {"users": {"count": 5000}},
        {"area": {"cells_per_side": 40}},
        {"uavs": {"slots": 1500}, "observation": {"history": 20000}},
        {"uavs": {"count": 6, "slots": 300}, "observation": {"mode": "team"}},
        {"area": {"cells_per_side": 15}, "observation": {"mode": "map", "hotspot_prior": True}},
        {"users": {"count": 500, "mobility": {"speed": 2}}, "uavs": {"slots": 200}},
        {
            "users": {"count": 500, "mobility": {"speed": 1, "jitter_std": 2}},
            "uavs": {"slots": 500},
        },
        {"uavs": {"coverage_radius": 300}, "users": {"count": 800}},
        {
            "coverage": {"model": "a2g"},
            "uavs": {"altitudes": [60, 100, 140]},
            "users": {"count": 800},
        },
        {
            "coverage": {"model": "a2g", "los": "random"},
            "uavs": {"altitudes": [60, 100, 140], "slots": 200},
            "users": {"count": 500},
        },
        {
            "users": {"count": 500, "mobility": {"model": "random_waypoint", "speed": [5, 20]}},
            "uavs": {"slots": 300},
        },
        {
            "coverage": {"model": "a2g"},
            "users": {"count": 300, "mobility": {"model": "gauss_markov"}},
            "uavs": {"altitude": 100, "slots": 200},
        },
        {
            "coverage": {"model": "a2g"},
            "uavs": {"altitudes": [60, 140], "slots": 200},
            "users": {"count": 500, "mobility": {"speed": 2}},
        },
        {"uavs": {"capacity": 5, "count": 3}, "users": {"count": 2000}},
        {
            "area": {"buildings": {"file": "maps/downtown_1km"}},
            "coverage": {"model": "a2g", "max_path_loss_db": 88},
            "uavs": {"altitudes": [60, 100, 140]},
            "users": {"count": 800},
        },
        {
            "area": {"buildings": {"file": "maps/downtown_1km"}},
            "coverage": {"model": "a2g", "max_path_loss_db": 83},
            "uavs": {"altitude": 100, "slots": 100},
            "users": {"count": 300, "mobility": {"model": "random_waypoint", "speed": [5, 20]}},
        },
    ],
    ids=[
        "default",
        "users",
        "cells",
        "slots+history",
        "team",
        "map",
        "mobile",
        "jitter",
        "radius",
        "a2g-levels",
        "a2g-random-los",
        "random-waypoint",
        "gauss-markov-a2g",
        "drift-a2g-levels",
        "capacity",
        "buildings-levels",
        "buildings-moving",
    ],
)
def test_estimate_covers_what_an_episode_allocates(kw):
    scn = scenario(**kw)
    est, peak = estimate(scn), measured_peak(scn)
    assert peak <= est, f"estimate {est / 2**20:.2f} MiB below the measured {peak / 2**20:.2f} MiB"
    assert est <= 25 * peak + 2**20, "the estimate is far too pessimistic"


def test_every_bundled_scenario_is_far_below_the_budget():
    for name in bundled_scenarios():  # the city worlds: kilometres, thousands of users
        share = 0.4 if name.startswith("city/") else 0.01
        assert estimate(load_scenario(name)) < share * memory_budget(), name


@pytest.mark.parametrize(
    "section, field",
    [
        ("users", "count"),
        ("area", "cells_per_side"),
        ("uavs", "slots"),
        ("observation", "history"),
        ("uavs", "count"),
    ],
)
def test_each_size_is_bounded_by_the_budget_not_a_cap(monkeypatch, section, field):
    # the largest accepted value follows the budget: doubling the budget admits more
    def largest_accepted() -> int:
        lo, hi = 1, 2**62
        while lo < hi:
            mid = (lo + hi + 1) // 2
            try:
                scenario(**{section: {field: mid}})
                lo = mid
            except ValueError:
                hi = mid - 1
        return lo

    monkeypatch.setenv(MEMORY_BUDGET_ENV, "256")
    small = largest_accepted()
    monkeypatch.setenv(MEMORY_BUDGET_ENV, "1024")
    large = largest_accepted()
    assert 1 < small < large < 2**40
    with pytest.raises(ValueError, match=rf"{section}\.{field}: one episode would need about"):
        scenario(**{section: {field: large + 1}})


def test_budget_variable(monkeypatch):
    monkeypatch.delenv(MEMORY_BUDGET_ENV, raising=False)
    assert memory_budget() == DEFAULT_MEMORY_BUDGET_MB * 2**20
    big = {"users": {"count": 3_000_000}}
    with pytest.raises(ValueError, match="over the budget of 2 GiB") as info:
        scenario(**big)
    assert MEMORY_BUDGET_ENV in str(info.value) and "GiB of memory" in str(info.value)
    monkeypatch.setenv(MEMORY_BUDGET_ENV, "100000")
    assert scenario(**big).users.count == 3_000_000  # raised: accepted
    monkeypatch.setenv(MEMORY_BUDGET_ENV, "1")
    with pytest.raises(ValueError, match="over the budget of 1 MiB"):
        scenario(users={"count": 5000})
    for bad in ("lots", "-5", "0", "nan", "inf"):
        monkeypatch.setenv(MEMORY_BUDGET_ENV, bad)
        with pytest.raises(ScenarioError, match=MEMORY_BUDGET_ENV):
            memory_budget()
        with pytest.raises(ScenarioError) as info:
            load_scenario("paper/large_var_k4")
        assert f"large_var_k4.yaml: {MEMORY_BUDGET_ENV}={bad!r}: expected" in str(info.value)


@pytest.mark.parametrize(
    "kw, text",
    [
        ({"area": {"side": 1e80}}, "area.side: 1e+80 m is outside"),
        ({"area": {"side": 1e-80}}, "area.side: 1e-80 m is outside"),
        ({"uavs": {"coverage_radius": 1e-80}}, "uavs.coverage_radius"),
        ({"users": {"mobility": {"speed": 1e70}}}, "users.clusters[0], users.mobility: users can"),
        ({"reward": {"out_of_area_penalty": -1e80}}, "reward.out_of_area_penalty: magnitude"),
    ],
)
def test_numbers_that_break_float64_are_refused(kw, text):
    with pytest.raises(ValueError) as info:
        scenario(**kw)
    assert text in str(info.value)


def test_min_inside_mass_matches_its_definition():
    for n in (1, 100, 10**6):
        p = min_inside_mass(n)
        assert 0 < p < 0.05
        assert math.isclose(n * (1 - p) ** MAX_RESAMPLE_ROUNDS, RESAMPLE_FAILURE_ODDS, rel_tol=1e-9)
    assert min_inside_mass(10) < min_inside_mass(1000)


def test_inside_mass_of_a_corner_cluster():
    # a cluster on a corner keeps a quarter of its mass inside, whatever σ (until σ ≫ L)
    scn = scenario(users={"clusters": [{"weight": 1.0, "mean": [0, 0], "std": 10}]})
    assert math.isclose(inside_mass(scn), 0.25, rel_tol=1e-12)
    point = scenario(users={"clusters": [{"weight": 1.0, "mean": [0, 1000], "variance": 0}]})
    assert inside_mass(point) == 1.0


@pytest.mark.parametrize("std", [300.0, 1500.0])
def test_accepted_low_mass_mixture_samples(std):
    from uavmulti.sim.users import mixture_of, sample_users

    scn = scenario(users={"clusters": [{"weight": 1.0, "mean": [0, 0], "std": std}]})
    xy, _ = sample_users(np.random.default_rng(0), 100, mixture_of(scn))
    assert ((xy >= 0) & (xy <= 1000)).all()


def part(scn: Scenario, name: str) -> float:
    (bytes_,) = [p.bytes for p in episode_memory(scn) if p.name == name]
    return bytes_


# The parts below are the module docstring's formulas worked by hand for the helper's world:
# side 1000 m, 10 cells (n = 20, G = 441 nodes, half cell 50 m), R = 50 m (r = 1 half cell),
# T = 67 slots, one UAV.


@pytest.mark.parametrize(
    "n_users, expected",
    [
        # B = 44.5; C = 16, h = π·1.5² = 2.25π; N·h = 706.9 > G: min(G, N·h) = 441
        (100, 45 * 100 * 16 + 72 * 100 * 2.25 * math.pi + 8 * 441 + 441 * 44.5),
        # B = 33.25; N·h = 22.5π = 70.7 < G: min(G, N·h) = 22.5π
        (10, 45 * 10 * 16 + 72 * 10 * 2.25 * math.pi + 8 * 441 + 22.5 * math.pi * 33.25),
    ],
)
def test_the_coverage_table_part_is_the_documented_formula(n_users, expected):
    scn = scenario(users={"count": n_users})
    assert part(scn, "coverage table") == pytest.approx(expected, rel=1e-12)


def test_the_moving_coverage_part_along_the_diagonal():
    """Drifting users at 30 m/slot: v·T = 2010 m is longer than the diagonal bound
    √2·(L + 2R) = 1100√2 m, so the path length is the latter; S = min(21, ⌈2110/50⌉ + 2) = 21;
    h' = A + p + 1 with reach (R + 1 m)/(l/2) = 1.02 half cells; 9·K·(T+1) = 612 > G."""
    length = 1100 * math.sqrt(2) / 50  # half cells
    near = 2 * 1.02 * length + math.pi * 1.02**2 + (length + math.pi * 1.02) + 1
    expected = (
        80 * 100 * 21**2 + 20 * 100 * near * 68 + 100 * near * (130 + 44.5 / 2) + 441 * 68 * 52.5
    )
    fast = scenario(users={"mobility": {"speed": 30}})
    assert part(fast, "moving coverage") == pytest.approx(expected, rel=1e-12)
    # beyond the diagonal (and S at the grid's side) the speed no longer grows the estimate
    faster = scenario(users={"mobility": {"speed": 60}})
    assert part(faster, "moving coverage") == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize(
    "prior, expected",
    [(False, 441 * (12 * 3 * 5 + 40 + 10 * 5)), (True, 441 * (12 * 3 * 6 + 40 + 10 * 6 + 36_000))],
)
def test_the_map_observation_part_is_the_documented_formula(prior, expected):
    """12·K·C'·G + 40·G + 10·C'·G (+ 36 000·G for the prior), K = 3, C' = 5 (6 with the prior)."""
    scn = scenario(uavs={"count": 3}, observation={"mode": "map", "hotspot_prior": prior})
    assert part(scn, "map observations") == expected


def test_the_reach_limit_is_exact_for_truncated_users():
    """Users of ``resample`` (the default) stay inside their area: their reach is the cluster
    mean plus speed·T, no σ. With a half cell of 2⁻¹¹ m the limit is 2⁵³ half cells = 2⁴² m
    (positions stay exact); a reach of exactly 2⁴² m is accepted, 1 m more is not."""
    side = 2.0**-10
    limit, mean = 2.0**42, side / 2
    assert (limit - mean) + mean == limit  # exact in float64

    def world(speed: float) -> Scenario:
        return scenario(
            area={"side": side, "cells_per_side": 1},
            uavs={"slots": 1, "coverage_radius": side},
            users={
                "count": 10,
                "mobility": {"speed": speed},
                "clusters": [{"weight": 1.0, "mean": [mean, mean], "std": side / 10}],
            },
        )

    assert world(limit - mean).users.mobility.speed == limit - mean
    with pytest.raises(ValueError, match=r"users.clusters\[0\], users.mobility: users can get"):
        world(limit - mean + 1.0)
