"""A UAV's capacity (uavmulti.sim.capacity.serve) and its effect on a slot (WorldRules.step)."""

from __future__ import annotations

import numpy as np
import pytest
from radio_worlds import hand_world, radio_scenario

from uavmulti.sim.capacity import serve
from uavmulti.sim.step import WorldRules

#: Five users 10, 20, 30, 40 and 45 m from the hover point (500, 500), so inside R = 50 m.
CROWD = np.array([[510.0, 500.0], [500.0, 520.0], [470.0, 500.0], [500.0, 460.0], [545.0, 500.0]])
CENTRE = (10, 10)


def bits(*users: int) -> int:
    return sum(1 << u for u in users)


def test_serve_nearest_first_then_the_next_uav():
    uav = np.array([[500.0, 500.0], [500.0, 500.0]])
    every = bits(0, 1, 2, 3, 4)
    assert serve([every, every], 0, 2, CROWD, uav) == [bits(0, 1), bits(2, 3)]
    assert serve([every, every], 0, 5, CROWD, uav) == [every, 0]  # room for all: UAV 0 serves
    assert serve([every], 0, 1, CROWD, uav[:1]) == [bits(0)]


def test_serve_new_users_first_then_nearest():
    uav = np.array([[500.0, 500.0]])
    every = bits(0, 1, 2, 3, 4)
    # users 0..2 were covered before: the new ones (3, 4) first, then the nearest old one (0)
    assert serve([every], bits(0, 1, 2), 3, CROWD, uav) == [bits(0, 3, 4)]
    # more new ones than room: the nearest new ones
    assert serve([every], bits(0), 2, CROWD, uav) == [bits(1, 2)]


def test_serve_ties_by_user_index_and_full_uav_leaves_users_to_the_next():
    users = np.array([[530.0, 500.0], [500.0, 530.0], [470.0, 500.0], [600.0, 500.0]])
    uav = np.array([[500.0, 500.0], [600.0, 500.0]])
    # users 0, 1, 2 are 30 m from UAV 0 (ties: lower index); UAV 1 gets user 2 (UAV 0 is full)
    # and user 3 (on it)
    assert serve([bits(0, 1, 2), bits(0, 2, 3)], 0, 2, users, uav) == [bits(0, 1), bits(2, 3)]


def two_uavs(capacity: int, mode: str = "individual"):
    scn = radio_scenario(uavs={"count": 2, "capacity": capacity}, reward={"mode": mode})
    rules = WorldRules.from_scenario(scn)
    assert rules.capacity == capacity and rules.radius == 50.0 and rules.n_actions == 9
    return rules, hand_world(rules, CROWD, [CENTRE, CENTRE])


def test_two_uavs_share_a_crowd_hand_worked():
    """5 users in range of both UAVs, C = 2: UAV 0 serves the 2 nearest, UAV 1 the next 2, one
    user is left out; next slot the left-out user is served first."""
    rules, world = two_uavs(2)
    r = rules.step(world, [0, 0])
    assert world.last_cov == [bits(0, 1), bits(2, 3)] and r.covered_now == bits(0, 1, 2, 3)
    assert r.new_users == [2.0, 2.0] and world.curve == [4]
    assert r.fairness == [0.8, 0.8]  # c = (1, 1, 1, 1, 0): 4² / (5·4)
    assert r.total == [2.0 + 0.2 + 0.8] * 2
    r = rules.step(world, [0, 0])
    # UAV 0: user 4 (never served) first, then the nearest old one (0); UAV 1: nearest of 1..3
    assert world.last_cov == [bits(0, 4), bits(1, 2)] and world.curve == [4, 5]
    f = 8.0**2 / (5 * (4 + 4 + 4 + 1 + 1))  # c = (2, 2, 2, 1, 1)
    assert r.new_users == [1.0, 0.0] and r.fairness == [f, f]
    assert r.total == [1.0 + f, f]
    assert world.tally.counts().tolist() == [2, 2, 2, 1, 1]


def test_capacity_serves_each_user_once_even_with_room():
    """With a capacity a user is served by one UAV only (the lowest-indexed with room): the
    shared new users are UAV 0's, not split."""
    rules, world = two_uavs(10)
    r = rules.step(world, [0, 0])
    assert world.last_cov == [bits(0, 1, 2, 3, 4), 0] and r.new_users == [5.0, 0.0]
    uncapped = WorldRules.from_scenario(radio_scenario(uavs={"count": 2}))
    world = hand_world(uncapped, CROWD, [CENTRE, CENTRE])
    assert uncapped.step(world, [0, 0]).new_users == [2.5, 2.5]


@pytest.mark.parametrize("mode", ["individual", "team"])
def test_capacity_credit_modes(mode):
    rules, world = two_uavs(2, mode)
    r = rules.step(world, [0, 0])
    assert r.new_users == ([2.0, 2.0] if mode == "individual" else [4.0, 4.0])


def test_capacity_with_one_uav_caps_the_distinct_users():
    scn = radio_scenario(uavs={"capacity": 3})
    rules = WorldRules.from_scenario(scn)
    world = hand_world(rules, CROWD, [CENTRE])
    for expect in ([3], [3, 5], [3, 5, 5]):
        rules.step(world, [0])
        assert world.curve == expect
    assert [b.bit_count() for b in world.newly] == [3, 2, 0]
