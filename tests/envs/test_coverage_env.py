"""The PettingZoo env: API conformance, seeding, termination, observations, bad actions, and
properties over random trajectories checked against a numpy recomputation."""

from __future__ import annotations

import copy
import warnings

import gymnasium
import numpy as np
import pytest
from conftest import act, point_scenario
from hypothesis import given
from hypothesis import strategies as st
from pettingzoo.test import api_test, parallel_api_test, parallel_seed_test

import uavmulti
from uavmulti import bundled_scenarios
from uavmulti.envs.coverage import CoverageParallelEnv
from uavmulti.sim.coverage import coverage

#: the city worlds (kilometres, thousands of users, up to 120 slots) take seconds each
SCENARIOS = [
    pytest.param(n, marks=pytest.mark.slow) if n.startswith("city/") else n
    for n in bundled_scenarios()
]


# ----------------------------------------------------------------------------- API conformance
@pytest.mark.parametrize("masks", [False, True])
@pytest.mark.parametrize("n_uavs", [1, 3])
@pytest.mark.parametrize("name", SCENARIOS)
def test_parallel_api_and_seed(name, n_uavs, masks):
    """Also with action masks (dict observations, ``info`` masks: the tests sample legal
    actions from them)."""
    slots = load_slots(name)
    env = uavmulti.parallel_env(name, n_uavs=n_uavs, action_mask=masks)
    parallel_api_test(env, num_cycles=slots + 2)  # two full episodes (the test resets twice)
    parallel_seed_test(
        lambda: uavmulti.parallel_env(name, n_uavs=n_uavs, action_mask=masks), num_cycles=slots
    )


def load_slots(name: str) -> int:
    return uavmulti.load_scenario(name).uavs.slots


def test_aec_api():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        api_test(uavmulti.env("multi/k4_two_uavs", slots=20), num_cycles=45)


def test_gymnasium_env_checker():
    from gymnasium.utils.env_checker import check_env

    env = gymnasium.make("uavmulti/Coverage-v0", scenario="paper/mobile_k4", slots=12)
    check_env(env.unwrapped, skip_render_check=True)
    try:  # the render check as well, where the rendering module is there
        import uavmulti.envs.rendering  # noqa: F401
    except ImportError:
        pass
    else:
        with_render = gymnasium.make(
            "uavmulti/Coverage-v0", scenario="paper/large_var_k4", slots=5, render_mode="rgb_array"
        )
        check_env(with_render.unwrapped)
    obs, info = env.reset(seed=0)
    assert obs.shape == (10, 5) and obs.dtype == np.float32
    total, done, n = 0.0, False, 0
    while not done:
        obs, r, term, trunc, info = env.step(env.action_space.sample())
        total += r
        n += 1
        done = term or trunc
        assert set(info) == {"new_users", "new_point", "fairness", "penalty", "overlap"}
    assert n == 12 and term and not trunc


def test_spaces_are_shared_and_documented():
    env = uavmulti.parallel_env("paper/large_var_k4", n_uavs=3)
    assert env.possible_agents == ["uav_0", "uav_1", "uav_2"]
    assert env.observation_space("uav_0") is env.observation_space("uav_2")
    assert env.action_space("uav_1").n == 9
    assert env.observation_space("uav_0").shape == (10, 5)
    assert env.render_mode is None and env.unwrapped.render_mode is None


# ----------------------------------------------------------------------------- termination
def test_terminates_exactly_after_t_slots(point_env):
    env = point_env(uavs={"count": 2, "slots": 3})
    for t in range(1, 4):
        assert env.agents == ["uav_0", "uav_1"]
        _, _, term, trunc, _ = env.step(act(env, 0, 1))
        assert set(term) == set(trunc) == {"uav_0", "uav_1"}
        assert all(v == (t == 3) for v in term.values())
        assert not any(trunc.values())
    assert env.agents == []
    assert env.world.t == 3 and len(env.world.curve) == 3
    with pytest.raises(RuntimeError, match="reset"):
        env.step(act(env, 0, 0))
    env.reset(seed=1)
    assert env.agents == ["uav_0", "uav_1"] and env.world.t == 0


def test_step_before_reset():
    env = CoverageParallelEnv(point_scenario())
    with pytest.raises(RuntimeError, match="reset"):
        env.step({"uav_0": 0})


# ----------------------------------------------------------------------------- observations
def test_paper_observation_rows_by_hand(point_env):
    env = point_env(uavs={"slots": 5}, observation={"history": 3})
    obs, infos = env.reset(seed=0)
    start = [0.5, 0.5, 0.0, 0.0, 1.0]
    assert obs["uav_0"].dtype == np.float32
    assert np.allclose(obs["uav_0"], [start] * 3)  # padding repeats the start row
    assert infos == {"uav_0": {}}
    obs, *_ = env.step(act(env, 1))  # onto A = (500, 600): 10 of 10 users
    assert np.allclose(obs["uav_0"], [start, start, [0.5, 0.6, 1.0, 0.0, 4 / 5]])
    obs, *_ = env.step(act(env, 0))  # stay: visited before
    assert np.allclose(
        obs["uav_0"], [start, [0.5, 0.6, 1.0, 0.0, 0.8], [0.5, 0.6, 1.0, 1.0, 3 / 5]]
    )
    obs, *_ = env.step(act(env, 3))  # E to (600, 600): nobody
    assert np.allclose(obs["uav_0"][-1], [0.6, 0.6, 0.0, 0.0, 2 / 5])
    assert np.allclose(obs["uav_0"][0], [0.5, 0.6, 1.0, 0.0, 0.8])  # the window slid
    assert env.observation_space("uav_0").contains(obs["uav_0"])


def test_observation_covered_fraction_per_uav(point_env):
    env = point_env([(0.5, (500, 600)), (0.5, (500, 400))], users={"count": 20}, uavs={"count": 2})
    n0 = int((env.world.cluster == 0).sum())
    obs, *_ = env.step(act(env, 1, 5))  # uav_0 north onto cluster 0, uav_1 south onto cluster 1
    assert obs["uav_0"][-1, 2] == pytest.approx(n0 / 20)
    assert obs["uav_1"][-1, 2] == pytest.approx((20 - n0) / 20)


def test_observations_given_out_stay_valid(point_env):
    env = point_env(uavs={"slots": 4}, observation={"history": 2})
    first, _ = env.reset(seed=0)
    keep = first["uav_0"].copy()
    env.step(act(env, 1))
    env.step(act(env, 1))
    assert np.array_equal(first["uav_0"], keep)


# ----------------------------------------------------------------------------- bad actions
@pytest.mark.parametrize("bad", [9, -1, "a", 1.5, None, [1]])
def test_wrong_action_is_a_value_error(bad):
    env = CoverageParallelEnv(point_scenario())
    env.reset(seed=0)
    with pytest.raises(ValueError, match="uav_0"):
        env.step({"uav_0": bad})
    env.step({"uav_0": np.int64(3)})  # numpy integers are fine
    env.step({"uav_0": 2.0})  # an integral float is accepted as its integer


def test_missing_and_unknown_agents():
    env = CoverageParallelEnv(point_scenario(uavs={"count": 2}))
    env.reset(seed=0)
    with pytest.raises(ValueError, match="uav_1"):
        env.step({"uav_0": 0})
    with pytest.raises(ValueError, match="uav_9"):
        env.step({"uav_0": 0, "uav_1": 0, "uav_9": 0})
    assert env.world.t == 0  # nothing happened


def test_bad_render_mode():
    with pytest.raises(ValueError, match="render_mode"):
        CoverageParallelEnv("paper/large_var_k4", render_mode="human")


# ----------------------------------------------------------------------------- seeding, copies
def test_same_seed_same_episode():
    def run(seed):
        env = CoverageParallelEnv("paper/mobile_k4", n_uavs=2)
        env.reset(seed=seed)
        rng = np.random.default_rng(5)
        out = []
        while env.agents:
            a = rng.integers(0, 9, size=2).tolist()
            _, r, *_ = env.step(act(env, *a))
            out.append(tuple(r.values()))
        return out, env.world.distinct_users

    assert run(1) == run(1)
    assert run(1) != run(2)


def test_deepcopy_steps_independently():
    env = CoverageParallelEnv("paper/large_var_k4")
    env.reset(seed=0)
    env.step({"uav_0": 1})
    twin = copy.deepcopy(env)
    a = env.step({"uav_0": 3})
    b = twin.step({"uav_0": 3})
    assert a[1] == b[1] and np.array_equal(a[0]["uav_0"], b[0]["uav_0"])
    twin.step({"uav_0": 3})
    assert env.world.t == 2 and twin.world.t == 3


# ----------------------------------------------------------------------------- properties
def jain_of(counts: np.ndarray) -> float:
    return (
        float(counts.sum() ** 2 / (len(counts) * (counts * counts).sum())) if counts.any() else 0.0
    )


@given(
    seed=st.integers(0, 2**31 - 1),
    name=st.sampled_from(
        ["paper/large_var_k4", "paper/mobile_k4", "paper_wide/small_var_k4", "multi/k8_four_uavs"]
    ),
    n_uavs=st.integers(1, 4),
    mode=st.sampled_from(["individual", "team"]),
    jitter=st.sampled_from([0.0, 3.0]),
)
def test_random_trajectories_against_numpy(seed, name, n_uavs, mode, jitter):
    over = {"slots": 25, "reward_mode": mode, "start": "random"}
    if jitter:
        over["users__mobility"] = {"speed": 1.0, "direction": 0.3, "jitter_std": jitter}
    env = CoverageParallelEnv(name, n_uavs=n_uavs, **over)
    env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    lat, n = env.lattice, env.n_users
    counts = np.zeros(n, dtype=np.int64)
    ever = np.zeros(n, dtype=bool)
    visited: set[tuple[int, int]] = set()
    prev_distinct = 0
    while env.agents:
        t = env.world.t + 1
        actions = rng.integers(0, 9, size=n_uavs).tolist()
        _, rew, _, _, info = env.step(act(env, *actions))
        st_ = env.world
        # every position on the lattice
        assert lat.on_lattice(st_.pos_array()).all()
        # coverage recomputed in numpy from positions (metres) and users of slot t
        cov = coverage(st_.pos_array() * lat.half, env.users_at(t), env.radius)  # (K, N)
        now = cov.any(axis=0)
        newly = now & ~ever
        counts += now
        ever |= now
        f = jain_of(counts)
        assert 0.0 <= f <= 1.0 + 1e-12
        assert st_.tally.counts().tolist() == counts.tolist()
        assert st_.tally.jain == pytest.approx(f)
        # distinct users never decrease and never exceed N
        assert prev_distinct <= st_.distinct_users == ever.sum() <= n
        prev_distinct = st_.distinct_users
        new_pts = [p not in visited for p in st_.pos]
        for i, a in enumerate(env.possible_agents):
            terms = info[a]
            assert sum(terms.values()) == pytest.approx(rew[a])
            assert terms["fairness"] == pytest.approx(f)
            assert terms["new_point"] == (0.2 if new_pts[i] else 0.0)
            if mode == "team":
                assert terms["new_users"] == newly.sum()
            else:
                share = cov[i] & newly
                expect = (
                    1.0 / cov[:, share].sum(axis=0)
                ).sum()  # split among the UAVs covering each
                assert terms["new_users"] == pytest.approx(expect)
        if mode == "individual":
            assert sum(info[a]["new_users"] for a in env.possible_agents) == pytest.approx(
                newly.sum()
            )
        visited.update(st_.pos)
    assert env.world.t == 25


@given(
    seed=st.integers(0, 2**31 - 1),
    name=st.sampled_from(["paper/large_var_k4", "paper/mobile_k4", "multi/mobile_k4_three_uavs"]),
)
def test_fast_coverage_paths_equal_the_numpy_path(seed, name):
    """The coverage table (stationary users) and the per-node timelines (moving users) give the
    same episode, reward for reward, as world.coverage() on users_at(t) slot by slot."""
    fast = CoverageParallelEnv(name, slots=30)
    slow = CoverageParallelEnv(name, slots=30)
    fast.reset(seed=seed)
    slow.reset(seed=seed)
    cov = fast.world.coverage
    assert cov.table is not None or cov.events is not None
    slow.world.coverage = slow.world.coverage.uncached()  # force the numpy path
    rng = np.random.default_rng(seed)
    while fast.agents:
        a = dict(
            zip(fast.possible_agents, rng.integers(0, 9, size=fast.n_uavs).tolist(), strict=True)
        )
        ra, rb = fast.step(a)[1], slow.step(a)[1]
        assert ra == rb
        assert fast.world.last_cov == slow.world.last_cov
        if fast.agents:  # the greedy look-ahead of the next slot, too
            assert fast.action_rewards(0) == slow.action_rewards(0)
    assert fast.world.curve == slow.world.curve


@pytest.mark.parametrize("name", ["paper/large_var_k4", "paper/mobile_k4"])
def test_a_copy_reset_leaves_the_original_alone(name):
    env = CoverageParallelEnv(name)
    env.reset(seed=0)
    ref = copy.deepcopy(env)
    twin = copy.deepcopy(env)
    twin.reset(seed=99)
    for a in (1, 1, 3, 3, 2):
        twin.step({"uav_0": a})
    for a in (1, 3, 3, 2, 0, 5):
        assert env.step({"uav_0": a})[1] == ref.step({"uav_0": a})[1]
    assert env.world.curve == ref.world.curve


def test_cover_bits_any_slot_on_moving_users():
    env = CoverageParallelEnv("paper/mobile_k4")
    env.reset(seed=0)
    pts = [tuple(map(int, p)) for p in env.lattice.points()]
    for t in (0, 1, 40, 67, 80):  # 80 > T: computed directly, not from the episode's timelines
        xy = np.array(pts, dtype=np.float64) * env.lattice.half
        expect = [
            int(np.sum(1 << np.flatnonzero(row).astype(object))) if row.any() else 0
            for row in coverage(xy, env.users_at(t), env.radius)
        ]
        assert env.cover_bits(pts, t) == expect
