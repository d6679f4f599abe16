"""The world's rules without PettingZoo (uavmulti.sim.step, uavmulti.sim.slot): reset, step and the look-ahead."""

from __future__ import annotations

import copy

import numpy as np
import pytest
from conftest import point_scenario

import uavmulti
from uavmulti.scenario import load_scenario
from uavmulti.sim.rewards import TERM_NAMES, Tally
from uavmulti.sim.step import WorldRules, start_points


@pytest.mark.parametrize("name", ["paper/large_var_k4", "paper/mobile_k4", "multi/k8_four_uavs"])
def test_rules_on_a_copy_of_the_world_replay_the_env(name):
    """A planner's use: copy the env's world, step the copy with the env's rules, compare."""
    env = uavmulti.parallel_env(name, slots=15)
    env.reset(seed=4)
    rng = np.random.default_rng(4)
    while env.agents:
        acts = rng.integers(0, 9, size=env.n_uavs).tolist()
        sim = copy.deepcopy(env.world)
        assert sim.coverage is env.world.coverage  # shared, not copied
        r = env.rules.step(sim, acts)
        _, rew, _, _, info = env.step(dict(zip(env.possible_agents, acts, strict=True)))
        assert list(rew.values()) == r.total
        for i, a in enumerate(env.possible_agents):
            assert [info[a][t] for t in TERM_NAMES] == [getattr(r, t)[i] for t in TERM_NAMES]
        assert (sim.t, sim.pos, sim.curve, sim.tally) == (
            env.world.t,
            env.world.pos,
            env.world.curve,
            env.world.tally,
        )
    with pytest.raises(RuntimeError, match="over"):
        env.rules.step(env.world, [0] * env.n_uavs)


def test_rules_from_scenario_and_seeded_reset():
    scn = load_scenario("multi/k8_four_uavs")
    rules = WorldRules.from_scenario(scn)
    assert (rules.n_uavs, rules.slots, rules.n_users) == (4, 20, scn.users.count)
    assert rules.start_halfcell == ((5, 5), (15, 5), (5, 15), (15, 15))
    a = rules.reset(np.random.default_rng(7))
    b = rules.reset(np.random.default_rng(7))
    assert np.array_equal(a.xy0, b.xy0) and a.pos == b.pos and a.t == 0
    env = uavmulti.parallel_env(scn)
    env.reset(seed=7)
    assert np.array_equal(env.world.xy0, a.xy0)  # the env draws exactly what the rules draw


def test_start_points():
    lat = WorldRules.from_scenario(load_scenario("paper/large_var_k4")).lattice
    assert start_points(point_scenario(), lat, 2) == ((10, 10), (10, 10))
    one = point_scenario(uavs={"start": [[100, 200]]})
    assert start_points(one, lat, 3) == ((2, 4),) * 3
    assert start_points(point_scenario(uavs={"start": "random"}), lat, 2) is None


def test_out_of_area_move_stays_and_is_penalised():
    rules = WorldRules.from_scenario(point_scenario(uavs={"start": [[0, 0]]}))
    world = rules.reset(np.random.default_rng(0))
    r = rules.step(world, [5])  # S from the corner (0, 0): refused
    assert world.pos == [(0, 0)] and r.penalty == [-1.0]
    assert r.new_point == [0.2]  # the corner had not been hovered in a slot before


def test_tally_after_is_add_and_jain_after():
    t = Tally(8)
    for users in (0b1011, 0, 0b0110, 0b1111_0000, 0b1):
        f, after = t.after(users)
        assert after == t.add(users)
        assert f == t.jain_after(users) if users else f == t.jain
        assert after.jain == f
        counts = after.counts()
        assert after.s == counts.sum() and after.s2 == (counts * counts).sum()
        t = after
