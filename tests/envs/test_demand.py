"""The ``demand`` observation against a brute-force count on hand-made worlds, its space, and
its arrays (read-only, fresh, in the space, independent of K, T and N)."""

from __future__ import annotations

import copy

import numpy as np
import pytest
from conftest import point_scenario
from pettingzoo.test import parallel_api_test

import uavmulti
from uavmulti.envs.coverage import CoverageParallelEnv
from uavmulti.envs.demand import DemandObservation, demand_layout
from uavmulti.envs.demand_grid import BLOCK, WINDOW, n_blocks
from uavmulti.envs.observations import OBSERVATION_MODES

# L = 1000 m, 10 cells: half-cell 50 m, R = 50 m, n = 20. Point clusters put users exactly R from
# some nodes (the coverage test is inclusive); spread clusters put them anywhere.
CLUSTERS = {
    "users": {
        "count": 60,
        "clusters": [
            {"weight": 0.3, "mean": [500, 600], "variance": 0},
            {"weight": 0.2, "mean": [525, 475], "variance": 0},
            {"weight": 0.3, "mean": [300, 250], "std": 40},
            {"weight": 0.2, "mean": [820, 780], "std": 70},
        ],
    }
}
MOVING = {"mobility": {"speed": 20.0, "direction": 0.6}}
JITTER = {"mobility": {"speed": 5.0, "direction": 2.0, "jitter_std": 15.0}}
STARTS = {1: "center", 3: [[500, 500], [500, 500], [550, 450]], 4: [[500, 500]]}


def world(k: int, motion: dict | None = None, **extra) -> CoverageParallelEnv:
    users = dict(CLUSTERS["users"], **(motion or {}))
    scn = point_scenario(
        users=users,
        uavs={"count": k, "start": STARTS.get(k, "center"), "slots": 12},
        observation={"mode": "demand"},
        **extra,
    )
    return CoverageParallelEnv(scn)


def brute_counts(env: CoverageParallelEnv) -> tuple[np.ndarray, np.ndarray]:
    """(team-wide (G,), per UAV with teammates' claims left out (K, G)) counts on the (n+1)² grid,
    G = (n+1)², by looping over users and nodes with the coverage definition dist ≤ R at the
    users' next-slot positions (slot T at the end), covered users left out."""
    w = env.world
    lat, radius = env.lattice, env.radius
    s = min(w.t + 1, w.slots)
    xy = w.xy0.copy()
    if w.velocity is not None:
        xy = xy + s * w.velocity
    if w.jitter_cum is not None:
        xy = xy + w.jitter_cum[s]
    n1 = lat.n + 1
    covered = [bool(w.tally.covered >> u & 1) for u in range(w.n_users)]

    def within(hx: int, hy: int, u: int) -> bool:
        dx, dy = hx * lat.half - xy[u, 0], hy * lat.half - xy[u, 1]
        return dx * dx + dy * dy <= radius * radius

    team = np.zeros(n1 * n1, dtype=np.int64)
    for hx in range(n1):
        for hy in range(n1):
            team[hx * n1 + hy] = sum(
                1 for u in range(w.n_users) if not covered[u] and within(hx, hy, u)
            )
    k = w.n_uavs
    owner = {}
    for u in range(w.n_users):
        if not covered[u]:
            hit = [j for j, (hx, hy) in enumerate(w.pos) if within(hx, hy, u)]
            if hit:
                owner[u] = min(hit)
    own = np.repeat(team[None], k, axis=0)
    for i in range(k):
        for u, o in owner.items():
            if o != i:
                for hx in range(n1):
                    for hy in range(n1):
                        own[i, hx * n1 + hy] -= within(hx, hy, u)
    return team, own


def brute_vector(env: CoverageParallelEnv, team: np.ndarray, own: np.ndarray) -> np.ndarray:
    """The whole (K, F) observation, entry by entry, from the brute-force counts."""
    w, n = env.world, env.lattice.n
    n1, b = n + 1, n_blocks(n)
    lay = demand_layout(n)
    out = np.zeros((w.n_uavs, lay["team_rank"].stop), dtype=np.float32)

    def inside(hx: int, hy: int) -> bool:
        return 0 <= hx <= n and 0 <= hy <= n

    for i, (px, py) in enumerate(w.pos):
        cell = 0
        for a in range(-WINDOW, WINDOW + 1):
            for c in range(-WINDOW, WINDOW + 1):
                hx, hy = px + a, py + c
                if inside(hx, hy):
                    q = hx * n1 + hy
                    others = sum(1 for j, xy in enumerate(w.pos) if j != i and xy == (hx, hy))
                    out[i, lay["demand_window"].start + cell] = min(own[i, q], 100) * 0.1
                    out[i, lay["team_window"].start + cell] = min(others, 4)
                    out[i, lay["inside_window"].start + cell] = 1.0
                    out[i, lay["visited_window"].start + cell] = float(q in w.visited)
                cell += 1
        for bi in range(b):
            for bj in range(b):
                cx, cy = px + BLOCK * (bi - b // 2), py + BLOCK * (bj - b // 2)
                vals, mates = [0], 0
                for a in range(-(BLOCK // 2), BLOCK // 2 + 1):
                    for c in range(-(BLOCK // 2), BLOCK // 2 + 1):
                        hx, hy = cx + a, cy + c
                        if inside(hx, hy):
                            vals.append(min(int(team[hx * n1 + hy]), 100))
                            o = sum(1 for j, xy in enumerate(w.pos) if j != i and xy == (hx, hy))
                            mates += min(o, 4)
                g = bi * b + bj
                out[i, lay["demand_block_sum"].start + g] = sum(vals) * 0.1
                out[i, lay["demand_block_max"].start + g] = max(vals) * 0.1
                out[i, lay["team_block_sum"].start + g] = mates
        left = w.slots - w.t
        scale = env.lattice.half / env.lattice.side
        out[i, lay["scalars"]] = (
            left / w.slots,
            min(left, 100) / 100,
            px * scale,
            py * scale,
            1.0 - w.tally.covered.bit_count() / w.n_users,
            min(int(team.max()), 100) * 0.1,
        )
        lower = sum(1 for j in range(i) if w.pos[j] == (px, py))
        out[i, lay["team_rank"].start] = min(lower, 4) / 4
    return out


def check(env: CoverageParallelEnv, obs: dict[str, np.ndarray]) -> None:
    mode = env.obs_mode
    team, own = brute_counts(env)
    np.testing.assert_array_equal(mode.team_counts(env.world), team)
    np.testing.assert_array_equal(mode.window_counts(env.world), own)
    got = np.stack([obs[a] for a in env.possible_agents])
    np.testing.assert_array_equal(got, brute_vector(env, team, own))


@pytest.mark.parametrize(
    ("k", "motion", "strategy"),
    [
        (1, None, "static"),
        (3, None, "static"),
        (1, MOVING, "intervals"),
        (3, MOVING, "intervals"),
        (1, JITTER, "scatter"),
        (3, JITTER, "scatter"),
    ],
)
def test_vector_equals_brute_force(k, motion, strategy):
    env = world(k, motion)
    rng = np.random.default_rng(k)
    plan = [1, 1, 0, 8, 6, 6, 5, 2, 3]  # up onto the point clusters, then around
    for seed in (0, 1):
        obs, _ = env.reset(seed=seed)
        assert env.obs_mode._counter.strategy == strategy
        check(env, obs)
        t = 0
        while env.agents:
            acts = [plan[t % len(plan)]] + rng.integers(0, 9, size=k - 1).tolist()
            obs, *_ = env.step(dict(zip(env.agents, acts, strict=True)))
            check(env, obs)
            t += 1
    assert env.world.tally.covered  # the plan covered users: the counts were updated
    assert env.world.t == env.slots  # and the final observation (slot T) was checked


def test_teammates_claim_users():
    """Two UAVs on one node over a cluster: the lower index keeps the users, the other's window
    no longer shows them there; without exclusion both do."""
    scn = point_scenario(
        [(1.0, (500.0, 550.0))],
        uavs={"count": 2, "start": [[500, 500]], "slots": 5},
        observation={"mode": "demand"},
    )
    for exclude, expect in ((True, (1.0, 0.0)), (False, (1.0, 1.0))):
        env = CoverageParallelEnv(scn)
        env.obs_mode = DemandObservation(env.scenario, 2, env.lattice, exclude_teammates=exclude)
        obs, _ = env.reset(seed=0)
        centre = (2 * WINDOW + 1) ** 2 // 2  # the UAV's own node in its window
        lay = env.obs_mode.layout
        got = tuple(float(obs[a][lay["demand_window"]][centre]) for a in env.agents)
        assert got == expect  # 10 users / 10
        # the team-wide block figures are the same for both
        assert np.array_equal(
            obs["uav_0"][lay["demand_block_sum"]], obs["uav_1"][lay["demand_block_sum"]]
        )
        assert obs["uav_1"][lay["team_window"]][centre] == 1.0  # uav_0 is there


def test_counts_clip_and_stay_in_space():
    env = CoverageParallelEnv(
        point_scenario(
            [(1.0, (500.0, 550.0))], users={"count": 150}, observation={"mode": "demand"}
        )
    )
    obs, _ = env.reset(seed=0)
    o = obs["uav_0"]
    lay = env.obs_mode.layout
    assert o[lay["demand_window"]].max() == 10.0  # 150 users, clipped at 100
    assert o[lay["scalars"]][-1] == 10.0
    assert env.observation_space("uav_0").contains(o)


def test_many_uavs_on_one_node_clip_teammates():
    env = world(6)  # all six at the centre
    obs, _ = env.reset(seed=0)
    lay = env.obs_mode.layout
    centre = (2 * WINDOW + 1) ** 2 // 2
    o = obs["uav_0"]
    assert o[lay["team_window"]][centre] == 4.0  # five others, clipped
    assert o[lay["team_block_sum"]].sum() == 4.0
    check(env, obs)


def test_uavs_on_one_node_are_told_apart_by_their_rank():
    """Six UAVs started together see the same vector but for the rank: lower-indexed UAVs on
    their node, min(r, 4) / 4; a UAV that moves away is rank 0 on its own node."""
    env = world(6)
    obs, _ = env.reset(seed=0)
    rank = env.obs_mode.layout["team_rank"].start
    assert [float(obs[a][rank]) for a in env.agents] == [0.0, 0.25, 0.5, 0.75, 1.0, 1.0]
    first = obs["uav_1"].copy()
    first[rank] = obs["uav_2"][rank]
    assert np.array_equal(first, obs["uav_2"])  # nothing else differs (both see uav_0's claims)
    obs, *_ = env.step({a: (1 if a == "uav_1" else 0) for a in env.agents})
    assert [float(obs[a][rank]) for a in env.agents] == [0.0, 0.0, 0.25, 0.5, 0.75, 1.0]
    check(env, obs)
    one = world(1)
    obs, _ = one.reset(seed=0)
    assert obs["uav_0"][rank] == 0.0


def test_space_independent_of_team_slots_users():
    spaces = []
    for k, slots, users in ((1, 67, 100), (4, 20, 50), (7, 33, 150)):
        env = uavmulti.parallel_env(
            "multi/k8_four_uavs", n_uavs=k, obs="demand", slots=slots, n_users=users
        )
        space = env.observation_space("uav_0")
        assert all(env.observation_space(a) is space for a in env.possible_agents)
        spaces.append(space)
    assert spaces[0].shape == (734,) and spaces[0].dtype == np.float32
    for s in spaces[1:]:
        assert s.shape == spaces[0].shape
        assert np.array_equal(s.low, spaces[0].low) and np.array_equal(s.high, spaces[0].high)
    small = point_scenario(area={"cells_per_side": 6}, observation={"mode": "demand"})
    other = CoverageParallelEnv(small)
    assert other.observation_space("uav_0").shape == (4 * 121 + 3 * 25 + 6 + 1,)  # n = 12: B = 5


@pytest.mark.parametrize("scenario", ["paper/mobile_k4", "multi/k8_four_uavs"])
def test_arrays_read_only_fresh_in_space(scenario):
    env = uavmulti.parallel_env(scenario, obs="demand")
    space = env.observation_space("uav_0")
    rng = np.random.default_rng(0)
    kept = []
    for ep in range(2):
        obs, _ = env.reset(seed=ep)
        while True:
            for o in obs.values():
                assert o.dtype == np.float32 and space.contains(o)
                assert not o.flags.writeable
                with pytest.raises(ValueError):
                    o[0] = 1.0
            kept.append([(o, o.copy()) for o in obs.values()])
            if not env.agents:
                break
            obs, *_ = env.step({a: int(rng.integers(9)) for a in env.agents})
    for row in kept:
        for o, c in row:
            assert np.array_equal(o, c)


def test_registered_and_deterministic_copy():
    assert OBSERVATION_MODES["demand"] is DemandObservation
    env = uavmulti.parallel_env("paper/mobile_k4", obs="demand")
    env.reset(seed=3)
    for _ in range(5):
        env.step({"uav_0": 1})
    twin = copy.deepcopy(env)
    for a in (3, 3, 2, 0, 1):
        o1, *_ = env.step({"uav_0": a})
        o2, *_ = twin.step({"uav_0": a})
        assert np.array_equal(o1["uav_0"], o2["uav_0"])


@pytest.mark.parametrize("k", [1, 3])
def test_pettingzoo_parallel_api(k):
    parallel_api_test(
        uavmulti.parallel_env("multi/k8_four_uavs", n_uavs=k, obs="demand"), num_cycles=30
    )


@pytest.mark.parametrize("mode", ["demand", "demand_pyramid"])
def test_the_inside_window_marks_no_fly_nodes_as_outside(mode):
    """With a zone east of the start, the inside window is 0 exactly on the window's nodes that
    lie outside the area or inside the zone (brute force), the rest of the vector unchanged; the
    same scenario without the zone has the plain inside window."""
    from uavmulti.envs.demand_grid import index_tables, inside_table
    from uavmulti.envs.demand_pyramid import pyramid_layout

    zone = [[575, 425], [725, 425], [725, 575], [575, 575]]  # half cells 11.5..14.5, 8.5..11.5
    obs_sections = {"observation": {"mode": mode}, "uavs": {"start": [[500, 500]]}}
    plain = CoverageParallelEnv(point_scenario(**obs_sections))
    zoned = CoverageParallelEnv(point_scenario(area={"no_fly": [zone]}, **obs_sections))
    n = zoned.lattice.n
    blocked = set(zoned.scenario.no_fly_nodes)
    assert blocked == {q for q in range(21 * 21) if 12 <= q // 21 <= 14 and 9 <= q % 21 <= 11}
    lay = demand_layout(n) if mode == "demand" else pyramid_layout()
    a, b = lay["inside_window"].start, lay["inside_window"].stop
    for seed in (0, 1):
        o_plain, _ = plain.reset(seed=seed)
        o_zoned, _ = zoned.reset(seed=seed)
        v_plain, v_zoned = o_plain["uav_0"], o_zoned["uav_0"]
        want = []
        for dx in range(-WINDOW, WINDOW + 1):
            for dy in range(-WINDOW, WINDOW + 1):
                hx, hy = 10 + dx, 10 + dy
                on_grid = 0 <= hx <= n and 0 <= hy <= n
                want.append(float(on_grid and hx * (n + 1) + hy not in blocked))
        assert v_zoned[a:b].tolist() == want
        assert v_plain[a:b].tolist() == [1.0] * len(want)  # the centre: all inside
        assert np.array_equal(np.delete(v_zoned, range(a, b)), np.delete(v_plain, range(a, b)))
    assert inside_table(n) is index_tables(n)[1]  # without zones: the very same table
