"""The ``demand_pyramid`` observation: one shape on every bundled world, its block queries by hand
and against brute force, the whole vector against a node-by-node rebuild, bounds, determinism and
the PettingZoo API."""

from __future__ import annotations

import copy

import numpy as np
import pytest
from conftest import point_scenario
from hypothesis import given
from hypothesis import strategies as st
from numpy.lib.stride_tricks import sliding_window_view
from pettingzoo.test import parallel_api_test

import uavmulti
from uavmulti.envs.coverage import CoverageParallelEnv
from uavmulti.envs.demand_grid import WINDOW
from uavmulti.envs.demand_pyramid import (
    EDGE,
    GRID,
    LEVELS,
    DemandPyramidObservation,
    block_edges,
    block_queries,
    integral_image,
    pyramid_layout,
    sparse_table,
)
from uavmulti.envs.observations import OBSERVATION_MODES
from uavmulti.lattice import MOVES
from uavmulti.scenario import bundled_families, bundled_scenarios, load_scenario

MODE = "demand_pyramid"
F = 1033


def with_mode(name: str):
    return load_scenario(name).replace(obs=MODE)


def queries(grid: np.ndarray, hx: list[int], hy: list[int]):
    return block_queries(
        integral_image(grid), sparse_table(grid), np.array(hx, dtype=np.int64), np.array(hy)
    )


def test_layout_and_reach():
    lay = pyramid_layout()
    assert max(v.stop for v in lay.values()) == F
    assert lay["pyramid_sum"] == slice(605, 705) and lay["team_rank"] == slice(1016, 1017)
    assert lay["rank_bits"] == slice(1018, 1023) and lay["node_team"] == slice(1023, 1024)
    assert lay["last_move"] == slice(1024, 1033)
    lo, hi = block_edges()
    # every level's blocks tile one run of nodes centred on the UAV's node
    assert (lo[:, 1:] == hi[:, :-1]).all() and (lo[:, 0] == -(hi[:, -1] - 1)).all()
    assert lo[0].tolist() == [-12, -7, -2, 3, 8]
    # the top level sees the whole of a 6 km world in 100 m cells (121 nodes) from any node
    assert -lo[-1, 0] >= 120 and hi[-1, -1] - 1 >= 120


def test_block_queries_by_hand():
    g = (5 * np.arange(5)[:, None] + np.arange(5)[None, :]).astype(np.uint8)  # g[x, y] = 5x + y
    sums, mx, nodes = queries(g, [0, 2], [0, 2])
    # UAV at (0, 0), level 0 (5-node blocks): the middle block holds x, y ∈ 0..2
    assert sums[0, 0, 2, 2] == 54 and mx[0, 0, 2, 2] == 12 and nodes[0, 0, 2, 2] == 9
    # the block east of it: x ∈ 3..4 (3..7 clipped), y ∈ 0..2: 5·(3+4)·3 + (0+1+2)·2
    assert sums[0, 0, 3, 2] == 111 and mx[0, 0, 3, 2] == 22 and nodes[0, 0, 3, 2] == 6
    # west of it: x ∈ −7..−3, outside the grid
    assert sums[0, 0, 1, 2] == 0 and mx[0, 0, 1, 2] == 0 and nodes[0, 0, 1, 2] == 0
    # level 1 (15-node blocks): the middle block holds the whole grid, from either node
    assert sums[0, 1, 2, 2] == sums[1, 1, 2, 2] == 300 and mx[1, 1, 2, 2] == 24
    # UAV at (2, 2): its level-0 middle block is the whole grid too; its neighbours are empty
    assert sums[1, 0, 2, 2] == 300 and nodes[1, 0].sum() == 25


@given(
    side=st.integers(1, 30),
    seed=st.integers(0, 2**32 - 1),
    k=st.integers(1, 4),
)
def test_block_queries_equal_brute_force(side, seed, k):
    rng = np.random.default_rng(seed)
    g = rng.integers(0, 101, size=(side, side)).astype(np.uint8)
    g[rng.random((side, side)) < 0.5] = 0
    hx, hy = rng.integers(0, side, k).tolist(), rng.integers(0, side, k).tolist()
    sums, mx, nodes = queries(g, hx, hy)
    lo, hi = block_edges()
    for i in range(k):
        for lv in range(LEVELS):
            for a in range(GRID):
                for b in range(GRID):
                    vals = [
                        int(g[x, y])
                        for x in range(hx[i] + lo[lv, a], hx[i] + hi[lv, a])
                        for y in range(hy[i] + lo[lv, b], hy[i] + hi[lv, b])
                        if 0 <= x < side and 0 <= y < side
                    ]
                    assert sums[i, lv, a, b] == sum(vals)
                    assert mx[i, lv, a, b] == max(vals, default=0)
                    assert nodes[i, lv, a, b] == len(vals)


@given(side=st.integers(1, 40), seed=st.integers(0, 2**32 - 1))
def test_sparse_table_equals_brute_force_where_it_fits(side, seed):
    """Every entry that fits is the maximum of its square; the entries an empty range reads
    are 0; a table filled again for another grid is that grid's."""
    rng = np.random.default_rng(seed)
    grids = rng.integers(0, 101, size=(2, side, side)).astype(np.uint8)
    table = sparse_table(grids[0])
    for g in grids:
        table = sparse_table(g, table)
        k = table.shape[0] - 1
        for b in range(k + 1):
            for a in range(k + 1):
                if (1 << a) > side or (1 << b) > side:
                    continue  # no square of that size fits
                # every window of 2^a × 2^b nodes that fits, at its first node
                want = sliding_window_view(g, (1 << a, 1 << b)).max(axis=(2, 3))
                fits = table[b, a, : side - (1 << a) + 1, : side - (1 << b) + 1]
                np.testing.assert_array_equal(fits, want, err_msg=f"b={b}, a={a}")
        assert not table[:, k, side - 1, :].any() and not table[k, :, :, side - 1].any()


def brute_vector(env: CoverageParallelEnv) -> np.ndarray:
    """The (K, F) observation node by node from the mode's counts (which test_demand checks
    against brute force)."""
    w, n = env.world, env.lattice.n
    mode = env.obs_mode
    levels = w.level if mode._alt is not None else [0] * w.n_uavs
    own = mode.window_counts(w)
    lay = pyramid_layout()
    lo, hi = block_edges()
    out = np.zeros((w.n_uavs, F), dtype=np.float32)

    def inside(hx: int, hy: int) -> bool:
        return 0 <= hx <= n and 0 <= hy <= n

    def others(i: int, hx: int, hy: int) -> int:
        return sum(1 for j, xy in enumerate(w.pos) if j != i and xy == (hx, hy))

    for i, (px, py) in enumerate(w.pos):
        team = mode.team_counts(w, levels[i])
        cell = 0
        for a in range(-WINDOW, WINDOW + 1):
            for c in range(-WINDOW, WINDOW + 1):
                hx, hy = px + a, py + c
                if inside(hx, hy):
                    q = hx * (n + 1) + hy
                    out[i, lay["demand_window"].start + cell] = min(own[i, q], 100) * 0.1
                    out[i, lay["team_window"].start + cell] = min(others(i, hx, hy), 4)
                    out[i, lay["inside_window"].start + cell] = 1.0
                    out[i, lay["visited_window"].start + cell] = float(q in w.visited)
                cell += 1
        for lv in range(LEVELS):
            side = int(hi[lv, 0] - lo[lv, 0])
            for a in range(GRID):
                for b in range(GRID):
                    xs = range(max(px + lo[lv, a], 0), min(px + hi[lv, a], n + 1))
                    ys = range(max(py + lo[lv, b], 0), min(py + hi[lv, b], n + 1))
                    vals = [min(int(team[x * (n + 1) + y]), 100) for x in xs for y in ys]
                    mates = sum(
                        1 for j, (qx, qy) in enumerate(w.pos) if j != i and qx in xs and qy in ys
                    )
                    e = lv * GRID * GRID + a * GRID + b
                    out[i, lay["pyramid_sum"].start + e] = sum(vals) * (0.1 / 9**lv)
                    out[i, lay["pyramid_max"].start + e] = max(vals, default=0) * 0.1
                    out[i, lay["pyramid_team"].start + e] = min(mates, 8)
                    out[i, lay["pyramid_inside"].start + e] = len(vals) / side**2
        left = w.slots - w.t
        edges = [min(d, EDGE) / EDGE for d in (px, n - px, py, n - py)]
        out[i, lay["scalars"]] = [
            left / w.slots,
            min(left, 100) / 100,
            1.0 - w.tally.covered.bit_count() / w.n_users,
            min(int(team.max()), 100) * 0.1,
            *edges,
        ]
        lower = sum(1 for j in range(i) if w.pos[j] == (px, py))
        out[i, lay["team_rank"].start] = min(lower, 4) / 4
        if len(w.trajectory) > 1:
            qx, qy = w.trajectory[-2][i]
            move = MOVES.tolist().index([px - qx, py - qy])
            out[i, lay["last_move"].start + move] = 1.0
        if w.n_uavs > 1:
            out[i, lay["rank_fine"].start] = min(lower, 31) / 31
            for bit in range(5):
                out[i, lay["rank_bits"].start + bit] = (min(lower, 31) >> bit) & 1
            out[i, lay["node_team"].start] = min(others(i, px, py), 31) / 31
    return out


PARTS = [k for k in pyramid_layout() if k not in ("team_altitude_window", "altitude_scalars")]


def check(env: CoverageParallelEnv, obs: dict[str, np.ndarray]) -> None:
    got = np.stack([obs[a] for a in env.agents or env.possible_agents[: env.n_uavs]])
    want = brute_vector(env)
    lay = pyramid_layout()
    for part in PARTS:
        np.testing.assert_array_equal(got[:, lay[part]], want[:, lay[part]], err_msg=part)
    if env.obs_mode._alt is None:
        assert not got[:, lay["team_altitude_window"]].any()
        assert not got[:, lay["altitude_scalars"]].any()


@pytest.mark.parametrize(
    ("k", "start"),
    [
        (1, "center"),
        (3, [[500, 500], [500, 500], [550, 450]]),
        (5, [[500, 500], [0, 0], [1000, 1000], [500, 500], [0, 1000]]),
    ],
)
def test_vector_equals_brute_force_on_a_hand_world(k, start):
    clusters = [(0.5, (500.0, 600.0)), (0.3, (150.0, 850.0)), (0.2, (950.0, 50.0))]
    scn = point_scenario(
        clusters,
        users={"count": 40},
        uavs={"count": k, "start": start, "slots": 10},
        observation={"mode": MODE},
    )
    env = CoverageParallelEnv(scn)
    rng = np.random.default_rng(k)
    plan = [1, 1, 0, 8, 6, 6, 5, 2, 3]  # uav_0 goes up onto the cluster at (500, 600), then around
    covered = []
    for seed in (0, 1):  # a second episode: nothing kept from the first
        obs, _ = env.reset(seed=seed)
        check(env, obs)
        t = 0
        while env.agents:
            acts = [plan[t % len(plan)]] + rng.integers(0, 9, size=k - 1).tolist()
            obs, *_ = env.step(dict(zip(env.agents, acts, strict=True)))
            check(env, obs)
            t += 1
        covered.append(env.world.tally.covered)
    assert all(covered)  # users were covered in each episode: the maps changed on the way


@pytest.mark.parametrize("name", ["city/corners_4km_k8", "radio/urban_levels"])
def test_vector_equals_brute_force_on_bundled_worlds(name):
    env = CoverageParallelEnv(with_mode(name).replace(slots=4))
    rng = np.random.default_rng(0)
    obs, _ = env.reset(seed=1)
    check(env, obs)
    while env.agents:
        obs, *_ = env.step({a: int(rng.integers(9)) for a in env.agents})
        check(env, obs)


def test_one_space_over_every_bundled_scenario_and_family():
    names = bundled_scenarios() + bundled_families()
    assert any(n.startswith("city/") for n in names) and "families/city" in names
    spaces: dict[bool, list] = {False: [], True: []}  # without and with uavs.energy
    for name in names:
        env = CoverageParallelEnv(with_mode(name))
        energy = env.scenario.uavs.energy is not None
        spaces[energy].append((name, env.observation_space(env.possible_agents[0])))
    for energy, found in spaces.items():  # the battery entry is the one more with energy
        if not found:
            continue
        first = found[0][1]
        assert first.shape == (F + energy,) and first.dtype == np.float32
        for name, space in found:
            assert space == first, name
    assert spaces[False]


def test_space_independent_of_team_slots_users_and_lattice():
    spaces = []
    for cells, k, slots, users in ((10, 1, 67, 100), (6, 4, 20, 50), (30, 7, 33, 150)):
        scn = point_scenario(
            area={"side": 100.0 * cells, "cells_per_side": cells},
            users={"count": users},
            uavs={"count": k, "slots": slots},
            observation={"mode": MODE},
        )
        env = CoverageParallelEnv(scn)
        space = env.observation_space("uav_0")
        assert all(env.observation_space(a) is space for a in env.possible_agents)
        spaces.append(space)
    assert all(s == spaces[0] and s.shape == (F,) for s in spaces)


@pytest.mark.parametrize("name", ["paper/mobile_k4", "multi/k8_four_uavs", "radio/urban_levels"])
def test_arrays_read_only_fresh_in_space(name):
    env = CoverageParallelEnv(with_mode(name).replace(slots=12))
    space = env.observation_space("uav_0")
    rng = np.random.default_rng(0)
    kept = []
    obs, _ = env.reset(seed=0)
    while True:
        for o in obs.values():
            assert o.dtype == np.float32 and space.contains(o)
            assert not o.flags.writeable
        kept.append([(o, o.copy()) for o in obs.values()])
        if not env.agents:
            break
        obs, *_ = env.step({a: int(rng.integers(9)) for a in env.agents})
    for row in kept:
        for o, c in row:
            assert np.array_equal(o, c)


def test_registered_and_deterministic():
    assert OBSERVATION_MODES[MODE] is DemandPyramidObservation
    env = uavmulti.parallel_env("multi/k8_four_uavs", obs=MODE)
    acts = np.random.default_rng(2).integers(0, 9, size=(30, env.n_uavs))

    def play(e):
        out = [e.reset(seed=5)[0]]
        for row in acts:
            if not e.agents:
                break
            out.append(e.step(dict(zip(e.agents, row.tolist(), strict=True)))[0])
        return out

    first = play(env)
    again = play(uavmulti.parallel_env("multi/k8_four_uavs", obs=MODE))
    for a, b in zip(first, again, strict=True):
        assert all(np.array_equal(a[k], b[k]) for k in a)
    env.reset(seed=3)
    env.step({a: 1 for a in env.agents})
    twin = copy.deepcopy(env)
    for x in (3, 2, 0, 1):
        o1 = env.step({a: x for a in env.agents})[0]
        o2 = twin.step({a: x for a in twin.agents})[0]
        assert all(np.array_equal(o1[k], o2[k]) for k in o1)


def test_family_with_drawn_lattices_keeps_one_space():
    env = CoverageParallelEnv(with_mode("families/city"))
    space = env.observation_space(env.possible_agents[0])
    sides = set()
    for seed in range(3):
        obs, _ = env.reset(seed=seed)
        sides.add(env.lattice.cells)
        assert all(space.contains(o) for o in obs.values())
    assert len(sides) > 1


@pytest.mark.parametrize("name", ["city/downtown_5km_k16", "paper/large_var_k4"])
def test_pettingzoo_parallel_api(name):
    env = CoverageParallelEnv(with_mode(name).replace(slots=12))
    parallel_api_test(env, num_cycles=14)


def test_rank_tells_up_to_32_uavs_on_one_node_apart():
    """34 UAVs started on one node: ``demand``'s rank (capped at 4) leaves 30 of them one
    vector; the finer rank and its bits tell the first 32 apart (ranks 31, 32, 33 clip to 31)."""
    scn = point_scenario(
        [(1.0, (500.0, 500.0))],
        users={"count": 20},
        uavs={"count": 34, "start": "center", "slots": 3},
        observation={"mode": MODE},
    )
    env = CoverageParallelEnv(scn)
    obs, _ = env.reset(seed=0)
    check(env, obs)
    lay = pyramid_layout()
    got = np.stack([obs[a] for a in env.agents])
    ranks = np.minimum(np.arange(34), 31)
    bits = got[:, lay["rank_bits"]].astype(np.int64)
    assert (bits @ (1 << np.arange(5)) == ranks).all()
    np.testing.assert_array_equal(got[:, lay["rank_fine"].start], (ranks / 31).astype(np.float32))
    assert (got[:, lay["node_team"].start] == 1.0).all()  # 33 others, clipped at 31
    assert len({row.tobytes() for row in got}) == 32
    assert len({row.tobytes() for row in got[:, : lay["team_rank"].stop]}) == 5
    assert not got[:, lay["last_move"]].any()  # no move before the first slot
    # one slot in which UAVs 0-9 move east and the others stay: two nodes, ranks from 0 on each
    obs, *_ = env.step({a: (3 if i < 10 else 0) for i, a in enumerate(env.agents)})
    check(env, obs)
    got = np.stack([obs[a] for a in env.agents])
    ranks = np.concatenate([np.arange(10), np.minimum(np.arange(24), 31)])
    np.testing.assert_array_equal(got[:, lay["rank_fine"].start], (ranks / 31).astype(np.float32))
    moves = got[:, lay["last_move"]]
    assert (moves.sum(axis=1) == 1).all()
    assert (moves[:10, 3] == 1).all() and (moves[10:, 0] == 1).all()  # E, then stay
