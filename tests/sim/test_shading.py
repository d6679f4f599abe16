"""Coverage among buildings (:mod:`uavmulti.sim.shading`): every path of the episode's coverage
(the per-episode tables, a few nodes, per-slot tables for moving users, off-grid points, the SINR
line of sight) equals the definition tested pair by pair against every building; the scenario's
a2g rule (LoS users get the LoS loss, blocked ones the NLoS loss); no buildings: the LoS disk;
greedy and the demand observation see the same coverage."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from uavmulti.channel import path_loss_db
from uavmulti.envs.coverage import CoverageParallelEnv
from uavmulti.lattice import Lattice
from uavmulti.policies import make_policy
from uavmulti.scenario import Scenario
from uavmulti.scenario.raycast import Footprints, line_of_sight
from uavmulti.scenario.schema import build_scenario
from uavmulti.sim.bitsets import bits_of
from uavmulti.sim.shading import ShadeLevel
from uavmulti.sim.step import WorldRules
from uavmulti.sim.tables import coverage_table

BLOCKS = [
    {"footprint": [[110, 110], [190, 110], [190, 190], [110, 190]], "height": 40},
    {
        "footprint": [[210, 110], [290, 110], [290, 170], [250, 170], [250, 190], [210, 190]],
        "height": 90,
    },
    {"footprint": [[110, 210], [190, 210], [150, 290]], "height": 15},
    {"footprint": [[230, 230], [270, 230], [270, 270], [230, 270]], "height": 150},
]


def world(tmp_path: Path, blocks: Any = BLOCKS, coverage: Any = None, **over: Any) -> Scenario:
    """A 400 m area of 4 × 4 cells, dense urban at 92 dB (R_LoS ≈ 170 m, R_NLoS ≈ 20 m at 60 m),
    users around the centre, the buildings ``blocks``."""
    path = tmp_path / "map.yaml"
    path.write_text(yaml.safe_dump({"buildings": json.loads(json.dumps(blocks))}))
    data: dict[str, Any] = {
        "name": "test/shading",
        "area": {"side": 400, "cells_per_side": 4, "buildings": {"file": str(path)}},
        "coverage": {"model": "a2g", "environment": "dense_urban", "max_path_loss_db": 92},
        "uavs": {"altitudes": [20.0, 60.0, 120.0], "slots": 6, "start": [[0, 0]]},
        "users": {"count": 40, "clusters": [{"weight": 1.0, "mean": [200, 200], "std": 80}]},
        "observation": {},
    }
    if coverage is not None:
        data["coverage"] = coverage
    for key, value in over.items():
        section, name = key.split("__")
        data[section][name] = value
    return build_scenario(data, "test/shading")


def brute(scn: Scenario, users: np.ndarray, level: int, at: np.ndarray | None = None) -> list[int]:
    """The definition: user u covered from ground point p at the level when r ≤ R_NLoS, or
    r ≤ R_LoS and no building blocks the link (every building tested)."""
    lat = Lattice(scn.area.side, scn.area.cells_per_side)
    grid = lat.grid_h() * lat.half if at is None else at
    d = grid[:, None, :] - users
    d2 = d[..., 0] * d[..., 0] + d[..., 1] * d[..., 1]
    r_los, r_nlos = scn.los_radii[level]
    n = len(users)
    clear = line_of_sight(
        scn.buildings,
        np.tile(users, (len(grid), 1)),
        np.repeat(grid, n, 0),
        scn.altitude_levels[level],
    ).reshape(len(grid), n)
    return bits_of((d2 <= r_nlos * r_nlos) | ((d2 <= r_los * r_los) & clear))


def test_the_radii_are_those_of_the_los_and_nlos_losses(tmp_path):
    scn = world(tmp_path)
    ch = scn.channel
    for (r_los, r_nlos), h in zip(scn.los_radii, scn.altitude_levels, strict=True):
        assert path_loss_db(r_los, h, ch, "los") <= ch.threshold_db
        assert path_loss_db(np.nextafter(r_los, 1e9), h, ch, "los") > ch.threshold_db
        assert r_nlos == 0.0 or path_loss_db(r_nlos, h, ch, "nlos") <= ch.threshold_db
        assert r_nlos < r_los


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_stationary_tables_are_the_definition_at_every_level(tmp_path, seed):
    scn = world(tmp_path)
    rules = WorldRules.from_scenario(scn)
    w = rules.reset(np.random.default_rng(seed))
    for lv, cov in enumerate(w.coverages):
        assert cov.static and not cov.disk
        want = brute(scn, w.xy0, lv)
        assert cov.table == want
        assert cov.uncached().nodes(range(rules.lattice.n_nodes), 2) == want
        assert cov.nodes([3, 17, 40], 1) == [want[3], want[17], want[40]]
        off = np.array([[-50.0, 200.0], [450.0, 100.0]])  # outside the grid
        assert cov.points([(-1, 4), (9, 2)], 0) == brute(scn, w.xy0, lv, off)
    assert any(t.bit_count() for c in w.coverages for t in c.table)


def test_moving_users_are_covered_slot_by_slot_as_defined(tmp_path):
    mob = {"model": "random_waypoint", "speed": [20.0, 60.0], "pause": [0, 1]}
    scn = world(tmp_path, users__mobility=mob)
    rules = WorldRules.from_scenario(scn)
    w = rules.reset(np.random.default_rng(4))
    for lv, cov in enumerate(w.coverages):
        assert not cov.static
        for t in (0, 3, 6):
            want = brute(scn, w.users_at(t), lv)
            assert cov.nodes([5], t) == [want[5]]  # one node, then a few, then the table
            assert cov.nodes([7, 9, 11], t) == [want[7], want[9], want[11]]
            assert cov.slot_table(t) == want
            assert cov.uncached().nodes([5, 30], t) == [want[5], want[30]]


def test_drifting_users_among_buildings(tmp_path):
    scn = world(tmp_path, users__mobility={"speed": 10.0, "direction": 0.5})
    rules = WorldRules.from_scenario(scn)
    w = rules.reset(np.random.default_rng(1))
    cov = w.coverages[1]
    assert cov.events is None  # no straight-line intervals: per slot
    for t in (1, 5):
        want = brute(scn, w.users_at(t), 1)
        assert cov.nodes([12, 20], t) == [want[12], want[20]]


@settings(max_examples=25, deadline=None)
@given(
    st.lists(
        st.tuples(
            st.integers(0, 35),
            st.integers(0, 35),
            st.integers(1, 5),
            st.integers(1, 5),
            st.integers(2, 200),
        ),
        min_size=1,
        max_size=6,
    ),
    st.integers(0, 2**31),
)
def test_random_cities_match_the_definition(blocks, seed):
    fp = Footprints.of(
        [
            [
                (10 * x, 10 * y),
                (10 * (x + w), 10 * y),
                (10 * (x + w), 10 * (y + d)),
                (10 * x, 10 * (y + d)),
            ]
            for x, y, w, d, _ in blocks
        ],
        [float(h) for *_, h in blocks],
    )
    lat = Lattice(400.0, 4)
    shade = ShadeLevel(lat, fp, 60.0, 170.0, 20.0)
    users = np.random.default_rng(seed).uniform(0, 400, size=(30, 2))
    grid = lat.grid_h() * lat.half
    d = grid[:, None, :] - users
    d2 = d[..., 0] ** 2 + d[..., 1] ** 2
    clear = line_of_sight(fp, np.tile(users, (len(grid), 1)), np.repeat(grid, 30, 0), 60.0)
    want = bits_of((d2 <= 400.0) | ((d2 <= 170.0**2) & clear.reshape(len(grid), 30)))
    assert shade.table(users) == want
    assert shade.bits(grid[[0, 33, 80]], users) == [want[0], want[33], want[80]]


def test_without_buildings_the_table_is_the_los_disk():
    lat = Lattice(400.0, 4)
    users = np.random.default_rng(3).uniform(-20, 420, size=(50, 2))
    shade = ShadeLevel(lat, Footprints.of([], []), 60.0, 120.0, 30.0)
    assert shade.table(users) == coverage_table(lat, users, 120.0)
    # buildings too low to block anything (below the users' antennas) change nothing either
    low = Footprints.of([[(0, 0), (400, 0), (400, 400), (0, 400)]], [1.0])
    assert ShadeLevel(lat, low, 60.0, 120.0, 30.0).table(users) == coverage_table(lat, users, 120.0)


def test_users_indoors_are_covered_by_the_nlos_disk_alone(tmp_path):
    roof = [{"footprint": [[0, 0], [400, 0], [400, 400], [0, 400]], "height": 15}]
    scn = world(tmp_path, blocks=roof, uavs__start="center")  # the UAVs above the 15 m roof
    w = WorldRules.from_scenario(scn).reset(np.random.default_rng(0))
    lat = Lattice(400.0, 4)
    nlos = [r for _, r in scn.los_radii]
    assert nlos[0] > 0.0 and nlos[1] == nlos[2] == 0.0  # only the lowest level reaches in NLoS
    assert w.coverages[0].table == coverage_table(lat, w.xy0, nlos[0])
    assert any(w.coverages[0].table)
    assert not any(w.coverages[1].table) and not any(w.coverages[2].table)


def test_sinr_uses_the_buildings_line_of_sight(tmp_path):
    data = {
        "model": "sinr",
        "environment": "dense_urban",
        "tx_power_dbm": 20,
        "noise_dbm": -90,
        "bandwidth_hz": 1.0e6,
        "min_sinr_db": 0,
    }
    scn = world(tmp_path, coverage=data, uavs__count=2, uavs__start=[[0, 0], [400, 400]])
    env = CoverageParallelEnv(scn)
    env.reset(seed=0)
    shade = env.rules.shade
    w = env.world
    uav_xy = np.array([[100.0, 100.0], [300.0, 250.0]])
    got = shade.los(uav_xy, np.array([60.0, 120.0]), w.xy0)
    for k, h in enumerate((60.0, 120.0)):
        want = line_of_sight(scn.buildings, w.xy0, np.broadcast_to(uav_xy[k], w.xy0.shape), h)
        assert (got[k] == want).all()
    disk = [0, 0]
    for _ in range(6):
        before = w.t
        env.step({a: 4 for a in env.agents})
        if w.t == before:
            break
        for k in range(2):
            node = w.nodes[k]
            disk[k] = w.coverages[w.level[k]].nodes([node], w.t)[0]
            assert w.last_cov[k] & ~disk[k] == 0  # SINR-covered ⊆ the buildings' SNR coverage


def test_greedy_sees_the_buildings(tmp_path):
    """Greedy's episode: every slot's covered sets are the definition at the UAVs' hover points
    and levels, and greedy covers more than a random walk does on the same draws."""
    scn = world(tmp_path, uavs__count=2, uavs__start=[[0, 0]])
    env = CoverageParallelEnv(scn)
    for name in ("greedy", "random"):
        policy = make_policy(name)
        obs, _ = env.reset(seed=5)
        policy.reset(env, 5)
        while env.agents:
            obs, *_ = env.step(policy.act(env, obs))
            w = env.world
            pos = np.array(w.trajectory[w.t], dtype=np.float64) * env.lattice.half
            for k in range(2):
                lv = w.level[k]
                assert w.last_cov[k] == brute(scn, w.users_at(w.t), lv, pos[k : k + 1])[0]
        if name == "greedy":
            greedy = w.distinct_users
    assert greedy > 0 and greedy >= w.distinct_users
