"""The non-learned policies on radio worlds (altitude levels with climb and descend, capacity,
users on tracks, random line of sight): greedy and greedy-seq pick a best action of the env's own
rewards over all 11 actions (checked by stepping copies), lookahead's claimed values are what the
env's replay delivers, random draws all 11 actions, and the oracle policy delivers its plan."""

from __future__ import annotations

import copy

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from uavmulti.envs.coverage import CoverageParallelEnv
from uavmulti.planners.planning import PlanningView, int_of_words, level_moves
from uavmulti.policies import make_policy
from uavmulti.scenario import Scenario
from uavmulti.scenario.schema import build_scenario

WAYPOINT = {"model": "random_waypoint", "speed": [20.0, 60.0], "pause": [0, 2]}
CAPACITIES = [None, 1, 3]
MOBILITY = [None, WAYPOINT]
LOS = ["mean", "random"]


def radio(
    k: int = 1,
    capacity: int | None = None,
    mobility: dict | None = None,
    los: str = "mean",
    start: str | list = "random",
    slots: int = 20,
    users: int = 30,
) -> Scenario:
    """600 m, 6 × 6 cells (l = 100 m), dense urban at 85 dB: ground radii of about 43, 64 and
    79 m at 30, 60 and 120 m; the UAVs start at 60 m (so they can climb and descend)."""
    uavs: dict = {"count": k, "slots": slots, "start": start, "altitudes": [30, 60, 120]}
    uavs["altitude"] = 60
    if capacity is not None:
        uavs["capacity"] = capacity
    ucfg: dict = {
        "count": users,
        "clusters": [
            {"weight": 0.5, "mean": [220, 250], "std": 70},
            {"weight": 0.5, "mean": [400, 380], "std": 60},
        ],
    }
    if mobility is not None:
        ucfg["mobility"] = mobility
    data = {
        "name": "test/radio_policies",
        "area": {"side": 600, "cells_per_side": 6},
        "coverage": {
            "model": "a2g",
            "environment": "dense_urban",
            "max_path_loss_db": 85,
            "los": los,
        },
        "uavs": uavs,
        "users": ucfg,
    }
    return build_scenario(data, "test/radio_policies")


def warm_up(env: CoverageParallelEnv, seed: int, slots: int) -> None:
    rng = np.random.default_rng(seed)
    for _ in range(min(slots, env.slots - 1)):
        env.step({a: int(rng.integers(env.rules.n_actions)) for a in env.agents})


def stepped_rewards(env: CoverageParallelEnv, fixed: dict[str, int], agent: str) -> list[float]:
    """``agent``'s reward for each of the env's actions, by stepping a deep copy of ``env``."""
    out = []
    for a in range(env.rules.n_actions):
        twin = copy.deepcopy(env)
        _, rew, *_ = twin.step({**fixed, agent: a})
        out.append(rew[agent])
    return out


def new_users(env: CoverageParallelEnv) -> list[int]:
    """Users first covered (served) in the coming slot for each action of the one UAV."""
    out = []
    for a in range(env.rules.n_actions):
        twin = copy.deepcopy(env)
        twin.step({"uav_0": a})
        out.append(twin.world.newly[-1].bit_count())
    return out


radio_worlds = st.tuples(
    st.integers(0, 2**31 - 1),
    st.sampled_from(CAPACITIES),
    st.sampled_from(MOBILITY),
    st.sampled_from(LOS),
)


# ----------------------------------------------------------------------------- greedy
@given(world=radio_worlds, warmup=st.integers(0, 12))
def test_greedy_picks_a_best_of_the_11_stepped_rewards(world, warmup) -> None:
    seed, cap, mob, los = world
    env = CoverageParallelEnv(radio(1, cap, mob, los))
    env.reset(seed=seed)
    warm_up(env, seed, warmup)
    truth = stepped_rewards(env, {}, "uav_0")
    assert len(truth) == 11
    assert env.action_rewards(0) == truth
    for name in ("greedy", "greedy-seq"):
        pol = make_policy(name)
        pol.reset(env, seed)
        assert truth[pol.act(env, {})["uav_0"]] == max(truth)


@given(world=radio_worlds, k=st.integers(2, 3))
def test_greedy_seq_and_greedy_with_a_team(world, k) -> None:
    """greedy-seq's UAV i maximises its stepped reward in a team of UAVs 0..i (the earlier ones on
    their chosen actions); greedy's UAV i maximises its reward alone. Same starts, same seed: the
    same users, tracks and line-of-sight draws (explicit starts draw nothing)."""
    seed, cap, mob, los = world
    rng = np.random.default_rng(seed)
    starts = [[100.0 * int(rng.integers(1, 6)), 100.0 * int(rng.integers(1, 6))] for _ in range(k)]
    env = CoverageParallelEnv(radio(k, cap, mob, los, start=starts))
    env.reset(seed=seed)
    pol = make_policy("greedy-seq")
    pol.reset(env, seed)
    chosen = pol.act(env, {})
    for i in range(k):
        sub = CoverageParallelEnv(radio(i + 1, cap, mob, los, start=starts[: i + 1]))
        sub.reset(seed=seed)
        assert np.array_equal(sub.world.users_at(5), env.world.users_at(5))
        fixed = {f"uav_{j}": chosen[f"uav_{j}"] for j in range(i)}
        truth = stepped_rewards(sub, fixed, f"uav_{i}")
        assert truth[chosen[f"uav_{i}"]] == max(truth)
    g = make_policy("greedy")
    g.reset(env, seed)
    alone_choice = g.act(env, {})
    for i in range(k):
        alone = CoverageParallelEnv(radio(1, cap, mob, los, start=[starts[i]]))
        alone.reset(seed=seed)
        truth = stepped_rewards(alone, {}, "uav_0")
        assert truth[alone_choice[f"uav_{i}"]] == max(truth)


# ----------------------------------------------------------------------------- lookahead
@given(world=radio_worlds, horizon=st.integers(1, 3), warmup=st.integers(0, 18))
def test_lookahead_claims_what_the_env_gives(world, horizon, warmup) -> None:
    seed, cap, mob, los = world
    env = CoverageParallelEnv(radio(1, cap, mob, los))
    env.reset(seed=seed)
    warm_up(env, seed, warmup)
    counts = new_users(env) if horizon == 1 else None
    pol = make_policy("lookahead", horizon=horizon)
    pol.reset(env, seed)
    plan = pol.plan(env)[0]
    assert len(plan.actions) == min(horizon, env.slots - env.world.t)
    if counts is not None:
        assert plan.value == max(counts) and counts[plan.actions[0]] == max(counts)
    before = env.world.tally.covered
    for a in plan.actions:
        env.step({"uav_0": a})
    newly = env.world.newly[-len(plan.actions) :]
    assert tuple(b.bit_count() for b in newly) == plan.new_per_slot
    assert env.world.tally.covered & ~before == plan.covers


@given(world=radio_worlds, k=st.integers(2, 3), horizon=st.integers(1, 2), warmup=st.integers(0, 8))
def test_lookahead_team_values_are_the_env_replay(world, k, horizon, warmup) -> None:
    """With a capacity, each UAV's claimed users in each slot are those it serves for the first
    time when the env plays the team's sequences (the search's own estimate is replaced by that
    replay). Without one, the plans are disjoint and their union is what the team covers."""
    seed, cap, mob, los = world
    env = CoverageParallelEnv(radio(k, cap, mob, los, users=40))
    env.reset(seed=seed)
    warm_up(env, seed, warmup)
    pol = make_policy("lookahead", horizon=horizon)
    pol.reset(env, seed)
    team = pol.plan(env)
    start = env.world.tally.covered
    union = 0
    for p in team:
        assert p.covers & union == 0
        union |= p.covers
    for j in range(len(team[0].actions)):
        before = env.world.tally.covered
        env.step({a: p.actions[j] for a, p in zip(env.agents, team, strict=True)})
        if cap is None:
            continue
        for i, p in enumerate(team):  # per UAV, as the env serves
            assert p.new_per_slot[j] == (env.world.last_cov[i] & ~before).bit_count()
        assert sum(p.new_per_slot[j] for p in team) == env.world.newly[-1].bit_count()
    assert env.world.tally.covered & ~start == union


def test_planning_view_states_moves_and_coverage() -> None:
    env = CoverageParallelEnv(radio(2, 2, WAYPOINT, "random"))
    env.reset(seed=7)
    warm_up(env, 7, 3)
    view = PlanningView(env)
    g = env.lattice.n_nodes
    assert view.n_actions == 11 and view.n_levels == 3 and view.capacity == 2
    assert not view.stationary
    assert view.states() == [
        lv * g + q for q, lv in zip(env.world.nodes, env.world.level, strict=True)
    ]
    moves = level_moves(env.lattice.n, 3, ())  # the cached table the view holds (no zones)
    assert moves.shape == (3 * g, 11) and view.moves is moves
    for s in (0, g + 40, 2 * g + 100, 3 * g - 1):
        for a in range(11):
            q, lv, _ = env.rules.move(s % g, s // g, a)
            assert moves[s, a] == lv * g + q
    for t in (1, 4):
        rows = view.cov(t)
        for s in (3, g + 44, 2 * g + 60):
            want = env.world.coverages[s // g].nodes([s % g], t)[0]
            assert int_of_words(rows[s]) == want


# ----------------------------------------------------------------------------- random, oracle
def test_random_draws_all_eleven_actions_uniformly() -> None:
    env = CoverageParallelEnv(radio(3))
    env.reset(seed=0)
    pol = make_policy("random")
    pol.reset(env, 1)
    draws = [a for _ in range(600) for a in pol.act(env, {}).values()]
    counts = np.bincount(draws, minlength=11)
    assert len(counts) == 11 and counts.min() > 100  # 1,800 draws: about 164 each


@pytest.mark.parametrize("cap, mob, los", [(None, None, "mean"), (2, WAYPOINT, "random")])
def test_oracle_policy_delivers_its_plan(cap, mob, los) -> None:
    env = CoverageParallelEnv(radio(2, cap, mob, los, slots=8))
    for seed in range(2):
        env.reset(seed=seed)
        pol = make_policy("oracle")
        pol.reset(env, seed)
        while env.agents:
            env.step(pol.act(env, {}))
        sol = pol.solution
        assert sol is not None and env.world.distinct_users == sol.distinct_users
        assert sol.distinct_users <= sol.upper_bound
        info = pol.episode_info()
        assert info["optimal"] == (sol.distinct_users == sol.upper_bound)
        assert all(0 <= a < 11 for step in sol.actions for a in step)


def test_a_ring_that_only_the_higher_altitude_reaches_makes_them_climb() -> None:
    """16 users on a ring of 75 m around the start (60 m: radius 64 m; 120 m: 79 m). A move
    reaches three of the ring's eight points at most; climbing covers all of them."""
    angles = np.arange(8) * np.pi / 4
    ring = [
        {"weight": 0.125, "mean": [300 + 75 * np.cos(a), 300 + 75 * np.sin(a)], "variance": 0}
        for a in angles
    ]
    data = {
        "name": "test/ring",
        "area": {"side": 600, "cells_per_side": 6},
        "coverage": {"model": "a2g", "environment": "dense_urban", "max_path_loss_db": 85},
        "uavs": {"count": 1, "slots": 1, "start": "center", "altitudes": [30, 60, 120]},
        "users": {"count": 16, "clusters": ring},
    }
    data["uavs"]["altitude"] = 60
    env = CoverageParallelEnv(build_scenario(data, "test/ring"))
    env.reset(seed=0)
    counts = new_users(env)
    assert counts[9] == 16 and max(counts[:9]) < 16 and counts[10] == 0
    pol = make_policy("lookahead", horizon=1)
    pol.reset(env, 0)
    assert pol.act(env, {}) == {"uav_0": 9}
    oracle = make_policy("oracle")
    oracle.reset(env, 0)
    assert oracle.solution.actions == [[9]] and oracle.solution.optimal
