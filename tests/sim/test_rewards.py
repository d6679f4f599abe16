"""The reward of Eq. 1: hand-worked cases on point clusters, and properties of the pure functions."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import act
from hypothesis import given
from hypothesis import strategies as st

from uavmulti.sim.rewards import (
    RewardCoefficients,
    Tally,
    bits_of,
    bools_of,
    candidate_totals,
    credit_new_users,
    jain_index,
    overlap_flags,
    slot_rewards,
)

A = (500.0, 600.0)  # one move N of the centre
B = (700.0, 600.0)  # two moves E of A


def jain_direct(counts) -> float:
    c = np.asarray(counts, dtype=np.float64)
    return float(c.sum() ** 2 / (len(c) * (c * c).sum())) if c.any() else 0.0


# ----------------------------------------------------------------------------- hand-worked
def test_stay_in_slot_one_earns_the_new_point_bonus(point_env):
    env = point_env()
    _, rew, _, _, info = env.step(act(env, 0))
    assert info["uav_0"] == {
        "new_users": 0.0,
        "new_point": 0.2,
        "fairness": 0.0,
        "penalty": 0.0,
        "overlap": 0.0,
    }
    assert rew["uav_0"] == pytest.approx(0.2)
    # staying again: the point was hovered in slot 1
    _, rew, _, _, info = env.step(act(env, 0))
    assert info["uav_0"]["new_point"] == 0.0 and rew["uav_0"] == 0.0


def test_moving_onto_all_users(point_env):
    env = point_env()  # 10 users at A
    _, rew, _, _, info = env.step(act(env, 1))  # N: (500, 500) -> (500, 600)
    i = info["uav_0"]
    assert (i["new_users"], i["new_point"], i["penalty"]) == (10.0, 0.2, 0.0)
    assert i["fairness"] == pytest.approx(1.0)  # everyone covered once: (10)²/(10·10)
    assert rew["uav_0"] == pytest.approx(11.2)
    _, rew, _, _, info = env.step(act(env, 0))
    assert info["uav_0"]["new_users"] == 0.0 and info["uav_0"]["new_point"] == 0.0
    assert rew["uav_0"] == pytest.approx(1.0)


def test_jain_by_hand_with_two_point_clusters(point_env):
    env = point_env([(0.5, A), (0.5, B)], users={"count": 20})
    n1 = int((env.world.cluster == 0).sum())
    n2 = 20 - n1
    assert 0 < n1 < 20
    _, _, _, _, info = env.step(act(env, 1))  # onto A
    i = info["uav_0"]
    assert i["new_users"] == n1 and i["new_point"] == 0.2
    assert i["fairness"] == pytest.approx(n1**2 / (20 * n1))  # c = 1 for n1 users
    _, _, _, _, info = env.step(act(env, 0))  # stay: c = 2 for n1 users
    i = info["uav_0"]
    assert (i["new_users"], i["new_point"]) == (0.0, 0.0)
    assert i["fairness"] == pytest.approx((2 * n1) ** 2 / (20 * 4 * n1))
    env.step(act(env, 3))  # E: (600, 600) covers nobody, F unchanged
    assert env.world.last_cov == [0]
    _, rew, _, _, info = env.step(act(env, 3))  # E onto B: c = 2 (n1 users), 1 (n2 users)
    i = info["uav_0"]
    assert i["new_users"] == n2 and i["new_point"] == 0.2
    f = (2 * n1 + n2) ** 2 / (20 * (4 * n1 + n2))
    assert i["fairness"] == pytest.approx(f)
    assert i["fairness"] == pytest.approx(jain_direct(env.world.tally.counts()))
    assert rew["uav_0"] == pytest.approx(n2 + 0.2 + f)


@pytest.mark.parametrize("action", [5, 7, 6, 4, 8])
def test_out_of_area_penalty_at_a_corner(point_env, action):
    env = point_env(uavs={"start": [[0, 0]]})
    obs, rew, _, _, info = env.step(act(env, action))
    # S, SW, W leave the area at (0, 0); so do SE (x+, y−) and NW (x−, y+): the UAV stays
    assert env.world.pos == [(0, 0)]
    assert info["uav_0"]["penalty"] == -1.0
    # the UAV stayed on its start point, which does not count as visited: V = 1 in slot 1
    assert info["uav_0"]["new_point"] == 0.2
    assert rew["uav_0"] == pytest.approx(-0.8)
    assert obs["uav_0"][-1, 3] == 0.0  # visited-before flag of slot 1
    obs, rew, _, _, info = env.step(act(env, action))
    assert env.world.pos == [(0, 0)]
    assert info["uav_0"]["new_point"] == 0.0 and info["uav_0"]["penalty"] == -1.0
    assert rew["uav_0"] == pytest.approx(-1.0)
    assert obs["uav_0"][-1, 3] == 1.0  # hovered in slot 1: visited before


def test_inside_moves_at_a_corner_have_no_penalty(point_env):
    for action in (0, 1, 2, 3):
        env = point_env(uavs={"start": [[0, 0]]})
        _, _, _, _, info = env.step(act(env, action))
        assert info["uav_0"]["penalty"] == 0.0


def test_visited_flag_and_revisits(point_env):
    env = point_env()
    env.step(act(env, 1))  # A, new
    env.step(act(env, 5))  # back to the start point: never hovered in a slot -> new
    _, _, _, _, info = env.step(act(env, 1))  # A again: visited
    assert info["uav_0"]["new_point"] == 0.0
    assert env.world.visited == {env.lattice.node(10, 12), env.lattice.node(10, 10)}


@pytest.mark.parametrize("mode, each", [("individual", 5.0), ("team", 10.0)])
def test_credit_split_two_uavs_on_one_point(point_env, mode, each):
    env = point_env(uavs={"count": 2}, reward={"mode": mode, "overlap_penalty": -0.5})
    _, rew, _, _, info = env.step(act(env, 1, 1))  # both onto A (10 users)
    for a in env.possible_agents:
        assert info[a]["new_users"] == each
        assert info[a]["new_point"] == 0.2  # both arrive at a new point in the same slot
        assert info[a]["overlap"] == -0.5  # applied to both
        assert info[a]["fairness"] == pytest.approx(1.0)  # two UAVs still count 1
        assert rew[a] == pytest.approx(each + 0.2 + 1.0 - 0.5)
    assert env.world.tally.counts().tolist() == [1] * 10


def test_credit_split_partial_overlap(point_env):
    # 2 UAVs: uav_0 onto A, uav_1 stays (covers nothing): all of A's users go to uav_0
    env = point_env(uavs={"count": 2})
    _, _, _, _, info = env.step(act(env, 1, 0))
    assert info["uav_0"]["new_users"] == 10.0 and info["uav_1"]["new_users"] == 0.0
    assert info["uav_0"]["overlap"] == 0.0 and info["uav_1"]["overlap"] == 0.0
    # next slot: uav_1 joins on A, nobody is new any more
    _, _, _, _, info = env.step(act(env, 0, 1))
    assert info["uav_0"]["new_users"] == 0.0 and info["uav_1"]["new_users"] == 0.0
    assert info["uav_1"]["new_point"] == 0.0  # A was hovered by uav_0 earlier


def test_fairness_off(point_env):
    env = point_env(reward={"fairness": False})
    _, rew, _, _, info = env.step(act(env, 1))
    assert info["uav_0"]["fairness"] == 0.0 and rew["uav_0"] == pytest.approx(10.2)


# ----------------------------------------------------------------------------- pure functions
def test_credit_new_users_by_hand():
    cov = [0b0111, 0b0110, 0b1100]
    newly = 0b1111
    # user 0: uav0 only; user 1: uav0+uav1; user 2: all three; user 3: uav2 only
    assert credit_new_users(cov, newly, "individual") == pytest.approx(
        [1 + 1 / 2 + 1 / 3, 1 / 2 + 1 / 3, 1 / 3 + 1]
    )
    assert credit_new_users(cov, newly, "team") == [4.0, 4.0, 4.0]
    assert credit_new_users(cov, 0b0100, "individual") == pytest.approx([1 / 3] * 3)


@given(
    cov=st.lists(st.integers(0, 2**40 - 1), min_size=1, max_size=6),
    covered=st.integers(0, 2**40 - 1),
)
def test_individual_credit_sums_to_team_total(cov, covered):
    now = 0
    for c in cov:
        now |= c
    newly = now & ~covered
    credit = credit_new_users(cov, newly, "individual")
    assert sum(credit) == pytest.approx(newly.bit_count())
    # brute force per user
    for i, c in enumerate(cov):
        expect = sum(1 / sum((d >> u) & 1 for d in cov) for u in range(40) if (c & newly) >> u & 1)
        assert credit[i] == pytest.approx(expect)


def test_overlap_flags():
    assert overlap_flags([3]) == [False]
    assert overlap_flags([3, 4, 3, 5]) == [True, False, True, False]


def test_jain_index_edge_cases():
    assert jain_index(0, 0, 10) == 0.0
    assert jain_index(10, 10, 10) == 1.0
    assert Tally(5).jain == 0.0


@given(slots=st.lists(st.integers(0, 2**30 - 1), max_size=40))
def test_tally_matches_direct_counts(slots):
    n = 30
    tally = Tally(n)
    counts = np.zeros(n, dtype=np.int64)
    for users in slots:
        f_next = tally.jain_after(users)
        tally = tally.add(users)
        counts += bools_of(users, n)
        assert f_next == pytest.approx(tally.jain)
        assert tally.counts().tolist() == counts.tolist()
        assert tally.s == counts.sum() and tally.s2 == (counts * counts).sum()
        assert tally.jain == pytest.approx(jain_direct(counts))
        assert 0.0 <= tally.jain <= 1.0 + 1e-12
        assert tally.covered == bits_of(counts > 0)[0]


@given(
    k=st.integers(1, 4),
    seed=st.integers(0, 2**31 - 1),
    mode=st.sampled_from(["individual", "team"]),
    overlap=st.sampled_from([0.0, -0.3]),
    fairness=st.booleans(),
)
def test_candidate_totals_equals_slot_rewards(k, seed, mode, overlap, fairness):
    rng = np.random.default_rng(seed)
    coef = RewardCoefficients(0.2, -1.0, fairness, mode, overlap)
    n = 20
    tally = Tally(n)
    for _ in range(int(rng.integers(0, 5))):
        tally = tally.add(bits_of(rng.random(n) < 0.3)[0])
    fixed = k - 1
    cov = bits_of(rng.random((fixed, n)) < 0.3) if fixed else []
    npt = rng.random(fixed) < 0.5
    out = rng.random(fixed) < 0.2
    nodes = rng.integers(0, 4, size=fixed).tolist()
    c_cov = bits_of(rng.random((9, n)) < 0.3)
    c_npt = (rng.random(9) < 0.5).tolist()
    c_out = (rng.random(9) < 0.2).tolist()
    c_nodes = rng.integers(0, 4, size=9).tolist()
    got = candidate_totals(
        cov, npt.tolist(), out.tolist(), nodes, c_cov, c_npt, c_out, c_nodes, tally, coef
    )
    for i in range(9):
        ov = overlap_flags([*nodes, c_nodes[i]]) if overlap else None
        r = slot_rewards([*cov, c_cov[i]], [*npt, c_npt[i]], [*out, c_out[i]], ov, tally, coef)
        assert got[i] == r.total[-1]  # the same floating-point result, not just close


@given(seed=st.integers(0, 2**31 - 1), k=st.integers(1, 4))
def test_slot_rewards_terms_sum_and_tally(seed, k):
    rng = np.random.default_rng(seed)
    coef = RewardCoefficients(0.2, -1.0, True, "individual", -0.25)
    n = 16
    tally = Tally(n).add(bits_of(rng.random(n) < 0.4)[0])
    cov = bits_of(rng.random((k, n)) < 0.3)
    nodes = rng.integers(0, 3, size=k).tolist()
    r = slot_rewards(
        cov,
        (rng.random(k) < 0.5).tolist(),
        (rng.random(k) < 0.3).tolist(),
        overlap_flags(nodes),
        tally,
        coef,
    )
    for i in range(k):
        parts = r.new_users[i] + r.new_point[i] + r.fairness[i] + r.penalty[i] + r.overlap[i]
        assert math.isclose(r.total[i], parts)
    now = 0
    for c in cov:
        now |= c
    assert r.covered_now == now and r.newly == now & ~tally.covered
    assert r.tally == tally.add(now)
    assert r.jain == pytest.approx(tally.add(now).jain)


def test_the_coefficients_are_the_schemas_reward_section():
    """One home for the reward's defaults: the schema's; the coefficients name the same fields."""
    import dataclasses

    from uavmulti.scenario import RewardConfig

    names = [f.name for f in dataclasses.fields(RewardCoefficients)]
    assert names == list(RewardConfig.model_fields)
    assert all(f.default is dataclasses.MISSING for f in dataclasses.fields(RewardCoefficients))
    coef = RewardCoefficients.from_config(RewardConfig())
    assert coef == RewardCoefficients(0.2, -1.0, True, "individual", 0.0)
    custom = RewardConfig(new_point_bonus=0.5, fairness=False, mode="team", overlap_penalty=-0.1)
    assert dataclasses.asdict(RewardCoefficients.from_config(custom)) == custom.model_dump()
