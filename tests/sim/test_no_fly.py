"""No-fly zones in the one refusal rule (:mod:`uavmulti.sim.legality`): hand-made worlds, the
tables with forbidden nodes, random starts outside every zone, no policy ever entering a zone,
the oracle's plan included (the property "masked off ⇔ refused" with zones is in
``test_legality.py``)."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from radio_worlds import radio_scenario

from uavmulti import load_scenario
from uavmulti.envs.coverage import CoverageParallelEnv
from uavmulti.lattice import N_ACTIONS, move_table, node_id
from uavmulti.policies import make_policy
from uavmulti.sim.legality import (
    forbidden_array,
    legal_actions,
    legal_move_table,
    mask_table,
    refusal_table,
)
from uavmulti.sim.step import CLIMB, DESCEND, WorldRules

N = 20  # the 1000 m, 10-cell lattice: 50 m per half cell
ALL = set(range(N_ACTIONS))
#: a small square around (600, 500) m: it holds the one grid node (12, 10), east of the centre
AROUND_12_10 = [[575, 475], [625, 475], [625, 525], [575, 525]]


def zoned(*zones: list[list[float]], **sections: Any) -> Any:
    return radio_scenario(area={"no_fly": [list(z) for z in zones]}, **sections)


def node_xy(node: int, n: int = N) -> tuple[int, int]:
    return divmod(node, n + 1)


def test_a_zone_on_the_node_east_of_the_uav_refuses_that_move_and_masks_it():
    scn = zoned(AROUND_12_10)
    assert scn.no_fly_nodes == (node_id(12, 10, N),)
    rules = WorldRules.from_scenario(scn)
    forbidden = forbidden_array(N, scn.no_fly_nodes)
    # from the centre (10, 10) E (3) lands on (12, 10); from (11, 11) SE (4), from (11, 9) NE (2)
    for pos, action in (((10, 10), 3), ((11, 11), 4), ((11, 9), 2), ((14, 10), 7)):
        row = legal_actions(np.array([pos]), np.array([0]), N, 1, forbidden)[0]
        assert {a for a, ok in enumerate(row) if ok} == ALL - {action}, pos
        world = rules.reset(np.random.default_rng(0))
        world.pos, world.nodes = [pos], [node_id(*pos, N)]
        assert rules.action_masks(world)[0].tolist() == [int(a != action) for a in range(9)]
        r = rules.step(world, [action])
        assert world.pos == [pos] and world.nodes == [node_id(*pos, N)]  # it stays
        assert r.penalty[0] == rules.coef.out_of_area_penalty
    # a node two moves away is reachable around the zone: N then SE from (10, 10)
    world = rules.reset(np.random.default_rng(0))
    rules.step(world, [2])  # NE to (11, 11)
    rules.step(world, [3])  # E to (13, 11): next to the zone, not in it
    assert world.pos == [(13, 11)]


def test_the_zone_and_the_area_edge_refuse_together_and_levels_keep_their_rule():
    # a zone over the corner node (2, 0) (100 m, 0 m): from (0, 0) E is refused as well as S, W...
    scn = zoned([[75, 0], [125, 0], [125, 25], [75, 25]])
    forbidden = forbidden_array(N, scn.no_fly_nodes)
    assert scn.no_fly_nodes == (node_id(2, 0, N),)
    row = legal_actions(np.array([[0, 0]]), np.array([1]), N, 3, forbidden)[0]
    assert {a for a, ok in enumerate(row) if ok} == {0, 1, 2, CLIMB, DESCEND}


def test_without_zones_every_table_is_the_one_it_always_was():
    for n in (4, 20):
        assert legal_move_table(n, ()) == legal_move_table(n) == move_table(n)
        assert np.array_equal(mask_table(n, 3, ()), mask_table(n, 3))
        assert refusal_table(n, 1, ()) == refusal_table(n, 1)
    assert forbidden_array(N, ()) is None
    rules = WorldRules.from_scenario(radio_scenario())
    assert rules.no_fly == () and rules.moves == move_table(N)
    assert len(rules.points_halfcell) == rules.lattice.n_points


def test_the_move_table_with_zones_differs_exactly_on_moves_into_them():
    blocked = (node_id(12, 10, N), node_id(3, 3, N))
    base, got = move_table(N), legal_move_table(N, blocked)
    for p in range(len(base.target)):
        for a in range(N_ACTIONS):
            q = base.target[p][a]
            if q in blocked and q != p:
                assert got.target[p][a] == p and got.refused[p][a]
            else:
                assert (got.target[p][a], got.refused[p][a]) == (q, base.refused[p][a])


def test_random_starts_draw_only_free_hover_points():
    scn = zoned([[0, 0], [1000, 0], [1000, 900], [0, 900]], uavs={"start": "random", "count": 3})
    rules = WorldRules.from_scenario(scn)
    free = {(x, y) for x, y in rules.points_halfcell}
    assert free and all(y * 50 > 900 for _, y in free)  # only the top row of corners is free
    for seed in range(20):
        world = rules.reset(np.random.default_rng(seed))
        assert all(p in free for p in world.pos)


ZONES = [[[150, 150], [450, 150], [300, 420]], [[620, 560], [900, 600], [760, 880], [650, 800]]]


def _never_enters(env: CoverageParallelEnv, policy_name: str, episodes: int) -> int:
    """Play ``episodes`` episodes; assert no UAV ever stands on a forbidden node; return how
    many moves into a zone the policy tried (refused)."""
    blocked = set(env.rules.no_fly)
    assert blocked
    policy = make_policy(policy_name)
    tried = 0
    for seed in range(episodes):
        obs, _ = env.reset(seed=seed)
        policy.reset(env, seed)
        while env.agents:
            actions = policy.act(env, obs)
            masks = {a: env.action_mask(a) for a in env.agents}
            tried += sum(int(masks[a][int(actions[a])] == 0) for a in env.agents)
            obs, *_ = env.step(actions)
            world = env.world
            assert world is not None
            assert not blocked & set(world.nodes), (policy_name, seed, world.t)
    return tried


@pytest.mark.parametrize("policy", ["greedy", "greedy-seq", "lookahead", "coordinated", "random"])
def test_no_policy_enters_a_zone_on_a_small_world(policy):
    scn = zoned(*ZONES, uavs={"count": 2, "start": "random", "slots": 12})
    tried = _never_enters(CoverageParallelEnv(scn), policy, 3)
    if policy != "random":  # the planners read the same rule: they never even try
        assert tried == 0


@pytest.mark.parametrize("policy", ["greedy", "greedy-seq", "lookahead", "coordinated"])
def test_no_policy_enters_a_zone_on_the_bundled_city(policy):
    scn = load_scenario("city/no_fly_5km_k8").replace(slots=40)
    assert len(scn.area.no_fly or ()) == 2
    assert _never_enters(CoverageParallelEnv(scn), policy, 2) == 0


def test_the_oracle_plans_around_the_zones():
    """It bounds the episode with the zones open and plans with them closed: its plan never
    tries a zone (uavmulti.oracle.relaxed)."""
    scn = zoned(*ZONES, uavs={"count": 2, "start": "random", "slots": 12})
    assert _never_enters(CoverageParallelEnv(scn), "oracle", 1) == 0
