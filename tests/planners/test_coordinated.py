"""The coordinated planner's choices on hand-worked small worlds (1 km, 100 m cells, R = 50 m):
the value of a destination (users a UAV can still collect there per slot spent), claims over a
region's users, the battery, and covering on the way.

Users are drawn i.i.d. from the clusters, so each test pins its draw by a seed and first checks
the counts the hand-worked numbers rest on."""

from __future__ import annotations

from typing import Any

import numpy as np

from uavmulti.envs.coverage import CoverageParallelEnv
from uavmulti.planners.coordinated import DEFAULT_DETOUR, CoordinatedPlanner, Decision
from uavmulti.planners.planning import PlanningView
from uavmulti.scenario.schema import build_scenario


def world(
    clusters: list[dict[str, Any]], start: list[list[float]], n: int, slots: int = 40
) -> CoverageParallelEnv:
    data = {
        "name": "test/coordinated_planner",
        "uavs": {"count": len(start), "start": start, "slots": slots},
        "users": {"count": n, "clusters": clusters},
    }
    return CoverageParallelEnv(build_scenario(data, source="test"))


def first_slot(env: CoverageParallelEnv, seed: int, **options: Any) -> list[Decision]:
    env.reset(seed=seed)
    planner = CoordinatedPlanner(PlanningView(env), radius=env.radius, **options)
    return planner.decide(0)


def target_xy(env: CoverageParallelEnv, d: Decision) -> tuple[float, float]:
    assert d.target is not None
    xy = PlanningView(env).grid_xy[d.target]
    return float(xy[0]), float(xy[1])


def counts_at(env: CoverageParallelEnv, points: list[tuple[float, float]]) -> list[int]:
    """Users exactly at each point (the clusters below have σ = 0)."""
    assert env.world is not None
    xy = env.world.users_at(0)
    return [int((np.abs(xy - p).sum(axis=1) < 1e-9).sum()) for p in points]


def test_the_nearer_big_cluster() -> None:
    # A (300, 300): 6 slots away; B (900, 900): the same users 18 slots away; C (0, 500): 5 slots,
    # half the users. Per slot spent (travel + one slot there): A 40/7 = 5.7, B 40/19 = 2.1,
    # C 20/6 = 3.3, so A.
    a, b, c = (300.0, 300.0), (900.0, 900.0), (0.0, 500.0)
    env = world(
        [
            {"weight": 0.4, "mean": list(a), "std": 0},
            {"weight": 0.4, "mean": list(b), "std": 0},
            {"weight": 0.2, "mean": list(c), "std": 0},
        ],
        start=[[0, 0]],
        n=100,
    )
    dec = first_slot(env, 0)
    na, nb, nc = counts_at(env, [a, b, c])
    assert na / 7 > max(nb / 19, nc / 6)  # the draw keeps the hand-worked order
    assert target_xy(env, dec[0]) == a and dec[0].mode == "travel"


def _spread_and_far() -> tuple[CoverageParallelEnv, tuple[float, float], tuple[float, float]]:
    a, b = (300.0, 300.0), (900.0, 900.0)
    env = world(
        [
            {"weight": 0.5, "mean": list(a), "std": 60},
            {"weight": 0.5, "mean": list(b), "std": 0},
        ],
        start=[[0, 0], [0, 0]],
        n=100,
    )
    return env, a, b


def test_two_uavs_from_one_point_split_over_the_region_not_the_point() -> None:
    # A's users spread over several hover points 2R apart (σ 60 m), all within 300 m of its
    # centre; B is one point 18 slots away. The first UAV takes A and claims what it can collect
    # there in the battery (all of A); the second finds only A's leftovers beside it, and goes to B.
    env, a, b = _spread_and_far()
    dec = first_slot(env, 3)
    xy = [target_xy(env, d) for d in dec]
    assert np.hypot(xy[0][0] - a[0], xy[0][1] - a[1]) <= 300
    assert xy[1] == b


def test_a_region_one_uav_cannot_finish_in_time_gets_a_second_one() -> None:
    # 380-odd users spread around A (σ 100 m), 12 slots: the first UAV, 6 slots away, has 7
    # slots there and claims only what its 7 best points hold; the rest is still worth more to
    # the second UAV than B (50 users that neither can reach: 18 slots away)
    a = (300.0, 300.0)
    env = world(
        [
            {"weight": 0.88, "mean": list(a), "std": 100},
            {"weight": 0.12, "mean": [900, 900], "std": 0},
        ],
        start=[[0, 0], [0, 0]],
        n=400,
        slots=12,
    )
    dec = first_slot(env, 2)
    xy = [target_xy(env, d) for d in dec]
    assert xy[0] != xy[1] and all(np.hypot(x - a[0], y - a[1]) <= 300 for x, y in xy)


FAR = [(800.0, 800.0), (900.0, 800.0), (800.0, 900.0), (900.0, 900.0)]
NEAR = (200.0, 0.0)


def _battery_world(slots: int) -> CoverageParallelEnv:
    far = [{"weight": 0.2225, "mean": list(p), "std": 0} for p in FAR]
    return world(
        [*far, {"weight": 0.11, "mean": list(NEAR), "std": 0}], start=[[0, 0]], n=400, slots=slots
    )


def test_the_battery_decides_between_a_far_region_and_a_near_cluster() -> None:
    # FAR: four points 100 m apart (one region), 16 slots away; NEAR: 2 slots away.
    # A long battery collects all of FAR in 4 slots there: F/(16 + 4); a battery of 17 slots leaves
    # 2 slots there, the best two points: F2/(16 + 2); NEAR: n/(2 + 1).
    env = _battery_world(60)
    long_ = first_slot(env, 1)
    *far, near = counts_at(env, [*FAR, NEAR])
    top2 = sum(sorted(far, reverse=True)[:2])
    assert sum(far) / 20 > near / 3 > top2 / 18  # the draw keeps the hand-worked order
    assert target_xy(env, long_[0]) == FAR[0]
    env = _battery_world(17)
    short = first_slot(env, 1)
    assert counts_at(env, [*FAR, NEAR]) == [*far, near]  # the same draw
    assert target_xy(env, short[0]) == NEAR


def test_a_target_out_of_reach_of_the_battery_is_dropped() -> None:
    # only FAR has users, 16 slots away, and the battery is 10 slots: no destination is worth
    # anything; the UAV still heads for the nearest uncovered user rather than idle
    env = world([{"weight": 1.0, "mean": list(FAR[0]), "std": 0}], start=[[0, 0]], n=50, slots=10)
    env.reset(seed=0)
    planner = CoordinatedPlanner(PlanningView(env), radius=env.radius)
    v = planner.view
    states = np.array(v.states(), dtype=np.int64)
    free = ~np.zeros(v.words, dtype=np.uint64)
    counts = planner._counts(free, 1)
    dest, _ = planner._destinations(counts)
    targets, rates = planner._assign(states, dest, counts, free, 0)
    assert dest.size > 0 and targets == [None] and rates.tolist() == [0.0]
    dec = planner.decide(0)
    assert dec[0].mode == "travel" and target_xy(env, dec[0]) == FAR[0]


def _detour_world() -> tuple[CoverageParallelEnv, tuple[float, float]]:
    # the big cluster 8 slots east; a few users one slot north, off the shortest path
    big, aside = (800.0, 0.0), (0.0, 100.0)
    env = world(
        [
            {"weight": 0.96, "mean": list(big), "std": 0},
            {"weight": 0.04, "mean": list(aside), "std": 0},
        ],
        start=[[0, 0]],
        n=100,
    )
    return env, aside


def test_a_uav_does_not_turn_aside_for_a_few_users_on_its_way() -> None:
    # rate at the big cluster: its users / (8 + 1) slots (about 10 a slot); the users aside give
    # a two-slot plan of a few users, under detour · rate · 2 (about 6): the UAV travels east
    env, aside = _detour_world()
    dec = first_slot(env, 0)
    n_big, n_aside = counts_at(env, [(800.0, 0.0), aside])
    assert 0 < n_aside < DEFAULT_DETOUR * n_big / 9 * 2  # the draw keeps the hand-worked order
    assert dec[0].mode == "travel" and target_xy(env, dec[0]) == (800.0, 0.0)
    v = PlanningView(env)
    assert v.grid_xy[v.moves[v.states()[0], dec[0].action]].tolist() == [100.0, 0.0]


def test_with_detour_zero_it_covers_whatever_is_within_two_slots() -> None:
    env, _ = _detour_world()
    dec = first_slot(env, 0, detour=0.0)
    assert dec[0].mode == "cover"
