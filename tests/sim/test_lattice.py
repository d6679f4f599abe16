"""The hover lattice, grid-node ids, the move rule and its table (uavmulti.lattice)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from uavmulti.lattice import (
    ACTION_NAMES,
    MOVES,
    N_ACTIONS,
    Lattice,
    apply_moves,
    move_table,
    node_id,
)


def test_paper_lattice_has_221_points():
    lat = Lattice(1000.0, 10)
    pts = lat.points()
    assert lat.n_points == 221 and pts.shape == (221, 2)
    assert len({tuple(p) for p in pts}) == 221
    assert lat.half == 50.0 and lat.n == 20 and lat.cell == 100.0


@given(cells=st.integers(1, 30))
def test_point_count_formula(cells):
    lat = Lattice(1000.0, cells)
    pts = lat.points()
    assert len(pts) == 2 * cells * (cells + 1) + 1 == lat.n_points
    assert len({tuple(p) for p in pts}) == len(pts)
    assert lat.on_lattice(pts).all()


def test_corners_and_centres_parity():
    lat = Lattice(1000.0, 10)
    pts = lat.points()
    even = (pts % 2 == 0).all(axis=1)
    odd = (pts % 2 == 1).all(axis=1)
    assert even.sum() == 121 and odd.sum() == 100 and (even | odd).all()
    m = lat.points_m()
    assert ((m[even] % 100) == 0).all()  # corners (i·l, j·l)
    assert ((m[odd] % 100) == 50).all()  # centres ((i+½)l, (j+½)l)
    assert lat.on_lattice(np.array([[1, 2], [0, 21], [-2, 0]])).tolist() == [False, False, False]


def test_move_order_matches_spec():
    assert ACTION_NAMES == ("stay", "N", "NE", "E", "SE", "S", "SW", "W", "NW")
    # half-cell units: N = (0, +l) = (0, +2), NE = (+l/2, +l/2) = (1, 1), ...
    assert MOVES.tolist() == [
        [0, 0],
        [0, 2],
        [1, 1],
        [2, 0],
        [1, -1],
        [0, -2],
        [-1, -1],
        [-2, 0],
        [-1, 1],
    ]
    with pytest.raises(ValueError):
        MOVES[0, 0] = 5  # read-only


def test_every_action_from_every_point_stays_on_the_lattice_or_is_refused():
    lat = Lattice(1000.0, 10)
    pts = [tuple(map(int, p)) for p in lat.points()]
    for a in range(9):
        new, out = apply_moves(pts, [a] * len(pts), lat.n)
        for p, q, o in zip(pts, new, out, strict=True):
            target = (p[0] + MOVES[a][0], p[1] + MOVES[a][1])
            if o:  # refused: the target lies outside [0, L]²; the UAV stays
                assert q == p
                assert not (0 <= target[0] <= lat.n and 0 <= target[1] <= lat.n)
            else:
                assert q == target and lat.on_lattice(np.array(q))
            if a in (2, 4, 6, 8) and not o:  # diagonal switches corner <-> centre
                assert (p[0] % 2) != (q[0] % 2)
            elif not o:
                assert (p[0] % 2) == (q[0] % 2)


def test_corner_refusals():
    lat = Lattice(1000.0, 10)
    new, out = apply_moves([(0, 0)] * 9, range(9), lat.n)
    assert out == [False, False, False, False, True, True, True, True, True]
    assert new[5] == (0, 0) and new[1] == (0, 2) and new[2] == (1, 1)
    new, out = apply_moves([(20, 20)], [2], lat.n)
    assert out == [True] and new == [(20, 20)]


def test_all_points_reachable_from_centre():
    lat = Lattice(1000.0, 10)
    seen, frontier = {(10, 10)}, [(10, 10)]
    while frontier:
        nxt = []
        for p in frontier:
            new, out = apply_moves([p] * 9, range(9), lat.n)
            for q, o in zip(new, out, strict=True):
                if not o and q not in seen:
                    seen.add(q)
                    nxt.append(q)
        frontier = nxt
    assert len(seen) == 221


@pytest.mark.parametrize("cells", [1, 3, 10])
def test_node_id_is_the_grid_order(cells):
    lat = Lattice(1000.0, cells)
    gh = lat.grid_h()
    ids = node_id(gh[:, 0], gh[:, 1], lat.n)
    assert ids.tolist() == list(range(lat.n_nodes)) == [lat.node(int(x), int(y)) for x, y in gh]
    assert lat.n_nodes == (lat.n + 1) ** 2


@pytest.mark.parametrize("cells", [1, 2, 10])
def test_move_table_is_apply_moves_tabulated(cells):
    n = 2 * cells
    mt = move_table(n)
    assert mt.n == n and len(mt.node_halfcell) == len(mt.target) == len(mt.refused) == (n + 1) ** 2
    for p, h in enumerate(mt.node_halfcell):
        assert node_id(*h, n) == p
        new, out = apply_moves([h] * N_ACTIONS, range(N_ACTIONS), n)
        assert list(mt.target[p]) == [node_id(x, y, n) for x, y in new]
        assert list(mt.refused[p]) == out
        for a in range(N_ACTIONS):  # a refused move leaves the UAV where it is
            assert (mt.target[p][a] == p) >= mt.refused[p][a]
