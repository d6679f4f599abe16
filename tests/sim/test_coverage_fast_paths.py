"""The faster coverage paths give the bitsets of the definition, bit for bit.

- ``coverage_tables``: the tables of several radii from one set of candidate pairs;
- the per-slot prefilter of ``EpisodeCoverage`` (users near each grid column and row over the
  episode): a node that no user comes near is answered without a test;
- the tracks drawn in the (T+1, 2, N) layout and returned as a (T+1, N, 2) view.

Users are placed where a rounding slip would show: exactly at a radius from a hover point, on
the area's border, in tight clusters (most nodes far from everyone) and outside the area.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from uavmulti.lattice import Lattice
from uavmulti.sim.bitsets import bits_of
from uavmulti.sim.coverage import EpisodeCoverage, coverage, coverage_table, coverage_tables
from uavmulti.sim.mobility import draw_track


def _users(rng: np.random.Generator, lat: Lattice, n: int, radius: float) -> np.ndarray:
    """Users in a few tight clusters, plus some exactly at ``radius`` from hover points (in x,
    in y, diagonally), on the border and just outside the area."""
    centres = rng.random((3, 2)) * lat.side
    xy = centres[rng.integers(0, 3, n)] + rng.normal(0.0, 10.0, (n, 2))
    pts = lat.points_m()
    for i in range(min(n, 6)):
        p = pts[rng.integers(lat.n_points)]
        step = [(radius, 0.0), (0.0, -radius), (radius / np.sqrt(2.0), radius / np.sqrt(2.0))]
        xy[i] = p + step[i % 3]
    if n > 6:
        xy[6] = [0.0, lat.side]
    if n > 7:
        xy[7] = [-3.0, lat.side + 2.0]
    return xy


def _expect(lat: Lattice, users: np.ndarray, radius: float | np.ndarray) -> list[int]:
    return bits_of(coverage(lat.grid_h() * lat.half, users, radius))


@settings(max_examples=60, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    cells=st.integers(1, 14),
    n_users=st.integers(1, 120),
    radii=st.lists(st.floats(0.0, 400.0), min_size=1, max_size=4),
)
def test_coverage_tables_equal_one_table_per_radius(seed, cells, n_users, radii):
    lat = Lattice(1000.0, cells)
    rng = np.random.default_rng(seed)
    users = _users(rng, lat, n_users, max(radii))
    got = coverage_tables(lat, users, radii)
    assert len(got) == len(radii)
    for r, table in zip(radii, got, strict=True):
        assert table == coverage_table(lat, users, r) == _expect(lat, users, r)


def test_coverage_tables_without_users_or_radii():
    lat = Lattice(1000.0, 4)
    assert coverage_tables(lat, np.zeros((0, 2)), [50.0, 80.0]) == [[0] * lat.n_nodes] * 2
    assert coverage_tables(lat, np.ones((3, 2)), []) == []


def test_dense_and_sparse_fills_agree():
    """Many users on few nodes (the bool-matrix fill) and few hits (the loop)."""
    lat = Lattice(1000.0, 10)
    rng = np.random.default_rng(3)
    crowd = np.array([500.0, 500.0]) + rng.normal(0.0, 5.0, (400, 2))
    sparse = rng.random((5, 2)) * 1000.0
    for users in (crowd, sparse):
        for r in (0.0, 50.0, 99.0, 160.0):
            assert coverage_table(lat, users, r) == _expect(lat, users, r)


def _walk(rng: np.random.Generator, xy0: np.ndarray, slots: int, step: float) -> np.ndarray:
    track = xy0 + np.cumsum(rng.normal(0.0, step, (slots + 1, xy0.shape[0], 2)), axis=0)
    track[0] = xy0
    return track


@settings(max_examples=40, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    cells=st.integers(2, 12),
    n_users=st.integers(1, 60),
    radius=st.floats(0.0, 250.0),
    kind=st.sampled_from(["track", "radii", "track+radii", "jitter", "nan radii"]),
)
def test_prefilter_answers_every_node_as_the_definition(seed, cells, n_users, radius, kind):
    """Every node in every slot (and beyond T), asked one at a time and in groups, against
    :func:`coverage` on that slot's users and radii."""
    lat = Lattice(1000.0, cells)
    rng = np.random.default_rng(seed)
    slots = 6
    xy0 = _users(rng, lat, n_users, radius)
    track = velocity = jitter = radii = None
    if "track" in kind:
        track = _walk(rng, xy0, slots, 20.0)
        track[:, 0] = lat.points_m()[0] + [radius, 0.0]  # user 0 stays at a radius from a node
    if "jitter" in kind:
        velocity = np.tile([4.0, -1.0], (n_users, 1))
        jitter = np.concatenate([np.zeros((1, n_users, 2)), _walk(rng, xy0, slots - 1, 3.0)])
        jitter -= xy0
        jitter[0] = 0.0
    if "radii" in kind:
        radii = rng.uniform(0.0, radius + 1e-9, (slots + 1, n_users))
        radii[:, 0] = radius
    if kind == "nan radii":
        radii = np.full((slots + 1, n_users), np.nan)
        radii[2, : n_users // 2] = radius
    cov = EpisodeCoverage(lat, radius, slots, xy0, velocity, jitter, track=track, radii=radii)
    last = slots if jitter is not None else slots + 2
    groups = [[p] for p in range(lat.n_nodes)]
    groups += [list(range(i, min(i + 3, lat.n_nodes))) for i in range(0, lat.n_nodes, 3)]
    for t in range(last + 1):
        expect = _expect(lat, cov.users_at(t), cov.radius_at(t))
        for g in groups:
            assert cov.nodes(g, t) == [expect[p] for p in g]
        assert cov.slot_table(t) == expect


def test_nobody_near_no_users_or_all_nan():
    lat = Lattice(1000.0, 5)
    track = np.zeros((4, 0, 2))
    empty = EpisodeCoverage(lat, 90.0, 3, np.zeros((0, 2)), None, None, track=track)
    assert empty.nodes([0, 5, 9], 1) == [0, 0, 0] and empty.nodes([7], 2) == [0]
    xy0 = np.full((3, 2), 500.0)
    nan = EpisodeCoverage(lat, 90.0, 3, xy0, None, None, radii=np.full((4, 3), np.nan))
    assert all(nan.nodes([p], t) == [0] for p in range(lat.n_nodes) for t in range(4))


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), slots=st.integers(0, 40), n=st.integers(0, 30))
def test_tracks_are_views_with_the_values_of_a_copy(seed, slots, n):
    """The (T+1, N, 2) track is a view of an x/y-row buffer: the same values as its
    contiguous copy; row 0 is xy0; users stay in the area."""
    rng = np.random.default_rng(seed)
    xy0 = rng.random((n, 2)) * 500.0
    models = [
        SimpleNamespace(model="random_waypoint", speed=(5.0, 40.0), pause=(0, 3)),
        SimpleNamespace(
            model="gauss_markov",
            alpha=0.6,
            speed=30.0,
            direction=0.3,
            speed_std=10.0,
            direction_std=1.0,
        ),
    ]
    for mob in models:
        a = draw_track(np.random.default_rng(seed), xy0, mob, slots, 500.0)
        assert a.shape == (slots + 1, n, 2)
        b = np.ascontiguousarray(a)
        assert np.array_equal(a, b) and np.array_equal(a[0], xy0)
        assert np.all((b >= 0.0) & (b <= 500.0))
