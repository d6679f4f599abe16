"""Altitude levels (actions 9 climb, 10 descend) and the look-ahead with levels and capacity:
``WorldRules.action_rewards`` equals ``WorldRules.step``'s reward for every action."""

from __future__ import annotations

import copy
import functools

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from radio_worlds import LEVELS, a2g, level_rules, radio_scenario

from uavmulti.sim.slot import level_move_targets
from uavmulti.sim.state import WorldState
from uavmulti.sim.step import CLIMB, DESCEND, WorldRules, action_names


@pytest.mark.parametrize("sections", [{}, a2g("mean", altitude=100)])
def test_features_off_keep_the_nine_action_world(sections):
    """The disk, or the channel at one altitude with the mean loss: 9 actions, one level, one
    static coverage, no track, no draws; the state reads as before."""
    rules = WorldRules.from_scenario(radio_scenario(**sections))
    assert (rules.n_actions, rules.n_levels, rules.capacity) == (9, 1, None)
    assert rules.radii == (rules.radius,) and rules.los_radii is None and not rules.moving
    world = rules.reset(np.random.default_rng(0))
    assert world.coverages == (world.coverage,) and world.coverage.static
    assert world.track is None and world.los_u is None and world.level == [0]
    assert not world.moving
    rules.step(world, [3])
    assert world.levels_trajectory == [[0], [0]]


def test_levels_rules():
    rules = level_rules()
    assert (rules.n_levels, rules.n_actions, rules.start_level) == (3, 11, 1)
    assert rules.altitudes == (60.0, 100.0, 140.0)
    assert rules.radii[0] < rules.radii[1] < rules.radii[2]  # urban, 100 dB: higher reaches more
    assert rules.radius == rules.radii[1]
    assert action_names(11)[CLIMB:] == ("climb", "descend") and len(action_names(9)) == 9
    world = rules.reset(np.random.default_rng(0))
    assert world.level == [1] and world.levels_trajectory == [[1]] and len(world.coverages) == 3
    assert world.coverage is world.coverages[0]
    with pytest.raises(ValueError, match="action 11"):
        rules.step(world, [11])


def test_the_level_move_table_is_the_slot_rule():
    """Every state and action of the searchers' table lands where ``WorldRules.move`` does."""
    rules = level_rules()
    g = rules.lattice.n_nodes
    table = level_move_targets(np.array(rules.moves.target), rules.n_levels)
    assert table.shape == (3 * g, 11) and table.dtype == np.int64
    for s in range(3 * g):
        for a in range(11):
            node, level, _ = rules.move(s % g, s // g, a)
            assert table[s, a] == level * g + node
    # the planar moves may number the points any way: a permutation carries through
    perm = np.random.default_rng(0).permutation(g)
    inv = np.argsort(perm)
    renumbered = level_move_targets(inv[np.array(rules.moves.target)[perm]], 2)
    assert renumbered[g + 5, CLIMB] == g + 5 and renumbered[5, DESCEND] == 5
    assert renumbered[5, 0] == inv[rules.moves.target[perm[5]][0]]


def test_climb_descend_and_their_limits():
    rules = level_rules()
    world = rules.reset(np.random.default_rng(1))
    start = world.pos
    steps = [
        # action, level after, refused
        (CLIMB, 2, False),
        (CLIMB, 2, True),  # at the top: stays, penalty
        (DESCEND, 1, False),
        (DESCEND, 0, False),
        (DESCEND, 0, True),  # at the bottom
        (CLIMB, 1, False),
    ]
    for i, (a, level, refused) in enumerate(steps, start=1):
        r = rules.step(world, [a])
        assert world.level == [level] and world.pos == start  # the ground node is kept
        assert r.penalty == [-1.0 if refused else 0.0]
        # the start is not a hover slot: slot 1 earns g at the start point, like a stay; later
        # slots at the same ground node are revisits (a climb is no new point)
        assert r.new_point == [0.2 if i == 1 else 0.0]
        assert world.last_revisit == [i > 1]
        t = world.t
        assert world.last_cov == world.coverages[level].nodes(world.nodes, t)
    assert world.visited == set(world.nodes) and world.trajectory == [start] * 7
    assert world.levels_trajectory == [[1], [2], [2], [1], [0], [0], [1]]


def test_levels_cover_with_their_radius_and_overlap_is_the_ground_node():
    rules = level_rules(uavs={"count": 2}, reward={"overlap_penalty": -0.5})
    world = rules.reset(np.random.default_rng(2))
    r = rules.step(world, [CLIMB, DESCEND])  # same ground node, two levels
    assert world.level == [2, 0] and world.pos[0] == world.pos[1]
    assert r.overlap == [-0.5, -0.5]
    c2, c0 = (world.coverages[lv].nodes(world.nodes[:1], 1)[0] for lv in (2, 0))
    assert world.last_cov == [c2, c0] and c0 & ~c2 == 0 and c2 != c0  # 60 m ⊂ 140 m
    r = rules.step(world, [3, 0])  # E at level 2, stay at level 0
    assert world.level == [2, 0] and r.overlap == [0.0, 0.0]


# ----------------------------------------------------------------------- the look-ahead
@functools.lru_cache(maxsize=64)
def rules_for(
    k: int, levels: bool, capacity: int | None, mode: str, los: str, track: bool, start: str
):
    uavs: dict = {"count": k, "start": start, "altitude": 100}
    if levels:
        uavs["altitudes"] = LEVELS
    if capacity is not None:
        uavs["capacity"] = capacity
    sections = a2g(los, "dense_urban", **uavs)
    sections["reward"] = {"mode": mode, "overlap_penalty": -0.3}
    sections["users"] = {"count": 30}
    if track:
        sections["users"]["mobility"] = {"model": "gauss_markov", "speed": 15.0, "alpha": 0.5}
    return WorldRules.from_scenario(radio_scenario(**sections))


def sub_world(world: WorldState, team: list[int]) -> WorldState:
    """A copy of the world with only the UAVs ``team`` (in this order)."""
    w = copy.deepcopy(world)
    for name in ("pos", "nodes", "level", "last_cov", "last_revisit"):
        values = getattr(w, name)
        if values:
            setattr(w, name, [values[j] for j in team])
    return w


def stepped(rules: WorldRules, world: WorldState, team: list[int], acts: dict[int, int], k: int):
    """UAV k's reward for each of its actions, the team stepping with ``acts``."""
    base = sub_world(world, team)
    out = []
    for a in range(rules.n_actions):
        w = copy.deepcopy(base)
        r = rules.step(w, [a if j == k else acts[j] for j in team])
        out.append(r.total[team.index(k)])
    return out


@given(
    seed=st.integers(0, 2**31 - 1),
    k=st.integers(1, 3),
    levels=st.booleans(),
    capacity=st.sampled_from([None, 1, 4]),
    mode=st.sampled_from(["individual", "team"]),
    los=st.sampled_from(["mean", "random"]),
    track=st.booleans(),
    start=st.sampled_from(["center", "random"]),  # center: UAVs compete for the same users
    warmup=st.integers(0, 5),
)
def test_action_rewards_equal_step_for_every_action(
    seed, k, levels, capacity, mode, los, track, start, warmup
):
    rules = rules_for(k, levels, capacity, mode, los, track, start)
    rng = np.random.default_rng(seed)
    world = rules.reset(rng)
    for _ in range(warmup):
        rules.step(world, rng.integers(0, rules.n_actions, size=k).tolist())
    acts = {j: int(a) for j, a in enumerate(rng.integers(0, rules.n_actions, size=k))}
    for i in range(k):
        alone = rules.action_rewards(world, i)
        assert len(alone) == rules.n_actions
        assert alone == stepped(rules, world, [i], acts, i)  # greedy: alone
        before = {j: acts[j] for j in range(i)}  # greedy-seq: those that decided before
        assert rules.action_rewards(world, i, before) == stepped(
            rules, world, sorted([*before, i]), acts, i
        )
        every = {j: acts[j] for j in range(k) if j != i}  # a UAV after i serves after it
        assert rules.action_rewards(world, i, every) == stepped(
            rules, world, list(range(k)), acts, i
        )
