"""The ``demand`` observation with altitude levels against a brute-force count: each UAV's map at
its own level, teammates' claims at theirs, the altitude parts; users on straight lines, a random
walk, tracks (random waypoint, Gauss–Markov) and a random line of sight per user and slot."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
import yaml
from conftest import _merge

from uavmulti.channel import los_distance
from uavmulti.envs.coverage import CoverageParallelEnv
from uavmulti.envs.demand import demand_layout
from uavmulti.envs.demand_grid import BLOCK, WINDOW, n_blocks
from uavmulti.scenario.raycast import line_of_sight
from uavmulti.scenario.schema import build_scenario

LEVELS = [60, 100, 140]
A2G = {"model": "a2g", "environment": "urban", "max_path_loss_db": 90}
WAYPOINT = {"model": "random_waypoint", "speed": [5.0, 15.0], "pause": [0, 2]}
GAUSS = {"model": "gauss_markov", "alpha": 0.7, "speed": 8.0, "direction": 0.5}

DEMAND_USERS = {
    "count": 60,
    "clusters": [
        {"weight": 0.3, "mean": [500, 650], "variance": 0},
        {"weight": 0.2, "mean": [525, 400], "variance": 0},
        {"weight": 0.3, "mean": [300, 250], "std": 40},
        {"weight": 0.2, "mean": [820, 780], "std": 70},
    ],
}


def demand_world(k: int, **variant: Any) -> CoverageParallelEnv:
    data = {
        "name": "test/radio_demand",
        "coverage": dict(A2G, los=variant.pop("los", "mean")),
        "users": dict(DEMAND_USERS, **variant.pop("users", {})),
        "uavs": {
            "count": k,
            "altitudes": LEVELS,
            "altitude": 100,
            "slots": 10,
            "start": [[500, 500], [500, 500], [550, 450]][:k] if k > 1 else "center",
        },
        "observation": {"mode": "demand"},
    }
    return CoverageParallelEnv(build_scenario(_merge(data, variant), "test/radio_demand"))


def radius_table(env: CoverageParallelEnv, s: int) -> np.ndarray:
    """(levels, N) each user's coverage radius in slot s: the level's mean radius, or with a
    random line of sight max(R_NLoS, min(R_LoS, los_distance(u, h))) from the channel."""
    scn, w = env.scenario, env.world
    if scn.los_radii is None:
        return np.repeat(np.array(scn.radii)[:, None], w.n_users, axis=1)
    rows = []
    for lv, h in enumerate(scn.altitude_levels):
        r_los, r_nlos = scn.los_radii[lv]
        d = np.asarray(los_distance(w.los_u[s], h, scn.channel))
        rows.append(np.maximum(r_nlos, np.minimum(r_los, d)))
    return np.array(rows)


def within_table(env: CoverageParallelEnv, s: int) -> np.ndarray:
    """(L, G, N): whether a UAV at each level over each grid node covers each user in slot s,
    every pair tested: dist² ≤ r² with the user's radius of :func:`radius_table`, or among
    buildings r ≤ R_NLoS or (r ≤ R_LoS and no building blocks the link)."""
    scn, w, lat = env.scenario, env.world, env.lattice
    n1, half = lat.n + 1, lat.half
    xy = w.users_at(s)
    hx, hy = np.divmod(np.arange(n1 * n1), n1)
    dx = hx[:, None] * half - xy[None, :, 0]
    dy = hy[:, None] * half - xy[None, :, 1]
    d2 = dx * dx + dy * dy  # (G, N)
    if scn.buildings is None:
        r = radius_table(env, s)  # (L, N)
        return d2[None] <= (r * r)[:, None, :]
    grid = np.stack([hx, hy], axis=1) * half
    users = np.tile(xy, (len(grid), 1))
    out = []
    for (r_los, r_nlos), h in zip(scn.los_radii, scn.altitude_levels, strict=True):
        clear = line_of_sight(scn.buildings, users, np.repeat(grid, len(xy), 0), h)
        out.append((d2 <= r_nlos * r_nlos) | ((d2 <= r_los * r_los) & clear.reshape(d2.shape)))
    return np.array(out)


def brute_demand(env: CoverageParallelEnv) -> np.ndarray:
    """The whole (K, F) demand observation with levels, entry by entry: every (node, user) pair
    tested with dist² ≤ r² at the users' next-slot positions and the user's radius at each
    level; teammates' claims at their own levels."""
    w, lat = env.world, env.lattice
    n, half = lat.n, lat.half
    n1, b = n + 1, n_blocks(n)
    s = min(w.t + 1, w.slots)
    within = within_table(env, s)  # (L, G, N)
    alive = np.array([not (w.tally.covered >> u & 1) for u in range(w.n_users)])
    team = (within & alive).sum(axis=2)  # (L, G)
    k, levels = w.n_uavs, w.level
    node = [x * n1 + y for x, y in w.pos]
    owner = {}
    for u in np.flatnonzero(alive):
        hit = [j for j in range(k) if within[levels[j], node[j], u]]
        if hit:
            owner[u] = min(hit)
    alts = env.scenario.altitude_levels
    shown = len(alts) > 1  # the altitude parts exist with several levels only
    lay = demand_layout(n, levels=shown)
    out = np.zeros((k, max(v.stop for v in lay.values())), dtype=np.float32)
    frac = [h / max(alts) for h in alts]
    for i, (px, py) in enumerate(w.pos):
        lv = levels[i]
        own = team[lv].copy()
        for u, o in owner.items():
            if o != i:
                own -= within[lv, :, u]
        cell = 0
        for a in range(-WINDOW, WINDOW + 1):
            for c in range(-WINDOW, WINDOW + 1):
                qx, qy = px + a, py + c
                if 0 <= qx <= n and 0 <= qy <= n:
                    q = qx * n1 + qy
                    mates = [j for j in range(k) if j != i and w.pos[j] == (qx, qy)]
                    out[i, lay["demand_window"].start + cell] = min(own[q], 100) * 0.1
                    out[i, lay["team_window"].start + cell] = min(len(mates), 4)
                    out[i, lay["inside_window"].start + cell] = 1.0
                    out[i, lay["visited_window"].start + cell] = float(q in w.visited)
                    if shown:
                        out[i, lay["team_altitude_window"].start + cell] = max(
                            [frac[levels[j]] for j in mates], default=0.0
                        )
                cell += 1
        for bi in range(b):
            for bj in range(b):
                cx, cy = px + BLOCK * (bi - b // 2), py + BLOCK * (bj - b // 2)
                vals, mates = [0], 0
                for a in range(-(BLOCK // 2), BLOCK // 2 + 1):
                    for c in range(-(BLOCK // 2), BLOCK // 2 + 1):
                        qx, qy = cx + a, cy + c
                        if 0 <= qx <= n and 0 <= qy <= n:
                            vals.append(min(int(team[lv, qx * n1 + qy]), 100))
                            o = sum(1 for j in range(k) if j != i and w.pos[j] == (qx, qy))
                            mates += min(o, 4)
                g = bi * b + bj
                out[i, lay["demand_block_sum"].start + g] = sum(vals) * 0.1
                out[i, lay["demand_block_max"].start + g] = max(vals) * 0.1
                out[i, lay["team_block_sum"].start + g] = mates
        left = w.slots - w.t
        scale = half / lat.side
        out[i, lay["scalars"]] = (
            left / w.slots,
            min(left, 100) / 100,
            px * scale,
            py * scale,
            1.0 - w.tally.covered.bit_count() / w.n_users,
            min(int(team[lv].max()), 100) * 0.1,
        )
        lower = sum(1 for j in range(i) if w.pos[j] == w.pos[i])
        out[i, lay["team_rank"].start] = min(lower, 4) / 4
        if not shown:
            continue
        up = min(int(team[lv + 1, node[i]]), 100) * 0.1 if lv + 1 < len(alts) else 0.0
        down = min(int(team[lv - 1, node[i]]), 100) * 0.1 if lv > 0 else 0.0
        out[i, lay["altitude_scalars"]] = (frac[lv], up, down)
    return out


@pytest.mark.parametrize(
    ("k", "variant", "strategy"),
    [
        (1, {}, "static"),
        (3, {}, "static"),
        (3, {"users": {"mobility": {"speed": 20.0, "direction": 0.6}}}, "intervals"),
        (2, {"users": {"mobility": {"speed": 5.0, "jitter_std": 15.0}}}, "scatter"),
        (1, {"users": {"mobility": WAYPOINT}}, "bitsets"),
        (3, {"users": {"mobility": GAUSS}}, "bitsets"),
        (1, {"los": "random"}, "bitsets"),
        (3, {"los": "random", "users": {"mobility": WAYPOINT}}, "bitsets"),
        (3, {"los": "random", "uavs": {"altitudes": None}}, "bitsets"),  # one altitude
        (2, {"uavs": {"altitudes": None}, "users": {"mobility": WAYPOINT}}, "bitsets"),
    ],
)
def test_demand_with_levels_equals_brute_force(k, variant, strategy):
    check_demand(demand_world(k, **variant), k, strategy)


@pytest.mark.slow
@pytest.mark.parametrize(("k", "mobility"), [(2, None), (2, WAYPOINT)])
def test_demand_among_buildings_equals_brute_force(tmp_path, k, mobility):
    blocks = [
        {"footprint": [[420, 560], [480, 560], [480, 640], [420, 640]], "height": 80},
        {"footprint": [[540, 380], [600, 380], [600, 470], [540, 470]], "height": 120},
        {"footprint": [[250, 300], [350, 300], [300, 200]], "height": 150},
    ]
    path = tmp_path / "map.yaml"
    path.write_text(yaml.safe_dump({"buildings": blocks}), encoding="utf-8")
    users = {"count": 30} if mobility is None else {"count": 30, "mobility": mobility}
    env = demand_world(k, area={"buildings": {"file": str(path)}}, users=users)
    check_demand(env, k, "bitsets")


def check_demand(env: CoverageParallelEnv, k: int, strategy: str) -> None:
    """The observation equals :func:`brute_demand` after reset and every step of two episodes
    (seeds 0 and 1), with the counters keeping their counts by ``strategy``."""
    rng = np.random.default_rng(k)
    n_act = env.action_space("uav_0").n
    plan = [9, 1, 10, 10, 8, 9, 6, 9, 5, 3]  # climbs and descents among moves
    if n_act == 9:
        plan = [1, 1, 0, 8, 6, 6, 5, 2, 3]
    for seed in (0, 1):
        obs, _ = env.reset(seed=seed)
        assert {c.strategy for c in env.obs_mode._counters} == {strategy}
        got = np.stack(list(obs.values()))
        np.testing.assert_array_equal(got, brute_demand(env))
        t = 0
        while env.agents:
            acts = [plan[t % len(plan)], *rng.integers(0, n_act, size=k - 1).tolist()]
            obs, *_ = env.step(dict(zip(env.agents, acts, strict=True)))
            got = np.stack(list(obs.values()))
            np.testing.assert_array_equal(got, brute_demand(env))
            t += 1
        if n_act == 11:
            assert len(set(map(tuple, env.world.levels_trajectory))) > 1  # the levels changed
    assert env.world.tally.covered
