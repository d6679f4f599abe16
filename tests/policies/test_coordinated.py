"""The coordinated planner and policy: hand-made worlds with a known assignment, no idling,
determinism, options, and the policy API over the city worlds."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from uavmulti import bundled_scenarios
from uavmulti.analysis.evaluation import run_episode
from uavmulti.envs.coverage import CoverageParallelEnv
from uavmulti.planners.coordinated import MIN_DESTINATIONS, CoordinatedPlanner
from uavmulti.planners.planning import PlanningView
from uavmulti.policies import make_policy
from uavmulti.policies.coordinated import CoordinatedPolicy
from uavmulti.scenario.schema import build_scenario


def world(clusters: list[dict[str, Any]], start: Any, slots: int = 20, **more: Any) -> Any:
    data = {
        "name": "test/coordinated",
        "uavs": {"count": len(start), "start": start, "slots": slots},
        "users": {"count": 40, "clusters": clusters},
        **more,
    }
    return build_scenario(data, source="test")


def targets_xy(env: CoverageParallelEnv, policy: CoordinatedPolicy) -> list[tuple[float, float]]:
    planner = policy._episode(env)
    return [tuple(planner.ground[d.target]) for d in policy.last_decisions]  # type: ignore[index]


def test_two_uavs_two_clusters_each_goes_to_its_own() -> None:
    # both UAVs are nearer the heavier cluster A; each valuing alone, both would go there
    scn = world(
        [
            {"weight": 0.7, "mean": [300, 300], "std": 0},
            {"weight": 0.3, "mean": [700, 700], "std": 0},
        ],
        start=[[0, 0], [100, 0]],
    )
    env = CoverageParallelEnv(scn)
    pol = make_policy("coordinated")
    assert isinstance(pol, CoordinatedPolicy)
    env.reset(seed=0)
    pol.reset(env, 0)
    pol.act(env, {})
    got = sorted(targets_xy(env, pol))
    assert got == [(300.0, 300.0), (700.0, 700.0)]
    res = run_episode(env, pol, 0)
    assert res.distinct_users == 40  # both clusters covered


def test_the_assignment_is_the_cheaper_pairing() -> None:
    # UAV 0 beside B, UAV 1 beside A: the crossed pairing would cost 12 slots more
    scn = world(
        [
            {"weight": 0.5, "mean": [200, 200], "std": 0},
            {"weight": 0.5, "mean": [800, 800], "std": 0},
        ],
        start=[[900, 900], [100, 100]],
    )
    env = CoverageParallelEnv(scn)
    pol = make_policy("coordinated")
    env.reset(seed=1)
    pol.reset(env, 1)
    pol.act(env, {})
    assert targets_xy(env, pol) == [(800.0, 800.0), (200.0, 200.0)]


def test_far_users_are_reached_where_greedy_waits() -> None:
    # nobody within sight of the start: greedy-seq has nothing to go by
    scn = world([{"weight": 1.0, "mean": [900, 900], "std": 0}], start=[[0, 0]], slots=20)
    env = CoverageParallelEnv(scn)
    assert run_episode(env, make_policy("coordinated"), 0).distinct_users == 40


def _no_idle_episode(env: CoverageParallelEnv, seed: int) -> int:
    pol = make_policy("coordinated")
    assert isinstance(pol, CoordinatedPolicy)
    obs, _ = env.reset(seed=seed)
    pol.reset(env, seed)
    checked = 0
    while env.agents:
        world_ = env.world
        assert world_ is not None
        planner = pol._episode(env)
        before = np.array(planner.view.states())
        left = world_.n_users - world_.tally.covered.bit_count()
        actions = pol.act(env, obs)
        obs, _, _, _, infos = env.step(actions)
        after = np.array(planner.view.states())
        for i, (a, d) in enumerate(zip(env.possible_agents, pol.last_decisions, strict=False)):
            if d.mode == "done":
                assert left == 0  # stays only when every user is covered
                continue
            assert d.target is not None
            if d.mode == "cover":  # covers now, or moves in for the plan's second slot
                moved = not np.array_equal(after[i], before[i])
                assert infos[a]["new_users"] > 0 or moved, (world_.t, a)
            else:  # travel: one slot nearer a destination
                assert planner.dist(after[i], d.target) < planner.dist(before[i], d.target)
            checked += 1
    return checked


def test_it_never_idles_while_users_remain() -> None:
    scn = world(
        [
            {"weight": 0.4, "mean": [150, 850], "std": 60},
            {"weight": 0.3, "mean": [850, 150], "std": 40},
            {"weight": 0.3, "mean": [600, 600], "std": 100},
        ],
        start=[[500, 500], [500, 500], [0, 0]],
        slots=30,
    )
    env = CoverageParallelEnv(scn)
    assert sum(_no_idle_episode(env, s) for s in range(3)) > 0


def test_it_never_idles_with_moving_users() -> None:
    scn = world(
        [
            {"weight": 0.5, "mean": [200, 800], "std": 50, "velocity": [3, -2]},
            {"weight": 0.5, "mean": [800, 300], "std": 30},
        ],
        start=[[500, 500], [500, 500]],
        slots=25,
    )
    _no_idle_episode(CoverageParallelEnv(scn), 4)


def test_same_seed_same_episode() -> None:
    env = CoverageParallelEnv("multi/k8_four_uavs")
    a = run_episode(env, make_policy("coordinated"), 7)
    b = run_episode(CoverageParallelEnv("multi/k8_four_uavs"), make_policy("coordinated"), 7)
    assert a.trajectory == b.trajectory and a.distinct_users == b.distinct_users
    assert a.coverage_curve == b.coverage_curve


def test_capacity_and_levels_keep_the_env_rules() -> None:
    for name in ("radio/urban_capacity", "radio/urban_levels"):
        env = CoverageParallelEnv(name, n_uavs=2, slots=15)
        res = run_episode(env, make_policy("coordinated"), 0)
        assert 0 < res.distinct_users <= env.n_users


def test_destinations_are_spaced_two_radii_apart() -> None:
    env = CoverageParallelEnv("multi/k8_four_uavs")
    env.reset(seed=3)
    planner = CoordinatedPlanner(PlanningView(env), radius=env.radius)
    from uavmulti.planners.planning import words_of

    free = ~words_of(planner.view.covered(), planner.view.words)
    dest, mass = planner._destinations(planner._counts(free, 1))
    xy = planner.ground[dest]
    d = np.sqrt(((xy[:, None] - xy[None]) ** 2).sum(-1))
    assert dest.size > 1 and (d[np.triu_indices(len(dest), 1)] >= 2 * env.radius).all()
    assert (np.diff(mass) <= 0).all() and len(dest) <= max(MIN_DESTINATIONS, 3 * env.n_uavs)


@pytest.mark.parametrize(
    "kwargs, msg",
    [
        ({"region": 0}, "coordinated.region: expected an integer from 1 to 10, got 0"),
        ({"region": True}, "coordinated.region"),
        ({"keep": "x"}, "coordinated.keep: expected a number"),
        ({"power": -1}, "coordinated.power"),
        ({"speed": 1}, "coordinated: unknown option 'speed'"),
    ],
)
def test_bad_options_are_one_line(kwargs: dict[str, Any], msg: str) -> None:
    with pytest.raises(ValueError, match="^" + msg.replace("(", r"\(")):
        make_policy("coordinated", **kwargs)


def test_describe_records_the_options() -> None:
    d = make_policy("coordinated", region=2).describe()
    assert d["name"] == "coordinated" and d["region"] == 2 and d["keep"] == 1.0


CITY = [n for n in bundled_scenarios() if n.startswith("city/")]


def test_there_are_city_worlds() -> None:
    assert len(CITY) >= 4


@pytest.mark.slow
@pytest.mark.parametrize("name", CITY)
def test_policy_api_over_the_city_worlds(name: str) -> None:
    env = CoverageParallelEnv(name)
    res = run_episode(env, make_policy("coordinated"), 0)
    greedy = run_episode(env, make_policy("greedy-seq"), 0)
    assert res.distinct_users <= env.n_users and len(res.trajectory) == env.slots + 1
    assert res.distinct_users >= greedy.distinct_users, name
