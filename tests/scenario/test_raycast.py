"""Ray casting through buildings (:mod:`uavmulti.scenario.raycast`): hand-worked links (over a
low building, through a tall one, grazing a wall, an edge, a corner, the roof's edge), indoor
users, and properties (raising a building never clears a link; no buildings: every link clear;
the closed-segment test against a brute-force sampling of the segment)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from uavmulti.scenario.raycast import (
    USER_HEIGHT_M,
    Footprints,
    blocked_pairs,
    line_of_sight,
    segments_meet,
)


def box(x0: float, y0: float, x1: float, y1: float) -> list[tuple[float, float]]:
    return [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]


def los(rings, heights, user, uav, h) -> bool:  # type: ignore[no-untyped-def]
    fp = Footprints.of(rings, heights)
    return bool(line_of_sight(fp, np.array([user], float), np.array([uav], float), h)[0])


# The user at (0, 0) at 1.5 m, the UAV over (20, 0) at 41.5 m: the ray climbs 2 m per metre,
# so it is at 21.5 m above x = 10 (the near wall of a building from x = 10 to 15).
WALL = box(10, -5, 15, 5)


@pytest.mark.parametrize(
    ("height", "clear"),
    [
        (10.0, True),  # a low building: the ray passes 11.5 m above its roof
        (21.4, True),  # just below the ray where the ray crosses the wall
        (21.5, False),  # the ray touches the roof's edge: touching blocks
        (30.0, False),  # through the wall
        (1.0, True),  # lower than the user's antenna
        (500.0, False),  # taller than the UAV
    ],
)
def test_a_link_over_a_building_is_clear_until_the_roof_reaches_the_ray(height, clear):
    assert los([WALL], [height], (0, 0), (20, 0), 41.5) is clear


def test_hand_worked_fraction():
    # a 30 m roof: the part of the ray at or below 30 m is the first (30 - 1.5) / 40 of it
    assert USER_HEIGHT_M == 1.5
    fp = Footprints.of([box(14.2, -1, 16, 1)], [30.0])  # 0.7125 · 20 = 14.25 m from the user
    one = np.array([0])
    at = (np.array([0.0]), np.array([0.0]), np.array([20.0]), np.array([0.0]))
    assert blocked_pairs(fp, one, *at, 41.5)[0]
    fp = Footprints.of([box(14.3, -1, 16, 1)], [30.0])
    assert not blocked_pairs(fp, one, *at, 41.5)[0]


@pytest.mark.parametrize(
    ("ring", "clear"),
    [
        (box(10, 0, 15, 10), False),  # the ray runs along the bottom edge: touching blocks
        (box(10, 0.5, 15, 10), True),  # half a metre beside it
        (box(10, -10, 15, 0), False),  # along the top edge
    ],
)
def test_grazing_an_edge_blocks(ring, clear):
    assert los([ring], [100.0], (0, 0), (20, 0), 41.5) is clear


def test_touching_a_corner_blocks_and_missing_it_does_not():
    # the diagonal y = x from (0, 0) to (20, 20) touches the corner (10, 10) of the first square
    assert not los([box(10, 0, 20, 10)], [100.0], (0, 0), (20, 20), 41.5)
    assert los([box(10, 0, 20, 9.5)], [100.0], (0, 0), (20, 20), 41.5)


def test_a_building_beyond_the_uav_or_beside_the_ray_does_not_block():
    assert los([box(30, -5, 40, 5)], [900.0], (0, 0), (20, 0), 41.5)
    assert los([box(5, 3, 15, 8)], [900.0], (0, 0), (20, 0), 41.5)


def test_an_indoor_user_is_blocked_by_its_building():
    assert not los([box(-5, -5, 5, 5)], [10.0], (0, 0), (0, 0), 100.0)  # the UAV right above
    assert los([box(-5, -5, 5, 5)], [1.0], (0, 0), (0, 0), 100.0)  # a 1 m shed: above the antenna


def test_the_notch_of_an_l_shape_is_open():
    ell = [(0, 0), (20, 0), (20, 10), (10, 10), (10, 20), (0, 20)]  # the square (10..20)² missing
    # a user in the notch, the UAV outside the L beyond it: the ray stays in the notch
    assert los([ell], [50.0], (15, 15), (25, 25), 100.0)
    assert los([ell], [50.0], (15, 15), (5, 5), 100.0)  # 49 % of the way: (10.08, 10.08)
    assert not los([ell], [50.0], (15, 15), (0, 0), 100.0)  # (7.6, 7.6): over the L


def test_many_buildings_any_one_blocks():
    rings = [box(30, -5, 40, 5), box(10, -5, 15, 5)]
    assert los(rings, [900.0, 10.0], (0, 0), (20, 0), 41.5)
    assert not los(rings, [900.0, 30.0], (0, 0), (20, 0), 41.5)


def test_no_buildings_every_link_is_clear():
    fp = Footprints.of([], [])
    rng = np.random.default_rng(0)
    assert line_of_sight(fp, rng.random((50, 2)), rng.random((50, 2)), 60.0).all()


def test_segments_meet_hand_worked():
    z = np.float64(0.0)
    cases = [
        ((0, 0, 2, 2), (0, 2, 2, 0), True),  # a proper crossing
        ((0, 0, 1, 1), (2, 2, 3, 3), False),  # collinear, apart
        ((0, 0, 2, 2), (2, 2, 3, 3), True),  # collinear, sharing an end
        ((0, 0, 2, 0), (1, 0, 1, 5), True),  # an end on the other segment
        ((1, 1, 1, 1), (0, 0, 2, 2), True),  # a point on a segment
        ((1, 1.5, 1, 1.5), (0, 0, 2, 2), False),  # a point beside it
        ((0, 0, 2, 0), (3, 3, 3, 3), False),  # a zero-length edge off the segment
    ]
    for (ax, ay, bx, by), (cx, cy, dx, dy), want in cases:
        got = segments_meet(*(z + v for v in (ax, ay, bx, by, cx, cy, dx, dy)))
        assert bool(got) is want, ((ax, ay, bx, by), (cx, cy, dx, dy))


coord = st.integers(0, 40).map(float)


@st.composite
def scene(draw):  # type: ignore[no-untyped-def]
    n = draw(st.integers(1, 4))
    rings, heights = [], []
    for _ in range(n):
        x0, y0 = draw(coord), draw(coord)
        w, d = draw(st.integers(1, 15)), draw(st.integers(1, 15))
        rings.append(box(x0, y0, x0 + w, y0 + d))
        heights.append(float(draw(st.integers(1, 80))))
    user = (draw(coord), draw(coord))
    uav = (draw(coord), draw(coord))
    h = float(draw(st.integers(2, 120)))
    return rings, heights, user, uav, h


@settings(max_examples=100, deadline=None)
@given(scene(), st.integers(0, 3), st.integers(1, 100))
def test_raising_a_building_never_clears_a_link(sc, which, more):
    rings, heights, user, uav, h = sc
    which %= len(rings)
    taller = list(heights)
    taller[which] += more
    if not los(rings, heights, user, uav, h):
        assert not los(rings, taller, user, uav, h)


@settings(max_examples=100, deadline=None)
@given(scene())
def test_blocked_agrees_with_sampling_the_segment(sc):
    """A sampled point of the segment strictly inside a footprint below its roof proves a block;
    a link whose samples all stay clear by a margin is clear (the closed test decides the rest)."""
    rings, heights, user, uav, h = sc
    t = np.linspace(0.0, 1.0, 4001)
    x = user[0] + t * (uav[0] - user[0])
    y = user[1] + t * (uav[1] - user[1])
    z = USER_HEIGHT_M + t * (h - USER_HEIGHT_M)
    inside, near = False, False
    for ring, height in zip(rings, heights, strict=True):
        (x0, y0), (x1, y1) = ring[0], ring[2]
        low = z < height - 1e-6
        inside |= bool((low & (x > x0) & (x < x1) & (y > y0) & (y < y1)).any())
        pad = 0.05
        near |= bool(
            (
                (z <= height + pad)
                & (x >= x0 - pad)
                & (x <= x1 + pad)
                & (y >= y0 - pad)
                & (y <= y1 + pad)
            ).any()
        )
    clear = los(rings, heights, user, uav, h)
    if inside:
        assert not clear
    if not near:
        assert clear
