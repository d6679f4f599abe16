"""Team scenarios: the tight 8-cluster, 4-UAV scenario (benchmarks/multi_quality.py) and the UAVs
of every bundled team scenario seeing different observations from the start."""

from __future__ import annotations

import importlib.util
import json
import sys
from pathlib import Path

import numpy as np
import pytest
from pettingzoo.test import parallel_api_test, parallel_seed_test

import uavmulti
from uavmulti import load_scenario
from uavmulti.envs.observations import identical_observations
from uavmulti.sim.users import mixture_of

NAME = "multi/k8_four_uavs_tight"
BENCH = Path(__file__).resolve().parents[2] / "benchmarks" / "multi_quality.py"


def _bench():
    """benchmarks/multi_quality.py as a module (its folder on the path while it loads, as when
    it runs: it imports the folder's ``_timing``)."""
    spec = importlib.util.spec_from_file_location("multi_quality", BENCH)
    mod = importlib.util.module_from_spec(spec)
    sys.path.insert(0, str(BENCH.parent))
    try:
        spec.loader.exec_module(mod)
    finally:
        sys.path.remove(str(BENCH.parent))
    return mod


def test_tight_scenario_passes_the_parallel_api_with_its_own_four_uavs():
    scn = load_scenario(NAME)
    assert (scn.uavs.count, scn.uavs.slots) == (4, 20)
    env = uavmulti.parallel_env(NAME)
    assert env.n_uavs == 4
    parallel_api_test(env, num_cycles=scn.uavs.slots + 2)
    parallel_seed_test(lambda: uavmulti.parallel_env(NAME), num_cycles=scn.uavs.slots)


def test_tight_scenario_has_the_clusters_of_paper_large_var_k8():
    ours, paper = mixture_of(load_scenario(NAME)), mixture_of(load_scenario("paper/large_var_k8"))
    np.testing.assert_allclose(ours.means, paper.means)
    np.testing.assert_allclose(ours.weights, paper.weights)
    np.testing.assert_allclose(ours.sigmas, 10.0)  # σ² = 100 m², read literally


def test_uavs_start_together_at_the_centre_and_quadrants_override_it():
    env = uavmulti.parallel_env(NAME)
    env.reset(seed=0)
    np.testing.assert_allclose(env.world.pos_array() * env.lattice.half, [[500, 500]] * 4)
    mod = _bench()
    over = mod.start_override("quadrants", 1000.0, 4)
    env = uavmulti.parallel_env(NAME, **over)
    env.reset(seed=0)
    xy = env.world.pos_array() * env.lattice.half
    np.testing.assert_allclose(xy, [[250, 250], [750, 250], [250, 750], [750, 750]])
    with pytest.raises(ValueError, match="quadrants"):
        mod.start_override("quadrants", 1000.0, 3)


def test_benchmark_baselines_only_writes_its_table(tmp_path):
    mod = _bench()
    out = tmp_path / "q"
    rc = mod.main(
        ["--no-train", "--eval-episodes", "3", "--starts", "scenario,quadrants", "--out", str(out)]
    )
    assert rc == 0
    data = json.loads((out / "quality.json").read_text())
    assert set(data["results"]) == {"scenario", "quadrants"}
    for rows in data["results"].values():
        assert set(rows) == {"greedy-seq", "greedy", "random"}
        assert all(0 <= r["distinct_users"] <= 100 for r in rows.values())
    table = (out / "quality.md").read_text()
    assert table.count("| quadrants |") == 3 and table.count("| scenario |") == 3
    assert mod.main(["--scenario", "no/such_scenario", "--no-train", "--out", str(out)]) == 2


# ----------------------------------------------------------------------------- UAVs split up
TEAM_SCENARIOS = [n for n in uavmulti.bundled_scenarios() if load_scenario(n).uavs.count > 1]


def test_there_are_team_scenarios_that_start_together():
    together = [n for n in TEAM_SCENARIOS if load_scenario(n).uavs.start == "center"]
    assert {"multi/k4_two_uavs", "multi/mobile_k4_three_uavs", NAME} <= set(together)


@pytest.mark.parametrize("name", TEAM_SCENARIOS)
def test_initial_observations_of_different_uavs_differ(name):
    env = uavmulti.parallel_env(name)
    for seed in (0, 1):
        obs, _ = env.reset(seed=seed)
        assert len(obs) > 1
        assert identical_observations(obs) == [], name
        # and after a slot in which every UAV takes the same action
        obs, *_ = env.step(dict.fromkeys(env.agents, 0))
        assert identical_observations(obs) == [], name


def test_identical_observations_finds_the_pairs():
    a, b = np.zeros((2, 3), np.float32), np.ones((2, 3), np.float32)
    obs = {"uav_0": a, "uav_1": b, "uav_2": a.copy(), "uav_3": -a, "uav_4": b + 0}
    # -0.0 equals 0.0; pairs in agent order
    assert identical_observations(obs) == [
        ("uav_0", "uav_2"),
        ("uav_0", "uav_3"),
        ("uav_1", "uav_4"),
        ("uav_2", "uav_3"),
    ]
    assert identical_observations({"uav_0": a, "uav_1": a[:1]}) == []  # shapes differ
    assert identical_observations({"uav_0": a}) == []
    # the paper observation of a shared start is what the team scenarios moved away from
    env = uavmulti.parallel_env("multi/k4_two_uavs", obs="paper")
    obs, _ = env.reset(seed=0)
    assert identical_observations(obs) == [("uav_0", "uav_1")]
