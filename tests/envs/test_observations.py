"""Observation modes: shapes, dtypes, bounds, hand-worked team and map cases."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import uavmulti
from uavmulti import Scenario
from uavmulti.envs.observations import OBSERVATION_MODES, relative_positions
from uavmulti.lattice import Lattice
from uavmulti.sim.coverage import coverage
from uavmulti.sim.density import hotspot_prior
from uavmulti.sim.users import mixture_of, sample_users

MODES = ("paper", "team", "map")


def tiny(
    k: int = 3, radius: float | None = None, slots: int = 3, history: int = 2, **obs
) -> Scenario:
    """200 m × 200 m, 2 cells a side (n = 4, half = 50 m); 4 users, all at (50, 50)."""
    starts = [[0, 0], [200, 0], [100, 100]][:k]
    return Scenario.model_validate(
        {
            "name": "tiny",
            "area": {"side": 200, "cells_per_side": 2},
            "uavs": {"count": k, "start": starts, "slots": slots, "coverage_radius": radius},
            "users": {"count": 4, "clusters": [{"weight": 1.0, "mean": [50, 50], "variance": 0}]},
            "observation": {"history": history, **obs},
        }
    )


def run(env, actions_per_slot):
    """Reset (seed 0), play the given joint actions; return the list of observation dicts."""
    obs, _ = env.reset(seed=0)
    out = [obs]
    for acts in actions_per_slot:
        obs, *_ = env.step(dict(zip(env.possible_agents, acts, strict=True)))
        out.append(obs)
    return out


def test_registry_has_modes():
    assert set(MODES) <= set(OBSERVATION_MODES)


@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("k", [1, 2, 5])
@pytest.mark.parametrize("scenario", ["multi/k8_four_uavs", "multi/mobile_k4_three_uavs"])
def test_shapes_dtypes_bounds(mode, k, scenario):
    env = uavmulti.parallel_env(scenario, n_uavs=k, obs=mode)
    space = env.observation_space("uav_0")
    assert all(env.observation_space(a) is space for a in env.possible_agents)
    h = env.scenario.observation.history
    n1 = env.lattice.n + 1
    expected = {"paper": (h, 5), "team": (h, 5 + 2 * (k - 1) + 1), "map": (5, n1, n1)}[mode]
    assert space.shape == expected and space.dtype == np.float32
    if mode == "team":
        rel = slice(5, 5 + 2 * (k - 1))
        assert (space.low[:, rel] == -1).all() and (np.delete(space.low, rel, axis=1) == 0).all()
        assert (space.high == 1).all()
    else:
        assert (space.low == 0).all() and (space.high == 1).all()
    rng = np.random.default_rng(k)
    kept = []
    for ep in range(2):
        obs, _ = env.reset(seed=ep)
        while True:
            for a, o in obs.items():
                assert o.dtype == np.float32 and o.shape == expected
                assert space.contains(o), (mode, a)
            kept.append({a: (o, o.copy()) for a, o in obs.items()})
            if not env.agents:
                break
            obs, *_ = env.step({a: int(rng.integers(9)) for a in env.agents})
    # arrays handed out are never changed afterwards (fresh per step, views never rewritten)
    for d in kept:
        for o, c in d.values():
            np.testing.assert_array_equal(o, c)


@pytest.mark.parametrize("k", [1, 3])
def test_team_starts_with_the_paper_row(k):
    """Columns 0..4 of ``team`` are exactly the ``paper`` observation on the same episode."""
    rng = np.random.default_rng(0)
    acts = rng.integers(0, 9, size=(20, k)).tolist()
    p = run(uavmulti.parallel_env("multi/k8_four_uavs", n_uavs=k, obs="paper"), acts)
    t = run(uavmulti.parallel_env("multi/k8_four_uavs", n_uavs=k, obs="team"), acts)
    for op, ot in zip(p, t, strict=True):
        for a in op:
            np.testing.assert_array_equal(ot[a][:, :5], op[a])


def test_team_breaks_the_symmetry_of_a_shared_start():
    """UAVs at one start point get different observations (their index), so that one shared
    greedy network can send them different ways."""
    env = uavmulti.parallel_env("multi/k8_four_uavs", n_uavs=3, start="center", obs="team")
    obs, _ = env.reset(seed=0)
    np.testing.assert_array_equal(obs["uav_0"][:, :-1], obs["uav_2"][:, :-1])
    assert [float(obs[a][0, -1]) for a in env.possible_agents] == [0.0, 0.5, 1.0]
    one = uavmulti.parallel_env("multi/k8_four_uavs", n_uavs=1, obs="team").reset(seed=0)[0]
    assert one["uav_0"][0, -1] == 0.0


def test_relative_positions_order_and_ties():
    pos = np.array([[0, 0], [4, 0], [2, 2]])
    rel = relative_positions(pos, 4)
    np.testing.assert_allclose(rel[0], [[0.5, 0.5], [1.0, 0.0]])  # nearest (d² 8) first
    np.testing.assert_allclose(rel[1], [[-0.5, 0.5], [-1.0, 0.0]])
    np.testing.assert_allclose(rel[2], [[-0.5, -0.5], [0.5, -0.5]])  # tie (8, 8): UAV index order
    assert relative_positions(pos[:1], 4).shape == (1, 0, 2)


def test_team_hand_worked():
    # UAV 0 NE (0,0)->(1,1), UAV 1 stays at (4,0), UAV 2 SW (2,2)->(1,1); then all stay.
    env = uavmulti.parallel_env(tiny(), obs="team")
    o0, o1, o2 = run(env, [[2, 0, 6], [0, 0, 0]])
    third = 2.0 / 3.0
    start0 = [0, 0, 0, 0, 1, 0.5, 0.5, 1.0, 0.0, 0]  # last: UAV index 0 / (K - 1)
    np.testing.assert_allclose(o0["uav_0"], [start0, start0])  # padded with the start row
    np.testing.assert_allclose(o0["uav_2"][-1], [0.5, 0.5, 0, 0, 1, -0.5, -0.5, 0.5, -0.5, 1.0])
    # slot 1: UAVs 0 and 2 both at (1,1) cover all 4 users
    slot1_0 = [0.25, 0.25, 1.0, 0, third, 0.0, 0.0, 0.75, -0.25, 0.0]
    slot1_1 = [1.0, 0.0, 0.0, 0, third, -0.75, 0.25, -0.75, 0.25, 0.5]
    np.testing.assert_allclose(o1["uav_0"], [start0, slot1_0], rtol=1e-6)
    np.testing.assert_allclose(o1["uav_1"][-1], slot1_1, rtol=1e-6)
    # slot 2: everyone stayed, so every hover point is a revisit; window slides by one row
    slot2_0 = [0.25, 0.25, 1.0, 1, 1 / 3, 0.0, 0.0, 0.75, -0.25, 0.0]
    np.testing.assert_allclose(o2["uav_0"], [slot1_0, slot2_0], rtol=1e-6)
    assert o2["uav_1"][-1][3] == 1.0 and o2["uav_1"][-1][2] == 0.0


def test_map_hand_worked():
    env = uavmulti.parallel_env(tiny(), obs="map")
    n1 = 5
    o0, o1 = run(env, [[2, 0, 6]])
    m = o0["uav_0"]
    assert m.shape == (5, n1, n1)
    assert m[0, 0, 0] == 1 and m[0].sum() == 1  # own position (0,0)
    np.testing.assert_allclose(m[1][[4, 2], [0, 2]], [1 / 3, 1 / 3])  # the two others
    assert m[1].sum() == pytest.approx(2 / 3)
    assert m[2].sum() == 0 and m[3].sum() == 0  # the start is not a visit; nothing served
    assert (m[4] == 1).all()
    a, b = o1["uav_0"], o1["uav_1"]
    assert a[0, 1, 1] == 1 and a[0].sum() == 1
    assert a[1, 1, 1] == pytest.approx(1 / 3) and a[1, 4, 0] == pytest.approx(1 / 3)
    assert (
        b[0, 4, 0] == 1
        and b[1, 1, 1] == pytest.approx(2 / 3)
        and b[1].sum() == pytest.approx(2 / 3)
    )
    visited = np.zeros((n1, n1))
    visited[1, 1] = visited[4, 0] = 1
    np.testing.assert_array_equal(a[2], visited)
    served = np.zeros((n1, n1))
    served[1, 1] = 1.0  # 4 users, credited 2 + 2 from (1,1), / N = 4
    np.testing.assert_allclose(a[3], served)
    np.testing.assert_allclose(a[4], 2 / 3, rtol=1e-6)
    for c in (2, 3, 4):  # team channels: the same for every UAV
        np.testing.assert_array_equal(a[c], b[c])


def test_map_served_split_between_nodes():
    """R = 75 m: the corners (0,0) and (2,2) both cover the users at (50, 50): half each."""
    env = uavmulti.parallel_env(tiny(radius=75.0), obs="map")
    _, o1, o2 = run(env, [[2, 0, 0], [3, 0, 0]])  # UAV 0 -> (1,1); UAV 2 stays at (2,2)
    np.testing.assert_allclose(o1["uav_1"][3][[1, 2], [1, 2]], [0.5, 0.5])
    # slot 2: UAV 0 moves to (3,1), covers nobody new; served map unchanged
    np.testing.assert_allclose(o2["uav_1"][3], o1["uav_1"][3])
    assert o2["uav_1"][2][3, 1] == 1


def test_hotspot_channel_and_prior():
    env = uavmulti.parallel_env(tiny(hotspot_prior=True), obs="map")
    obs, _ = env.reset(seed=0)
    prior = obs["uav_0"][5]
    assert obs["uav_0"].shape == (6, 5, 5) and prior.max() == 1.0
    assert prior[1, 1] == 1.0  # the point cluster sits at the centre (1,1)
    gh = env.lattice.grid_h()
    assert (prior.ravel()[(gh[:, 0] - gh[:, 1]) % 2 != 0] == 0).all()


@pytest.mark.slow
def test_hotspot_prior_matches_monte_carlo():
    """The quadrature agrees with the share of sampled users each node covers (σ = 100 m; the
    cluster at (800, 0) sits on the border, so the truncation matters)."""
    scn = uavmulti.load_scenario("multi/k8_four_uavs")
    lat = Lattice(scn.area.side, scn.area.cells_per_side)
    prior = hotspot_prior(scn, lat).ravel()
    xy, _ = sample_users(np.random.default_rng(0), 40_000, mixture_of(scn))
    grid = lat.grid_h() * lat.half
    share = coverage(grid, xy, scn.coverage_radius).mean(axis=1)
    gh = lat.grid_h()
    share[(gh[:, 0] - gh[:, 1]) % 2 != 0] = 0
    scale = share @ prior / (prior @ prior)  # the prior is the share up to a factor
    assert np.abs(share / scale - prior).max() < 0.1  # sampling noise ≈ 0.02 per node
    assert np.corrcoef(prior, share)[0, 1] > 0.997


def test_unknown_mode_is_one_line_error():
    with pytest.raises(ValueError, match="observation.mode"):
        uavmulti.parallel_env("multi/k8_four_uavs", obs="nope")


@pytest.mark.parametrize("k", [1, 2, 3, 5, 8])
def test_team_rows_equal_the_numpy_construction_bit_for_bit(k):
    """The team rows (built with plain floats) equal a numpy construction from the world's state
    with :func:`relative_positions`, as float32 bits, along random trajectories (random starts:
    UAVs meet and tie)."""
    env = uavmulti.parallel_env("paper/large_var_k4", n_uavs=k, obs="team", start="random")
    lat = env.lattice
    sc = lat.half / lat.side
    index = np.arange(k, dtype=np.float32) / max(k - 1, 1)
    for seed in (0, 1):
        obs, _ = env.reset(seed=seed)
        rng = np.random.default_rng(seed)
        while True:
            st = env.world
            pos = np.array(st.pos, dtype=np.float64)
            want = np.empty((k, 5 + 2 * (k - 1) + 1), dtype=np.float32)
            want[:, 0:2] = pos * sc
            if st.t == 0:
                want[:, 2:4], want[:, 4] = 0.0, 1.0
            else:
                want[:, 2] = [c.bit_count() * (1.0 / st.n_users) for c in st.last_cov]
                want[:, 3] = st.last_revisit
                want[:, 4] = (st.slots - st.t) / st.slots
            want[:, 5:-1] = relative_positions(pos, lat.n).reshape(k, -1)
            want[:, -1] = index
            got = np.stack([obs[a][-1] for a in env.possible_agents])
            assert got.tobytes() == want.tobytes()
            if not env.agents:
                break
            acts = rng.integers(0, 9, size=k).tolist()
            obs, *_ = env.step(dict(zip(env.possible_agents, acts, strict=True)))


@settings(max_examples=25, deadline=None)
@given(
    k=st.integers(1, 12),
    seed=st.integers(0, 10_000),
    energy=st.booleans(),
    levels=st.booleans(),
)
def test_team_rows_by_numpy_equal_the_python_rows(k, seed, energy, levels):
    """``team``'s numpy rows (many UAVs) are the Python rows, value for value, whatever the team,
    with ties (UAVs on one node, equal distances), altitudes and batteries."""
    from uavmulti.envs.observations import TeamObservation

    over = {"uavs__energy": {"battery_wh": 0.7}} if energy else {}
    name = "radio/urban_levels" if levels else "paper/large_var_k4"
    env = uavmulti.parallel_env(name, n_uavs=k, obs="team", slots=6, **over)
    mode = env.obs_mode
    assert isinstance(mode, TeamObservation)
    env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    for first in (True, False, False, False):
        want = np.array(mode._rows(env.world, first), dtype=np.float64).reshape(k, -1)
        got = mode._table(env.world, first)
        assert got.shape == want.shape and np.array_equal(got, want)
        acts = rng.integers(0, env.n_actions, size=k).tolist()
        env.step(dict(zip(env.agents, acts, strict=True)))
