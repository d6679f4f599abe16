"""Policies: greedy maximises Eq. 1 (checked by stepping copies of the env), greedy-seq's
look-ahead, random is uniform and seeded, and the registry."""

from __future__ import annotations

import copy

import numpy as np
import pytest
from conftest import point_scenario
from hypothesis import given
from hypothesis import strategies as st

from uavmulti.envs.coverage import CoverageParallelEnv
from uavmulti.policies import make_policy, policy_names
from uavmulti.policies.greedy import argmax_random_tie
from uavmulti.scenario import load_scenario

K8 = load_scenario("multi/k8_four_uavs")
GREEDY_SCENARIOS = [
    "paper/large_var_k4",
    "paper/mobile_k4",
    "paper_wide/large_var_k4",
    "multi/k8_four_uavs",
]


def stepped_rewards(env: CoverageParallelEnv, fixed: dict[str, int], agent: str) -> list[float]:
    """``agent``'s reward for each of its 9 actions, by stepping a deep copy of ``env``."""
    out = []
    for a in range(9):
        twin = copy.deepcopy(env)
        _, rew, *_ = twin.step({**fixed, agent: a})
        out.append(rew[agent])
    return out


@given(
    seed=st.integers(0, 2**31 - 1),
    name=st.sampled_from(GREEDY_SCENARIOS),
    warmup=st.integers(0, 15),
)
def test_greedy_action_maximises_eq1(seed, name, warmup):
    env = CoverageParallelEnv(name, n_uavs=1, start="random")
    env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    for a in rng.integers(0, 9, size=warmup).tolist():  # some slots played first
        env.step({"uav_0": a})
    truth = stepped_rewards(env, {}, "uav_0")
    assert env.action_rewards(0) == truth  # the look-ahead is the env's reward, exactly
    pol = make_policy("greedy")
    pol.reset(env, seed)
    choice = pol.act(env, {})["uav_0"]
    assert truth[choice] == max(truth)


@given(
    seed=st.integers(0, 2**31 - 1),
    k=st.integers(2, 4),
    mode=st.sampled_from(["individual", "team"]),
)
def test_lookahead_with_committed_uavs_matches_stepping(seed, k, mode):
    """action_rewards(i, committed) = UAV i's reward with the committed UAVs beside it, and
    action_rewards(i) = its reward alone. A team of the first i+1 UAVs (same starts, same seed:
    the same users) is stepped to check."""
    env = CoverageParallelEnv(K8, n_uavs=k, start="random", reward_mode=mode, overlap_penalty=-0.3)
    env.reset(seed=seed)
    starts = [[x * env.lattice.half, y * env.lattice.half] for x, y in env.world.pos]
    rng = np.random.default_rng(seed)
    committed = {j: int(a) for j, a in enumerate(rng.integers(0, 9, size=k))}
    for i in range(k):
        sub = CoverageParallelEnv(
            K8, n_uavs=i + 1, start=starts[: i + 1], reward_mode=mode, overlap_penalty=-0.3
        )
        sub.reset(seed=seed)
        assert np.array_equal(sub.world.xy0, env.world.xy0)
        prefix = {j: committed[j] for j in range(i)}
        fixed = {f"uav_{j}": a for j, a in prefix.items()}
        assert env.action_rewards(i, prefix) == stepped_rewards(sub, fixed, f"uav_{i}")
        alone = CoverageParallelEnv(K8, n_uavs=1, start=[starts[i]], reward_mode=mode)
        alone.reset(seed=seed)
        assert env.action_rewards(i) == stepped_rewards(alone, {}, "uav_0")


@pytest.mark.parametrize("k", [2, 3, 4])
@pytest.mark.parametrize("name", GREEDY_SCENARIOS)
def test_greedy_seq_not_worse_than_greedy_on_the_first_slot(k, name):
    """Observed, not a theorem (for K ≥ 3 counterexamples exist on crowded worlds): checked on a
    fixed set of seeds (all of 0..59 hold), not on random draws that could flake."""
    env = CoverageParallelEnv(name, n_uavs=k, start="random")
    for seed in range(60):
        env.reset(seed=seed)
        totals = {}
        for p in ("greedy", "greedy-seq"):
            twin = copy.deepcopy(env)
            pol = make_policy(p)
            pol.reset(twin, seed)
            _, rew, *_ = twin.step(pol.act(twin, {}))
            totals[p] = sum(rew.values())
        assert totals["greedy-seq"] >= totals["greedy"] - 1e-9, seed


def run_actions(policy: str, seed: int, name: str = "paper/large_var_k4", k: int = 1) -> list[dict]:
    env = CoverageParallelEnv(name, n_uavs=k)
    obs, _ = env.reset(seed=seed)
    pol = make_policy(policy)
    pol.reset(env, seed)
    out = []
    while env.agents:
        a = pol.act(env, obs)
        out.append(a)
        obs, *_ = env.step(a)
    return out


@pytest.mark.parametrize("policy", ["random", "greedy", "greedy-seq"])
def test_same_seed_same_actions(policy):
    a = run_actions(policy, 3, "multi/k4_two_uavs")
    assert a == run_actions(policy, 3, "multi/k4_two_uavs")
    assert all(isinstance(v, int) for step in a for v in step.values())
    if policy == "random":
        assert a != run_actions(policy, 4, "multi/k4_two_uavs")


def test_random_is_uniform():
    env = CoverageParallelEnv("paper/large_var_k4", n_uavs=16)
    env.reset(seed=0)
    pol = make_policy("random")
    pol.reset(env, 0)
    counts = np.zeros(9)
    for _ in range(400):  # 6400 draws, 711 expected per action
        for a in pol.act(env, {}).values():
            counts[a] += 1
    expected = counts.sum() / 9
    chi2 = ((counts - expected) ** 2 / expected).sum()
    assert chi2 < 26.1  # the 0.999 quantile of χ² with 8 degrees of freedom


def test_policy_stream_differs_from_env_stream():
    env = CoverageParallelEnv("paper/large_var_k4")
    env.reset(seed=0)
    pol = make_policy("random")
    pol.reset(env, 0)
    a = [pol.act(env, {})["uav_0"] for _ in range(20)]
    b = np.random.default_rng(0).integers(0, 9, size=20).tolist()
    assert a != b


def test_argmax_random_tie():
    rng = np.random.default_rng(0)
    assert argmax_random_tie([0.0, 3.0, 1.0], rng) == 1
    picks = {argmax_random_tie([1.0, 5.0, 5.0, 0.0, 5.0], rng) for _ in range(200)}
    assert picks == {1, 2, 4}
    assert argmax_random_tie(np.array([0.5, 0.2]), rng) == 0


def test_registry():
    names = policy_names()
    for n in ("random", "greedy", "greedy-seq", "dqn", "oracle"):
        assert n in names
    with pytest.raises(ValueError, match="unknown policy"):
        make_policy("telepathy")
    assert make_policy("greedy").describe() == {"name": "greedy"}
    assert make_policy("greedy").privileged and not make_policy("random").privileged


def test_greedy_breaks_ties_uniformly():
    # users far away: at the centre all 9 actions score 0.2 (a new point, nobody covered)
    scn = point_scenario([(1.0, (0.0, 0.0))])
    env = CoverageParallelEnv(scn)
    counts = np.zeros(9)
    pol = make_policy("greedy")
    for seed in range(900):
        env.reset(seed=seed)
        pol.reset(env, seed)
        assert env.action_rewards(0) == [0.2] * 9
        counts[pol.act(env, {})["uav_0"]] += 1
    chi2 = ((counts - 100) ** 2 / 100).sum()
    assert chi2 < 26.1  # the 0.999 quantile of χ² with 8 degrees of freedom


def test_greedy_seq_equals_greedy_for_one_uav():
    assert run_actions("greedy", 9, "paper/mobile_k4") == run_actions(
        "greedy-seq", 9, "paper/mobile_k4"
    )


@pytest.mark.parametrize("name", ["greedy", "greedy-seq", "lookahead"])
@pytest.mark.parametrize("scenario", ["paper/large_var_k4", "radio/urban_levels"])
def test_the_planners_never_take_a_masked_action(name: str, scenario: str) -> None:
    """From random starts (edges, corners, the top and bottom levels): greedy scores a refused
    action with the penalty P < 0, and lookahead's refused action ties with stay, whose lower
    index wins; so neither takes an action its mask has off."""
    env = CoverageParallelEnv(scenario, n_uavs=3, start="random", slots=12, action_mask=True)
    policy = make_policy(name)
    met = 0
    for seed in range(3):
        obs, _ = env.reset(seed=seed)
        policy.reset(env, seed)
        while env.agents:
            acts = policy.act(env, obs)
            for a, act in acts.items():
                mask = obs[a]["action_mask"]
                assert mask[act] == 1, (seed, a, act)
                met += int(mask.min() == 0)
            obs, *_ = env.step(acts)
    assert met > 0
