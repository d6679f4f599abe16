"""Coverage by the air-to-ground channel (uavmulti.sim.step, uavmulti.sim.coverage), checked
against the path loss computed user by user with uavmulti.channel; per-user radii; tracks."""

from __future__ import annotations

import copy

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from radio_worlds import a2g, hand_world, radio_scenario

from uavmulti import channel
from uavmulti.lattice import Lattice
from uavmulti.sim.bitsets import bits_of
from uavmulti.sim.coverage import EpisodeCoverage, coverage, coverage_table
from uavmulti.sim.mobility import draw_track
from uavmulti.sim.step import WorldRules
from uavmulti.sim.users import jitter_offsets, sample_users


def brute_force(
    rules: WorldRules, users: np.ndarray, u: np.ndarray | None, level: int
) -> list[int]:
    """Coverage bitset of every grid node at ``level``, user by user from the path loss:
    covered ⟺ loss ≤ threshold, the loss being the mean one, or (with a draw u) the LoS loss
    when u < P_LoS(θ), else the NLoS loss."""
    ch = rules.channel
    h = rules.altitudes[level]
    grid = rules.lattice.grid_h() * rules.lattice.half
    out = []
    for gx, gy in grid:
        bits = 0
        for n, (x, y) in enumerate(users):
            r = float(np.hypot(x - gx, y - gy))
            if u is None:
                loss = channel.path_loss_db(r, h, ch, "mean")
            else:
                p_los = channel.los_probability(channel.elevation_deg(r, h), ch.a, ch.b)
                loss = channel.path_loss_db(r, h, ch, "los" if u[n] < p_los else "nlos")
            if loss <= ch.threshold_db:
                bits |= 1 << n
        out.append(bits)
    return out


HAND_USERS = np.array(
    [[500.0, 500.0], [520.0, 610.0], [700.0, 480.0], [330.0, 350.0], [90.0, 910.0], [860.0, 140.0]]
)


@pytest.mark.parametrize("environment", ["urban", "dense_urban", "highrise_urban"])
def test_los_mean_is_the_path_loss_threshold_at_every_level(environment):
    rules = WorldRules.from_scenario(
        radio_scenario(**a2g("mean", environment, altitudes=[60, 100, 250]))
    )
    world = hand_world(rules, HAND_USERS, [(10, 10)])
    assert rules.n_levels == 3 and len(world.coverages) == 3
    nodes = list(range(rules.lattice.n_nodes))
    for lv in range(3):
        expect = brute_force(rules, HAND_USERS, None, lv)
        assert world.coverages[lv].static
        assert world.coverages[lv].nodes(nodes, 1) == expect
        assert world.coverages[lv].uncached().nodes(nodes, 5) == expect
        assert any(expect) and expect != brute_force(rules, HAND_USERS, None, (lv + 1) % 3)


def test_los_random_is_the_path_loss_of_each_draw_every_slot():
    scn = radio_scenario(**a2g("random", altitudes=[60, 140]))
    rules = WorldRules.from_scenario(scn)
    rng = np.random.default_rng(5)
    los_u = rng.random((rules.slots + 1, len(HAND_USERS)))
    los_u[1, :] = 0.0  # every user LoS in slot 1
    los_u[2, :] = 1.0 - 1e-12  # nobody LoS in slot 2 (P_LoS < 1 everywhere)
    world = hand_world(rules, HAND_USERS, [(10, 10)], los_u=los_u)
    nodes = list(range(rules.lattice.n_nodes))
    for lv, cov in enumerate(world.coverages):
        assert not cov.static
        slow = cov.uncached()
        for t in range(rules.slots + 1):
            expect = brute_force(rules, HAND_USERS, los_u[t], lv)
            assert cov.nodes(nodes, t) == slow.nodes(nodes, t) == expect
        r_los, r_nlos = rules.los_radii[lv]
        assert np.all(cov.radius_at(1) == r_los)
        if r_nlos > 0.0:
            assert np.all(cov.radius_at(2) == r_nlos)
        else:  # NLoS covers nobody at this altitude, not even exactly below: NaN, never covered
            assert np.all(np.isnan(cov.radius_at(2)))
    assert rules.los_radii[1][1] == 0.0  # 140 m: the NaN case above was exercised
    # the draws matter: some slot differs from the mean-loss coverage
    mean = brute_force(rules, HAND_USERS, None, 0)
    assert any(world.coverages[0].nodes(nodes, t) != mean for t in range(3, rules.slots + 1))


def test_user_radii_rule():
    """r_eff = max(R_NLoS, min(R_LoS, los_distance(u, h))): LoS up to the draw's distance."""
    rules = WorldRules.from_scenario(radio_scenario(**a2g("random", altitude=100)))
    (r_los, r_nlos), h, ch = rules.los_radii[0], rules.altitudes[0], rules.channel
    u = np.array([[0.0, 0.3, 0.6, 0.95, 0.999999]])
    eff = rules.user_radii(u, 0)[0]
    d = channel.los_distance(u[0], h, ch)
    assert eff[0] == r_los and eff[-1] == r_nlos
    for e, dist in zip(eff, d, strict=True):
        assert e == max(r_nlos, min(r_los, dist))
        assert r_nlos <= e <= r_los


def test_random_los_is_reproducible_and_drawn_last():
    """Same seed, same draws; u comes after every other draw (the users are those of the same
    scenario with the mean loss), from the episode's generator."""
    rules = WorldRules.from_scenario(radio_scenario(**a2g("random", altitude=100)))
    mean = WorldRules.from_scenario(radio_scenario(**a2g("mean", altitude=100)))
    a, b = rules.reset(np.random.default_rng(11)), rules.reset(np.random.default_rng(11))
    c = rules.reset(np.random.default_rng(12))
    assert a.los_u.shape == (rules.slots + 1, rules.n_users)
    assert np.array_equal(a.los_u, b.los_u) and not np.array_equal(a.los_u, c.los_u)
    assert 0.0 <= a.los_u.min() and a.los_u.max() < 1.0
    m = mean.reset(np.random.default_rng(11))
    assert m.los_u is None and np.array_equal(m.xy0, a.xy0) and m.pos == a.pos
    rng = np.random.default_rng(11)
    sample_users(rng, rules.n_users, rules.mixture)
    assert np.array_equal(rng.random((rules.slots + 1, rules.n_users)), a.los_u)
    nodes = list(range(rules.lattice.n_nodes))
    for t in range(rules.slots + 1):
        assert a.coverage.nodes(nodes, t) == b.coverage.nodes(nodes, t)


def test_tracks_then_los_draw_order_and_positions():
    mob = {"model": "random_waypoint", "speed": [2.0, 9.0], "pause": [0, 2]}
    scn = radio_scenario(**a2g("random", altitude=100), users={"mobility": mob})
    rules = WorldRules.from_scenario(scn)
    assert rules.moving and rules.track_mobility is not None
    world = rules.reset(np.random.default_rng(3))
    rng = np.random.default_rng(3)
    xy0, _ = sample_users(rng, rules.n_users, rules.mixture)
    track = draw_track(rng, xy0, scn.users.mobility, rules.slots, scn.area.side)
    u = rng.random((rules.slots + 1, rules.n_users))
    assert np.array_equal(world.track, track) and np.array_equal(world.los_u, u)
    assert world.moving and world.velocity is None and world.jitter_cum is None
    for t in (0, 3, rules.slots, rules.slots + 5):
        assert np.array_equal(world.users_at(t), track[min(t, rules.slots)])
        assert np.array_equal(world.coverage.users_at(t), track[min(t, rules.slots)])
    nodes = list(range(rules.lattice.n_nodes))
    for t in range(rules.slots + 1):
        assert world.coverage.nodes(nodes, t) == brute_force(rules, track[t], u[t], 0)


@pytest.mark.parametrize("kind", ["track", "radii", "track+radii", "jitter", "jitter+radii"])
def test_per_slot_memo_equals_uncached(kind):
    """One node, then a few (tested directly and kept), then many (the slot's table), then a
    few again (from the table), in every slot and beyond T: the same bitsets as coverage()."""
    lat = Lattice(1000.0, 8)
    rng = np.random.default_rng(7)
    n, slots = 40, 10
    xy0 = rng.random((n, 2)) * 1000.0
    track = velocity = jitter = radii = None
    if "track" in kind:
        track = xy0 + np.cumsum(rng.normal(0.0, 30.0, (slots + 1, n, 2)), axis=0)
        track[0] = xy0
    if "jitter" in kind:
        velocity = np.tile([3.0, -2.0], (n, 1))
        jitter = jitter_offsets(rng, n, slots, 5.0)
    if "radii" in kind:
        radii = rng.uniform(20.0, 300.0, (slots + 1, n))
    cov = EpisodeCoverage(lat, 120.0, slots, xy0, velocity, jitter, track=track, radii=radii)
    slow = cov.uncached()
    assert not cov.static and cov.table is None and cov.events is None
    every = list(range(lat.n_nodes))
    few = [0, 17, 40, 41, lat.n_nodes - 1]
    last = slots if jitter is not None else slots + 3
    for t in range(last + 1):
        expect = slow.nodes(every, t)
        grid = lat.grid_h() * lat.half
        assert expect == bits_of(coverage(grid, cov.users_at(t), cov.radius_at(t)))
        assert cov.nodes(few[1:2], t) == [expect[few[1]]]  # one node
        assert cov.nodes(few, t) == [expect[p] for p in few]  # one kept, four more
        assert cov.nodes(every, t) == expect  # the slot's table
        assert cov.nodes(few[::-1], t) == [expect[p] for p in few[::-1]]
        assert cov.slot_table(t) == expect
    assert copy.deepcopy(cov) is cov


def test_static_flag():
    lat = Lattice(1000.0, 5)
    xy0 = np.random.default_rng(0).random((9, 2)) * 1000.0
    assert EpisodeCoverage(lat, 50.0, 4, xy0, None, None).static
    assert not EpisodeCoverage(lat, 50.0, 4, xy0, np.ones((9, 2)), None).static
    assert not EpisodeCoverage(lat, 50.0, 4, xy0, None, None, radii=np.ones((5, 9))).static
    track = np.repeat(xy0[None], 5, axis=0)
    assert not EpisodeCoverage(lat, 50.0, 4, xy0, None, None, track=track).static


@given(
    seed=st.integers(0, 2**31 - 1),
    r_max=st.floats(1.0, 600.0),
    cells=st.integers(1, 12),
    n_users=st.integers(1, 90),
)
def test_coverage_table_with_per_user_radii_equals_coverage(seed, r_max, cells, n_users):
    """Both table builders (boxes; the whole grid for wide radii) on users placed on hover
    points and exactly at their own radius from one."""
    lat = Lattice(1000.0, cells)
    rng = np.random.default_rng(seed)
    users = rng.random((n_users, 2)) * 1000.0
    radii = rng.uniform(0.0, r_max, n_users)
    users[0] = lat.points_m()[rng.integers(lat.n_points)]
    if n_users > 1:
        users[1] = users[0] + [radii[1], 0.0]
    radii[-1] = 0.0  # covered only from exactly above
    grid_xy = lat.grid_h() * lat.half
    expect = bits_of(coverage(grid_xy, users, radii))
    assert coverage_table(lat, users, radii) == expect
    assert any(expect)
