"""The refusal rule (:mod:`uavmulti.sim.legality`): legal actions on hand-made worlds (corners,
edges, the top and bottom levels), its tables, and the property that an action is masked off
exactly when the slot refuses it."""

from __future__ import annotations

import copy

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from radio_worlds import level_rules, radio_scenario

from uavmulti.lattice import N_ACTIONS, move_table, node_id
from uavmulti.sim.legality import (
    forbidden_array,
    legal_actions,
    legal_move_table,
    level_legal,
    mask_table,
    refusal_table,
)
from uavmulti.sim.slot import level_move_targets
from uavmulti.sim.step import CLIMB, DESCEND, WorldRules

# action order: 0 stay, 1 N (0,+2), 2 NE (+1,+1), 3 E (+2,0), 4 SE (+1,-1), 5 S (0,-2),
# 6 SW (-1,-1), 7 W (-2,0), 8 NW (-1,+1) in half-cell units; n = 20 on the paper's lattice
N = 20
ALL = set(range(N_ACTIONS))


def legal_set(x: int, y: int, level: int = 0, n_levels: int = 1) -> set[int]:
    row = legal_actions(np.array([[x, y]]), np.array([level]), N, n_levels)[0]
    return {a for a, ok in enumerate(row) if ok}


@pytest.mark.parametrize(
    ("pos", "refused"),
    [
        ((10, 10), set()),  # the centre: every move stays inside
        ((0, 0), {4, 5, 6, 7, 8}),  # south-west corner: S, W and the three diagonals touching them
        ((20, 20), {1, 2, 3, 4, 8}),  # north-east corner
        ((0, 20), {1, 2, 6, 7, 8}),  # north-west corner
        ((20, 0), {2, 3, 4, 5, 6}),  # south-east corner
        ((10, 0), {4, 5, 6}),  # the south edge: S, SE, SW leave the area
        ((10, 20), {1, 2, 8}),  # the north edge
        ((0, 10), {6, 7, 8}),  # the west edge
        ((20, 10), {2, 3, 4}),  # the east edge
        ((1, 1), {5, 7}),  # a corner cell's centre: the diagonals land on corners, N/E/S/W two away
        ((19, 19), {1, 3}),
        ((2, 10), set()),  # one cell in: W lands on the edge, still inside
    ],
)
def test_the_legal_moves_of_hand_made_positions(pos, refused):
    assert legal_set(*pos) == ALL - refused
    # with levels the nine moves are the same and the level actions follow the level alone
    assert legal_set(*pos, level=1, n_levels=3) == (ALL - refused) | {CLIMB, DESCEND}


@pytest.mark.parametrize(
    ("level", "n_levels", "climb", "descend"),
    [(0, 3, True, False), (1, 3, True, True), (2, 3, False, True), (0, 2, True, False)],
)
def test_climb_and_descend_at_the_top_middle_and_bottom(level, n_levels, climb, descend):
    got = legal_set(10, 10, level, n_levels)
    assert (CLIMB in got, DESCEND in got) == (climb, descend)
    assert level_legal(np.array([level]), n_levels) == (np.array([climb]), np.array([descend]))
    # a corner at the top level: both kinds of refusal at once
    corner = legal_set(0, 0, level, n_levels)
    assert corner == {0, 1, 2, 3} | ({CLIMB} if climb else set()) | (
        {DESCEND} if descend else set()
    )


def test_several_uavs_at_once_and_the_shape():
    m = legal_actions(np.array([[0, 0], [10, 10], [20, 20]]), np.array([0, 1, 2]), N, 3)
    assert m.shape == (3, 11) and m.dtype == bool
    assert [int(r.sum()) for r in m] == [4 + 1, 9 + 2, 4 + 1]
    one_level = legal_actions(np.array([[10, 10]]), np.array([0]), N)
    assert one_level.shape == (1, 9) and one_level.all()


@pytest.mark.parametrize("n", [2, 4, 20])
def test_the_legal_move_table_is_the_lattice_move_rule(n):
    """The slot's move table (refusals from :func:`legal_actions`) equals the lattice's
    :func:`~uavmulti.lattice.apply_moves` tabulated: nothing the slot does changes."""
    assert legal_move_table(n) == move_table(n)


def test_the_tables_hold_legal_actions_for_every_node_and_level():
    n, levels = 6, 3
    table = mask_table(n, levels)
    assert table.shape == (levels, (n + 1) ** 2, 11) and table.dtype == np.int8
    assert not table.flags.writeable
    refused = refusal_table(n, levels)
    for lv in range(levels):
        for x in range(n + 1):
            for y in range(n + 1):
                want = legal_actions(np.array([[x, y]]), np.array([lv]), n, levels)[0]
                p = node_id(x, y, n)
                assert table[lv, p].tolist() == want.astype(int).tolist()
                assert refused[lv][p] == tuple(not v for v in want)


def test_the_searchers_level_table_stays_exactly_where_the_mask_is_0():
    n, levels = 4, 3
    planar = np.array(legal_move_table(n).target)
    succ = level_move_targets(planar, levels)
    g = (n + 1) ** 2
    for lv in range(levels):
        for p in range(g):
            mask = mask_table(n, levels)[lv, p]
            for a in range(1, 11):  # every action but stay: it moves iff it is legal
                assert (succ[lv * g + p, a] != lv * g + p) == bool(mask[a]), (lv, p, a)


#: two no-fly zones (a triangle, a quadrilateral) on the 1000 m lattice
ZONES = {
    "no_fly": [
        [[150, 150], [450, 150], [300, 420]],
        [[620, 560], [900, 600], [760, 880], [650, 800]],
    ]
}
RULES = {
    "one_level": WorldRules.from_scenario(radio_scenario(uavs={"count": 2})),
    "levels": level_rules(uavs={"count": 2}),
    "levels_capacity": level_rules(uavs={"count": 2, "capacity": 2}),
    "one_level_zones": WorldRules.from_scenario(radio_scenario(uavs={"count": 2}, area=ZONES)),
    "levels_zones": level_rules(uavs={"count": 2}, area=ZONES),
}


@pytest.mark.parametrize("name", sorted(RULES))
@given(data=st.data())
def test_masked_off_iff_the_step_refuses(name, data):
    """For random states of K = 2 UAVs (any hover point, any level) and random actions: an
    action is masked off exactly when the slot refuses it (the UAV stays at its node and level,
    and its penalty term is P); a capacity changes nothing; with no-fly zones (random states
    on the free hover points) no UAV ever ends in one."""
    rules = RULES[name]
    world = rules.reset(np.random.default_rng(data.draw(st.integers(0, 2**16))))
    points = rules.points_halfcell
    k = len(world.nodes)
    pos = [points[data.draw(st.integers(0, len(points) - 1))] for _ in range(k)]
    level = [data.draw(st.integers(0, rules.n_levels - 1)) for _ in range(k)]
    world.pos, world.level = pos, level
    world.nodes = [node_id(x, y, rules.lattice.n) for x, y in pos]
    actions = [data.draw(st.integers(0, rules.n_actions - 1)) for _ in range(k)]
    masks = rules.action_masks(world)
    n, forbidden = rules.lattice.n, forbidden_array(rules.lattice.n, rules.no_fly)
    want = legal_actions(np.array(pos), np.array(level), n, rules.n_levels, forbidden)
    assert ("zones" in name) == bool(rules.no_fly)
    assert masks.shape == (k, rules.n_actions) and masks.tolist() == want.astype(int).tolist()
    before = copy.deepcopy(world)
    r = rules.step(world, actions)
    for i, a in enumerate(actions):
        refused = rules.move(before.nodes[i], before.level[i], a)[2]
        assert refused == (masks[i, a] == 0)
        assert (r.penalty[i] == rules.coef.out_of_area_penalty) == refused
        assert (r.penalty[i] == 0.0) == (not refused)
        assert world.nodes[i] not in rules.no_fly
        if refused or a == 0:
            assert (world.nodes[i], world.level[i]) == (before.nodes[i], before.level[i])
        else:
            assert (world.nodes[i], world.level[i]) != (before.nodes[i], before.level[i])
