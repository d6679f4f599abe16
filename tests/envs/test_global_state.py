"""Batteries (``uavs.energy``) as the agents and critics see them: the battery fraction in every
observation mode (:mod:`uavmulti.envs.observations`), in ``state()``
(:mod:`uavmulti.envs.global_state`) and in the results; every space unchanged without them."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from pettingzoo.test import api_test, parallel_api_test

import uavmulti
from uavmulti.analysis.evaluation import episode_record, run_episode
from uavmulti.envs.coverage import CoverageParallelEnv
from uavmulti.envs.demand import demand_layout
from uavmulti.envs.demand_pyramid import pyramid_layout
from uavmulti.policies import make_policy

MODES = ("paper", "team", "map", "demand", "demand_pyramid")
#: 1.5 Wh = 5400 J on 100 m cells at 10 m/s: a stay draws 1684.9 J, an axial move 1260.34 J
BATTERY = {"uavs__energy": {"battery_wh": 1.5}}
STAY, AXIAL = 10 * 168.49, 1260.3375118


def _env(mode: str, energy: bool, k: int = 3, **extra) -> CoverageParallelEnv:
    over = {**BATTERY, **extra} if energy else extra
    return CoverageParallelEnv("multi/k4_two_uavs", n_uavs=k, obs=mode, slots=8, **over)


#: The observation shapes without batteries (3 UAVs, the paper's lattice): as before.
SHAPES = {
    "paper": (10, 5),
    "team": (10, 10),
    "map": (5, 21, 21),
    "demand": (734,),
    "demand_pyramid": (1033,),
}


@pytest.mark.parametrize("mode", MODES)
def test_spaces_without_batteries_are_unchanged(mode):
    env = _env(mode, energy=False)
    assert env.observation_space("uav_0").shape == SHAPES[mode]
    assert env.state_space.shape == (2 * 3 + 2 + 221,)


@pytest.mark.parametrize("mode", MODES)
def test_every_mode_shows_the_battery_fraction_last(mode):
    """uav_0 stays (draws 1684.9 J), uav_1 moves E (1260.34 J), uav_2 moves N."""
    env = _env(mode, energy=True)
    space = env.observation_space("uav_0")
    assert all(env.observation_space(a) is space for a in env.possible_agents)
    extra = {"paper": (10, 6), "team": (10, 13), "map": (6, 21, 21)}
    assert space.shape == extra.get(mode, (SHAPES[mode][0] + 1,))
    obs, _ = env.reset(seed=0)
    want = [1.0, 1.0, 1.0]
    for _ in range(2):
        for i, a in enumerate(env.agents):
            assert space.contains(obs[a])
            _check_battery(mode, obs[a], i, want)
        obs, *_ = env.step({"uav_0": 0, "uav_1": 3, "uav_2": 1})
        want = [w - d / 5400 for w, d in zip(want, (STAY, AXIAL, AXIAL), strict=True)]


def _check_battery(mode: str, ob: np.ndarray, i: int, want: list[float]) -> None:
    own = np.float32(want[i])
    if mode == "paper":
        assert ob[-1, -1] == pytest.approx(own, abs=1e-6)
    elif mode == "team":  # own, then the teammates' (their order: the next test)
        row = ob[-1]
        assert row[-3] == pytest.approx(own, abs=1e-6)
        others = sorted(want[j] for j in range(3) if j != i)
        assert sorted(row[-2:].tolist()) == pytest.approx(others, abs=1e-6)
    elif mode == "map":
        assert np.all(ob[-1] == ob[-1, 0, 0]) and ob[-1, 0, 0] == pytest.approx(own, abs=1e-6)
    else:
        lay = demand_layout(20, energy=True) if mode == "demand" else pyramid_layout(True)
        assert lay["battery"].start == len(ob) - 1
        assert ob[-1] == pytest.approx(own, abs=1e-6)


def test_the_team_row_lists_teammates_batteries_in_the_order_of_their_positions():
    """uav_0 stays at the centre, uav_1 moves N once, uav_2 E twice: from uav_0 the nearest is
    uav_1 (100 m), then uav_2 (200 m); the batteries follow that order."""
    env = _env("team", energy=True)
    env.reset(seed=0)
    env.step({"uav_0": 0, "uav_1": 1, "uav_2": 3})
    obs, *_ = env.step({"uav_0": 0, "uav_1": 0, "uav_2": 3})
    e = [5400 - 2 * STAY, 5400 - AXIAL - STAY, 5400 - 2 * AXIAL]
    row = obs["uav_0"][-1]
    assert row[5:9].tolist() == pytest.approx([0.0, 0.1, 0.2, 0.0])
    assert row[-3:].tolist() == pytest.approx([e[0] / 5400, e[1] / 5400, e[2] / 5400], abs=1e-6)
    row = obs["uav_2"][-1]  # from uav_2: uav_0 (200 m) and uav_1 (223.6 m)
    assert row[-3:].tolist() == pytest.approx([e[2] / 5400, e[0] / 5400, e[1] / 5400], abs=1e-6)


def test_state_holds_every_uav_battery_fraction_after_the_altitudes():
    env = _env("paper", energy=True)
    k, p = 3, 221
    assert env.state_space.shape == (2 * k + 2 + p + k,)
    env.reset(seed=0)
    assert env.state()[-k:].tolist() == [1.0, 1.0, 1.0]
    env.step({"uav_0": 0, "uav_1": 3, "uav_2": 1})
    s = env.state()
    assert env.state_space.contains(s)
    want = [(5400 - STAY) / 5400, (5400 - AXIAL) / 5400, (5400 - AXIAL) / 5400]
    assert s[-k:].tolist() == pytest.approx(want, abs=1e-6)
    assert s[2 * k + 1] == pytest.approx(sum(want) / 3, abs=1e-6)  # the mean, as before
    lv = CoverageParallelEnv("radio/urban_levels", n_uavs=2, slots=4, **BATTERY)
    assert lv.state_space.shape == (2 * 2 + 2 + 221 + 2 + 2,)
    lv.reset(seed=0)
    s = lv.state()
    assert s[-4:-2].tolist() == pytest.approx([60 / 140] * 2) and s[-2:].tolist() == [1.0, 1.0]


@pytest.mark.parametrize("mode", ["paper", "team", "demand_pyramid"])
def test_the_api_tests_pass_with_batteries(mode):
    env = CoverageParallelEnv(
        "multi/k4_two_uavs", obs=mode, slots=12, **{"uavs__energy": {"battery_wh": 0.8}}
    )
    parallel_api_test(env, num_cycles=15)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        api_test(uavmulti.env("multi/k4_two_uavs", obs=mode, slots=12, **BATTERY), num_cycles=15)


def test_the_results_have_each_uav_energy_fields():
    """Two UAVs, 1 Wh (3600 J): whatever greedy does, the third slot empties a battery (a slot
    draws 1260–1685 J), so each UAV is landed from slot 4 of the 6."""
    env = CoverageParallelEnv("multi/k4_two_uavs", slots=6, **{"uavs__energy": {"battery_wh": 1.0}})
    rec = episode_record(run_episode(env, make_policy("greedy"), 0))
    keys = ["energy_used_j", "energy_left_j", "landed_slot", "landed_slots"]
    assert [k for k in rec if k in keys or k == "energy_charged_j"] == keys
    assert rec["energy_used_j"] == [3600.0, 3600.0] and rec["energy_left_j"] == [0.0, 0.0]
    assert rec["landed_slot"] == [4, 4] and rec["landed_slots"] == [3, 3]
    plain = episode_record(
        run_episode(CoverageParallelEnv("multi/k4_two_uavs", slots=6), make_policy("greedy"), 0)
    )
    assert not any(k.startswith(("energy", "landed")) for k in plain)


def test_the_results_of_a_world_with_charging_points():
    """Charging at the start: a UAV that only stays there never drains, charges nothing (it is
    full) and never lands."""
    scn = {"uavs__energy": {"battery_wh": 1.0, "charging_points": [[500, 500]], "charge_w": 50}}
    env = CoverageParallelEnv("multi/k4_two_uavs", slots=6, **scn)
    stay = make_policy("random")
    stay.act = lambda env, obs: dict.fromkeys(env.agents, 0)  # type: ignore[method-assign]
    rec = episode_record(run_episode(env, stay, 0))
    assert rec["energy_used_j"] == [0.0, 0.0] and rec["energy_left_j"] == [3600.0, 3600.0]
    assert rec["energy_charged_j"] == [0.0, 0.0]
    assert rec["landed_slot"] == [None, None] and rec["landed_slots"] == [0, 0]
