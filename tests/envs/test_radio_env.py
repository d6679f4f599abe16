"""The env with the radio and motion options: PettingZoo conformance and seeding, the 11-action
space (only with altitude levels), climbing and descending through the env, the altitude parts of
every observation mode and of the state, ``info`` (``altitude``, ``served``), rendering at each
footprint's real radius, families (the demand map: ``test_radio_demand.py``)."""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np
import pytest
from conftest import _merge
from pettingzoo.test import api_test, parallel_api_test, parallel_seed_test

import uavmulti
from uavmulti.envs.coverage import CoverageParallelEnv
from uavmulti.envs.demand import demand_layout
from uavmulti.envs.demand_grid import WINDOW
from uavmulti.scenario import Scenario, load_scenario
from uavmulti.scenario.schema import build_scenario

# urban channel, 2 GHz, 90 dB: mean ground radii ≈ 123.0, 168.3, 201.0 m at 60, 100, 140 m
LEVELS = [60, 100, 140]
A2G = {"model": "a2g", "environment": "urban", "max_path_loss_db": 90}
WAYPOINT = {"model": "random_waypoint", "speed": [5.0, 15.0], "pause": [0, 2]}
GAUSS = {"model": "gauss_markov", "alpha": 0.7, "speed": 8.0, "direction": 0.5}


def radio(
    base: str = "paper/large_var_k4",
    *,
    levels: list[float] | None = LEVELS,
    altitude: float | None = 100,
    los: str = "mean",
    mobility: dict | None = None,
    capacity: int | None = None,
    **sections: Any,
) -> Scenario:
    """A bundled scenario with the urban channel at ``altitude`` (with ``levels``: that list)."""
    data = load_scenario(base).model_dump(exclude_none=True)
    data["name"] = "test/radio"
    data["coverage"] = dict(A2G, los=los)
    uavs = data["uavs"]
    uavs.pop("coverage_radius", None)
    if altitude is not None:
        uavs["altitude"] = altitude
    if levels is not None:
        uavs["altitudes"] = list(levels)
    if capacity is not None:
        uavs["capacity"] = capacity
    if mobility is not None:
        data["users"]["mobility"] = mobility
        for cl in data["users"]["clusters"]:
            cl.pop("velocity", None)
    return build_scenario(_merge(data, sections), "test/radio")


VARIANTS = {
    "levels": {},
    "one_altitude": {"levels": None},
    "random_los": {"los": "random"},
    "waypoint": {"mobility": WAYPOINT},
    "gauss_markov": {"mobility": GAUSS, "los": "random"},
    "capacity": {"capacity": 3},
    "drift": {"base": "paper/mobile_k4"},
}


# ----------------------------------------------------------------------------- API conformance
@pytest.mark.parametrize("n_uavs", [1, 3])
@pytest.mark.parametrize("variant", sorted(VARIANTS))
def test_parallel_api_and_seed(variant, n_uavs):
    scn = radio(**VARIANTS[variant], uavs={"slots": 15})
    parallel_api_test(CoverageParallelEnv(scn, n_uavs=n_uavs), num_cycles=17)
    parallel_seed_test(lambda: CoverageParallelEnv(scn, n_uavs=n_uavs), num_cycles=15)


@pytest.mark.parametrize("mode", ["paper", "team", "map", "demand"])
def test_every_mode_passes_the_api_test_with_levels(mode):
    scn = radio(los="random", mobility=WAYPOINT, uavs={"slots": 8}, observation={"mode": mode})
    parallel_api_test(CoverageParallelEnv(scn, n_uavs=2), num_cycles=10)


def test_aec_api_with_levels():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        api_test(uavmulti.env(radio(capacity=4), n_uavs=2, slots=10), num_cycles=25)


def test_same_seed_same_episode_with_random_los_and_tracks():
    scn = radio(los="random", mobility=GAUSS, uavs={"slots": 12})
    runs = []
    for _ in range(2):
        env = CoverageParallelEnv(scn, n_uavs=2)
        env.reset(seed=7)
        rng = np.random.default_rng(0)
        trace = []
        while env.agents:
            obs, rew, *_ = env.step({a: int(rng.integers(0, 11)) for a in env.agents})
            trace.append((obs["uav_0"].tobytes(), rew["uav_1"], env.state().tobytes()))
        runs.append(trace)
    assert runs[0] == runs[1]


# ----------------------------------------------------------------------------- actions
def test_eleven_actions_only_with_altitude_levels():
    assert CoverageParallelEnv(radio()).action_space("uav_0").n == 11
    assert CoverageParallelEnv(radio(levels=None)).action_space("uav_0").n == 9
    assert CoverageParallelEnv(radio(levels=None, los="random")).action_space("uav_0").n == 9
    assert CoverageParallelEnv("paper/large_var_k4").action_space("uav_0").n == 9


@pytest.mark.parametrize(("levels", "bad"), [(LEVELS, 11), (LEVELS, -1), (None, 9), (None, 10)])
def test_actions_beyond_the_space_are_refused(levels, bad):
    env = CoverageParallelEnv(radio(levels=levels))
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"actions\['uav_0'\]: expected an integer in 0\.\."):
        env.step({"uav_0": bad})
    env.step({"uav_0": env.action_space("uav_0").n - 1})  # the last action is accepted


def point_radio(*, users_at: tuple[float, float], start_altitude: float, **extra: Any) -> Scenario:
    """10 users on one point; one UAV at the centre (500, 500) of the paper's area."""
    data = {
        "name": "test/radio_points",
        "coverage": A2G,
        "users": {
            "count": 10,
            "clusters": [{"weight": 1.0, "mean": list(users_at), "variance": 0}],
        },
        "uavs": {"altitudes": LEVELS, "altitude": start_altitude, "slots": 10},
    }
    return build_scenario(_merge(data, extra), "test/radio_points")


def test_climb_and_descend_through_the_env():
    """Users 150 m away: out of reach at 60 m (R ≈ 123 m), covered from 100 m (R ≈ 168 m).
    Climbing keeps the ground point; a climb at the top and a descent at the bottom are refused
    with the out-of-area penalty."""
    scn = point_radio(users_at=(650.0, 500.0), start_altitude=60)
    env = CoverageParallelEnv(scn)
    radii = env.rules.radii
    assert radii[0] < 150 < radii[1] < radii[2]
    obs, _ = env.reset(seed=0)
    node = env.world.nodes[0]
    assert obs["uav_0"][-1, 5] == np.float32(60 / 140)
    steps = [  # action, altitude after, new users, penalty, new point
        (0, 60.0, 0.0, 0.0, 0.2),  # stay: slot 1 at the start point (a new point)
        (9, 100.0, 10.0, 0.0, 0.0),  # climb: same ground point, now in reach
        (9, 140.0, 0.0, 0.0, 0.0),
        (9, 140.0, 0.0, -1.0, 0.0),  # refused at the top
        (10, 100.0, 0.0, 0.0, 0.0),
        (10, 60.0, 0.0, 0.0, 0.0),
        (10, 60.0, 0.0, -1.0, 0.0),  # refused at the bottom
    ]
    for action, alt, new, penalty, point in steps:
        obs, rew, _, _, info = env.step({"uav_0": action})
        i = info["uav_0"]
        assert (i["altitude"], i["new_users"], i["penalty"], i["new_point"]) == (
            alt,
            new,
            penalty,
            pytest.approx(point),
        )
        assert env.world.nodes[0] == node
        assert obs["uav_0"][-1, 5] == np.float32(alt / 140)
        assert env.state()[-1] == np.float32(alt / 140)
    assert env.world.levels_trajectory == [[0], [0], [1], [2], [2], [1], [0], [0]]
    assert "served" not in info["uav_0"]


def test_info_served_only_with_a_capacity():
    """Three UAVs over one crowd of 10 with capacity 4: 4 + 4 + 2 served in the first slot."""
    scn = point_radio(users_at=(500.0, 550.0), start_altitude=100, uavs={"count": 3, "capacity": 4})
    env = CoverageParallelEnv(scn)
    env.reset(seed=0)
    _, _, _, _, info = env.step(dict.fromkeys(env.agents, 0))
    assert [info[a]["served"] for a in env.agents] == [4, 4, 2]
    assert env.world.distinct_users == 10
    env2 = CoverageParallelEnv("multi/k4_two_uavs")
    env2.reset(seed=0)
    _, _, _, _, info2 = env2.step(dict.fromkeys(env2.agents, 0))
    assert set(info2["uav_0"]) == {"new_users", "new_point", "fairness", "penalty", "overlap"}


# ----------------------------------------------------------------------------- spaces and values
def _shapes(scn: Scenario, k: int) -> dict[str, tuple[int, ...]]:
    out = {}
    for mode in ("paper", "team", "map", "demand"):
        env = CoverageParallelEnv(scn.replace(observation_mode=mode, n_uavs=k))
        out[mode] = env.observation_space("uav_0").shape
        out["state"] = env.state_space.shape
    return out


@pytest.mark.parametrize("k", [1, 3])
def test_observation_and_state_shapes(k):
    """Altitude levels add one feature per altitude shown; one altitude adds nothing."""
    n_feat = 734  # the demand vector on the paper's lattice
    w2 = (2 * WINDOW + 1) ** 2
    p = 221  # hover points
    assert _shapes(radio(levels=None), k) == {
        "paper": (10, 5),
        "team": (10, 6 + 2 * (k - 1)),
        "map": (5, 21, 21),
        "demand": (n_feat,),
        "state": (2 * k + 2 + p,),
    }
    assert _shapes(radio(), k) == {
        "paper": (10, 6),
        "team": (10, 6 + 2 * (k - 1) + k),
        "map": (7, 21, 21),
        "demand": (n_feat + w2 + 3,),
        "state": (2 * k + 2 + p + k,),
    }
    assert _shapes(radio(levels=None), k) == _shapes(load_scenario("paper/large_var_k4"), k)


def test_altitudes_in_every_mode():
    """Three UAVs at three levels (climbs in the first slots): each mode shows them."""
    scn = radio(altitude=60, uavs={"count": 3, "start": [[500, 500], [600, 500], [500, 500]]})
    frac = {0: 60 / 140, 1: 100 / 140, 2: 1.0}
    plan = [[0, 9, 9], [0, 0, 9]]  # levels after: [0, 1, 2]
    for mode in ("paper", "team", "map", "demand"):
        env = CoverageParallelEnv(scn.replace(observation_mode=mode))
        env.reset(seed=0)
        for acts in plan:
            obs, *_ = env.step(dict(zip(env.agents, acts, strict=True)))
        lv = env.world.level
        assert lv == [0, 1, 2]
        f32 = [np.float32(frac[x]) for x in lv]
        o = [obs[a] for a in env.agents]
        if mode == "paper":
            assert [x[-1, 5] for x in o] == f32
        elif mode == "team":
            # uav_0 and uav_2 share a node: uav_2 is uav_0's nearest teammate, then uav_1
            assert list(o[0][-1, -3:]) == [f32[0], f32[2], f32[1]]
            assert list(o[1][-1, -3:]) == [f32[1], f32[0], f32[2]]  # ties by UAV index
            assert list(o[2][-1, -3:]) == [f32[2], f32[0], f32[1]]
        elif mode == "map":
            n1 = 21
            for i, x in enumerate(o):
                assert np.all(x[5] == f32[i])  # own altitude, a constant plane
            centre, east = (10, 10), (12, 10)
            assert o[0][6][centre] == np.float32(frac[2] / 3)  # uav_2 there
            assert o[0][6][east] == np.float32(frac[1] / 3)
            assert o[1][6][centre] == np.float32((frac[0] + frac[2]) / 3)
            assert o[1][6][east] == 0.0
            assert np.count_nonzero(o[2][6]) == 2 and o[2][6].size == n1 * n1
        else:
            lay = env.obs_mode.layout
            a0 = lay["altitude_scalars"].start
            assert [x[a0] for x in o] == f32
            centre = (2 * WINDOW + 1) ** 2 // 2
            east = centre + 2 * (2 * WINDOW + 1)  # x offset +2 half cells
            t0 = lay["team_altitude_window"].start
            assert o[0][t0 + centre] == f32[2] and o[0][t0 + east] == f32[1]
            assert o[1][t0 + centre - 2 * (2 * WINDOW + 1)] == f32[2]  # max of uav_0, uav_2
        state = env.state()
        assert list(state[-3:]) == f32


def test_demand_altitude_parts_come_after_the_legacy_layout():
    """With levels, every index of the paper-layout demand vector keeps its meaning: the
    first 733 entries equal those of the same world seen without the altitude parts."""
    scn = radio(uavs={"count": 2}, observation={"mode": "demand"})
    env = CoverageParallelEnv(scn)
    obs, _ = env.reset(seed=3)
    lay_old = demand_layout(20)
    assert env.obs_mode.layout["scalars"] == lay_old["scalars"]
    assert env.observation_space("uav_0").shape[0] == lay_old["scalars"].stop + 121 + 3 + 1


# ----------------------------------------------------------------------------- rendering
def _footprints(ax: Any) -> list[tuple[float, float, float]]:
    """(x, y, radius) of every circle drawn, from the patch collections' paths (data units)."""
    from matplotlib.collections import PatchCollection

    out = []
    for coll in ax.collections:
        if isinstance(coll, PatchCollection):
            for path in coll.get_paths():
                v = path.vertices
                lo, hi = v.min(axis=0), v.max(axis=0)
                c, r = (lo + hi) / 2, (hi - lo) / 2
                assert r[0] == pytest.approx(r[1])
                out.append((round(float(c[0]), 6), round(float(c[1]), 6), float(r[0])))
    return sorted(out)


def test_rendering_draws_each_footprint_at_its_real_radius():
    from uavmulti.envs.rendering import draw_episode, render_frame
    from uavmulti.io import new_figure

    scn = point_radio(users_at=(650.0, 500.0), start_altitude=60)
    env = CoverageParallelEnv(scn, render_mode="rgb_array")
    env.reset(seed=0)
    for a in (0, 9, 3, 9):  # 60 m at the centre, 100 m there, move east, climb to 140 m
        env.step({"uav_0": a})
    r = env.rules.radii
    fig = new_figure(6, 6, 50)
    ax = fig.add_axes((0, 0, 1, 1))
    draw_episode(ax, env)
    got = _footprints(ax)
    want = [(500.0, 500.0, r[0]), (500.0, 500.0, r[1]), (600.0, 500.0, r[1]), (600.0, 500.0, r[2])]
    assert len(got) == len(want)
    for (x, y, rad), (wx, wy, wr) in zip(got, sorted(want), strict=True):
        assert (x, y) == (wx, wy) and rad == pytest.approx(wr, rel=1e-9)
    assert any(t.get_text() == "140 m" for t in ax.texts)  # the altitude beside the UAV
    assert render_frame(env).dtype == np.uint8
    # the same world seen one slot earlier: no 140 m footprint yet
    fig2 = new_figure(6, 6, 50)
    ax2 = fig2.add_axes((0, 0, 1, 1))
    draw_episode(ax2, env.episode_view(t=3))
    assert max(rad for *_, rad in _footprints(ax2)) == pytest.approx(r[1])
    assert [t.get_text() for t in ax2.texts] == ["100 m"]


def test_rendering_without_levels_uses_the_scenario_radius():
    from uavmulti.envs.rendering import draw_episode
    from uavmulti.io import new_figure

    for scn, radius in ((load_scenario("paper/large_var_k4"), 50.0), (radio(levels=None), None)):
        env = CoverageParallelEnv(scn)
        env.reset(seed=0)
        for a in (1, 3):
            env.step({"uav_0": a})
        fig = new_figure(6, 6, 50)
        ax = fig.add_axes((0, 0, 1, 1))
        draw_episode(ax, env)
        want = env.scenario.coverage_radius if radius is None else radius
        assert [rad for *_, rad in _footprints(ax)] == [pytest.approx(want)] * 2
        assert env.episode_view().radii is None and not ax.texts


# ----------------------------------------------------------------------------- families
def test_a_family_draw_with_other_actions_is_refused(monkeypatch):
    """Spaces are fixed at construction: a draw with altitude levels on an env built for 9
    actions is refused in one line (no bundled family draws radio options today)."""
    env = CoverageParallelEnv("families/mixed", n_uavs=1)
    env.reset(seed=0)
    fam = type(env.family)
    monkeypatch.setattr(fam, "draw", lambda self, rng, name=None: radio())
    msg = (
        r"^families/mixed: draw 'families/mixed#1' has 11 actions, altitudes \[60.0, 100.0, "
        r"140.0\], no capacity, the env was built for 9 actions, one altitude, no capacity"
    )
    with pytest.raises(ValueError, match=msg):
        env.reset(seed=1)


def test_gymnasium_env_follows_the_action_space():
    import gymnasium
    from gymnasium.utils.env_checker import check_env

    env = gymnasium.make("uavmulti/Coverage-v0", scenario=radio(capacity=5), slots=10)
    assert env.action_space == gymnasium.spaces.Discrete(11)
    check_env(env.unwrapped, skip_render_check=True)
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.int64(9))
    assert info["altitude"] == 140.0 and "served" in info
    assert gymnasium.make("uavmulti/Coverage-v0", scenario=radio(levels=None)).action_space.n == 9
