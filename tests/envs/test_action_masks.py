"""Action masks (``observation.action_mask``): dict observations and ``info`` masks in the
parallel env, the AEC env and the Gymnasium env, equal to the slot's legal actions; off by
default, where every observation and ``info`` is as before."""

from __future__ import annotations

import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium import spaces
from pettingzoo.test import api_test

import uavmulti
from uavmulti.envs.coverage import CoverageParallelEnv
from uavmulti.envs.gym_env import CoverageEnv
from uavmulti.scenario import ScenarioError, load_scenario
from uavmulti.sim.legality import legal_actions

RADIO = "radio/urban_levels"  # three altitude levels: 11 actions


def _legal(env: CoverageParallelEnv) -> np.ndarray:
    w = env.world
    assert w is not None
    return legal_actions(np.array(w.pos), np.array(w.level), env.lattice.n, env.rules.n_levels)


def test_off_by_default_nothing_changes():
    plain = uavmulti.parallel_env("paper/large_var_k4", n_uavs=2, slots=6)
    assert not plain.masked and load_scenario("paper/large_var_k4").observation.action_mask is False
    obs, infos = plain.reset(seed=3)
    assert isinstance(plain.observation_space("uav_0"), spaces.Box)
    assert all(isinstance(o, np.ndarray) for o in obs.values()) and infos == {
        "uav_0": {},
        "uav_1": {},
    }
    _, _, _, _, infos = plain.step({"uav_0": 7, "uav_1": 1})
    assert set(infos["uav_0"]) == {"new_users", "new_point", "fairness", "penalty", "overlap"}


@pytest.mark.parametrize("name", ["paper/large_var_k4", RADIO, "radio/urban_capacity"])
def test_masks_are_the_legal_actions_at_reset_and_every_step(name):
    """Random legal and illegal actions for a whole episode from random starts: each UAV's
    mask (in its observation and its info, the same array) equals its legal actions, and the
    observation inside the dict is the unmasked env's."""
    env = uavmulti.parallel_env(name, n_uavs=3, action_mask=True, start="random", slots=25)
    plain = uavmulti.parallel_env(name, n_uavs=3, start="random", slots=25)
    obs, infos = env.reset(seed=5)
    ref, _ = plain.reset(seed=5)
    rng = np.random.default_rng(0)
    space = env.observation_space("uav_0")
    seen_refused = 0
    while env.agents:
        want = _legal(env)
        for i, a in enumerate(env.agents):
            m = obs[a]["action_mask"]
            assert m.dtype == np.int8 and m.shape == (env.n_actions,) and not m.flags.writeable
            assert m.tolist() == want[i].astype(int).tolist()
            assert infos[a]["action_mask"] is m
            assert env.action_mask(a).tolist() == m.tolist()
            np.testing.assert_array_equal(obs[a]["observation"], ref[a])
            assert space.contains(obs[a])
        acts = {a: int(rng.integers(env.n_actions)) for a in env.agents}
        obs, _, _, _, infos = env.step(acts)
        ref, _, _, _, ref_infos = plain.step(acts)
        for a in acts:  # the same world: the same reward terms, penalties included
            assert {k: v for k, v in infos[a].items() if k != "action_mask"} == ref_infos[a]
            seen_refused += ref_infos[a]["penalty"] != 0.0
    assert seen_refused > 0  # the episode met refused moves, so the masks had 0s to check


def test_the_mask_changes_at_the_top_and_bottom_levels():
    env = uavmulti.parallel_env(RADIO, action_mask=True)
    obs, _ = env.reset(seed=0)
    levels = env.rules.n_levels
    for _ in range(levels):  # climb to the top: the climb is masked off there
        obs, *_ = env.step({"uav_0": 9})
    assert env.world.level == [levels - 1]
    assert obs["uav_0"]["action_mask"].tolist() == [1] * 9 + [0, 1]
    for _ in range(levels):
        obs, *_ = env.step({"uav_0": 10})
    assert env.world.level == [0] and obs["uav_0"]["action_mask"].tolist() == [1] * 9 + [1, 0]


def test_a_corner_masks_the_moves_out_of_the_area():
    env = uavmulti.parallel_env("paper/large_var_k4", action_mask=True, start=[[0, 0]])
    obs, infos = env.reset(seed=0)
    # south-west corner: stay, N, NE, E legal; SE, S, SW, W, NW leave the area
    assert infos["uav_0"]["action_mask"].tolist() == [1, 1, 1, 1, 0, 0, 0, 0, 0]


def test_the_dict_space_is_built_once_and_shared():
    env = uavmulti.parallel_env("multi/k4_two_uavs", action_mask=True)
    space = env.observation_space("uav_0")
    assert isinstance(space, spaces.Dict) and set(space.spaces) == {"observation", "action_mask"}
    assert all(env.observation_space(a) is space for a in env.possible_agents)
    assert space["observation"] is env.obs_mode.space
    assert space["action_mask"] == spaces.Box(0, 1, (9,), np.int8)


def test_the_option_is_a_strict_boolean():
    with pytest.raises(ScenarioError, match="action_mask"):
        load_scenario("paper/large_var_k4").replace(action_mask="yes")
    scn = load_scenario("paper/large_var_k4").replace(observation__action_mask=True)
    assert scn.observation.action_mask is True


def test_the_aec_env_carries_the_masks_in_its_infos_and_observations():
    """PettingZoo's parallel→AEC conversion keeps the parallel env's infos: each agent's
    ``infos`` mask is its legal actions in the state it acts in."""
    aec = uavmulti.env(RADIO, n_uavs=2, action_mask=True, slots=12, start="random")
    aec.reset(seed=1)
    par = aec.unwrapped
    rng = np.random.default_rng(1)
    steps = 0
    for agent in aec.agent_iter():
        obs, _, term, trunc, info = aec.last()
        if term or trunc:
            aec.step(None)
            continue
        i = par.possible_agents.index(agent)
        want = _legal(par)[i].astype(int).tolist()
        assert info["action_mask"].tolist() == want == obs["action_mask"].tolist()
        legal = np.flatnonzero(info["action_mask"])
        aec.step(int(rng.choice(legal)))
        steps += 1
    assert steps == 2 * 12


@pytest.mark.parametrize("name", ["multi/k4_two_uavs", RADIO])
def test_aec_api_with_masks(name):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        api_test(uavmulti.env(name, n_uavs=2, slots=15, action_mask=True), num_cycles=35)


def test_gymnasium_env_masks():
    from gymnasium.utils.env_checker import check_env

    plain = CoverageEnv("paper/large_var_k4", start=[[1000, 1000]], slots=5)
    obs, info = plain.reset(seed=0)
    assert info == {} and isinstance(obs, np.ndarray)
    # the method sb3-contrib's MaskablePPO calls: bools, with or without the option
    assert plain.action_masks().tolist() == [True] + [False] * 4 + [True] * 3 + [False]  # NE corner
    masked = gymnasium.make(
        "uavmulti/Coverage-v0", scenario=RADIO, slots=8, action_mask=True
    ).unwrapped
    check_env(masked, skip_render_check=True)
    obs, info = masked.reset(seed=2)
    assert masked.observation_space.contains(obs)
    assert obs["action_mask"].tolist() == info["action_mask"].tolist()
    assert masked.action_masks().tolist() == (obs["action_mask"] == 1).tolist()
    obs2, *_ = masked.step(9)
    assert obs2["observation"] is not obs["observation"]
    assert obs2["action_mask"].flags.writeable  # the caller's own copies


def test_a_family_env_with_masks():
    env = CoverageParallelEnv("families/mixed", action_mask=True)
    for seed in range(3):
        obs, infos = env.reset(seed=seed)
        while env.agents:
            want = _legal(env)
            for i, a in enumerate(env.agents):
                assert obs[a]["action_mask"].tolist() == want[i].astype(int).tolist()
                assert infos[a]["action_mask"] is obs[a]["action_mask"]
            obs, _, _, _, infos = env.step({a: 1 for a in env.agents})
