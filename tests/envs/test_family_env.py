"""The env on a scenario family: a scenario drawn per reset, PettingZoo API, seeding, the CLI."""

from __future__ import annotations

import copy
import warnings
from pathlib import Path

import numpy as np
import pytest
from pettingzoo.test import parallel_api_test, parallel_seed_test

from uavmulti.analysis.results import load_results
from uavmulti.cli.app import main
from uavmulti.envs.coverage import CoverageParallelEnv
from uavmulti.scenario import ScenarioFamily, load_scenario

MIXED = "families/mixed"


def _play(env: CoverageParallelEnv, seed: int | None, acts: np.ndarray) -> list[int]:
    env.reset(seed=seed)
    t = 0
    while env.agents:
        env.step({a: int(acts[t, i]) for i, a in enumerate(env.agents)})
        t += 1
    assert env.world is not None
    return list(env.world.curve)


def test_each_reset_draws_the_scenario_of_its_seed() -> None:
    env = CoverageParallelEnv(MIXED)
    fam = load_scenario(MIXED)
    assert isinstance(fam, ScenarioFamily) and env.family == fam
    acts = np.random.default_rng(1).integers(0, 9, size=(80, 4))
    seen = set()
    for seed in range(12):
        curve = _play(env, seed, acts)
        drawn = fam.draw(seed)
        assert env.scenario == drawn and env.scenario.name == f"{MIXED}#{seed}"
        assert (env.n_uavs, env.n_users, env.slots) == (
            drawn.uavs.count,
            drawn.users.count,
            drawn.uavs.slots,
        )
        assert env.agents == [] and len(curve) == drawn.uavs.slots
        # the same episode as the env of the drawn scenario reset with the same seed
        assert _play(CoverageParallelEnv(drawn), seed, acts) == curve
        seen.add(env.n_uavs)
        info = env.episode_info()
        assert info == {
            "scenario": drawn.name,
            "n_clusters": len(drawn.users.clusters),
            "n_users": drawn.users.count,
            "slots": drawn.uavs.slots,
            "n_uavs": drawn.uavs.count,
        }
    assert len(seen) > 1


def test_spaces_and_agents_are_fixed_by_the_largest_team() -> None:
    env = CoverageParallelEnv(MIXED)
    assert env.possible_agents == ["uav_0", "uav_1", "uav_2", "uav_3"]
    space = env.observation_space("uav_0")
    state_shape = env.state_space.shape
    for seed in range(10):
        obs, infos = env.reset(seed=seed)
        k = env.scenario.uavs.count
        assert env.agents == env.possible_agents[:k] and list(obs) == env.agents == list(infos)
        assert all(env.observation_space(a) is space for a in env.possible_agents)
        assert all(space.contains(np.asarray(o)) for o in obs.values())
        state = env.state()
        assert state.shape == state_shape and not state[2 * k : 8].any()
    with pytest.raises(ValueError, match="not in this episode"):
        env.reset(seed=next(s for s in range(50) if load_scenario(MIXED).draw(s).uavs.count < 4))
        env.step(dict.fromkeys(env.possible_agents, 0))


def test_n_uavs_fixes_the_team_of_every_draw() -> None:
    env = CoverageParallelEnv(MIXED, n_uavs=2, slots=20)
    assert env.possible_agents == ["uav_0", "uav_1"]
    for seed in range(6):
        env.reset(seed=seed)
        assert env.n_uavs == 2 and env.slots == 20 and env.agents == env.possible_agents


def test_reset_without_seed_continues_both_generators() -> None:
    a, b = CoverageParallelEnv(MIXED), CoverageParallelEnv(MIXED)
    a.reset(seed=5)
    b.reset(seed=5)
    names = []
    for _ in range(3):
        a.reset()
        b.reset()
        assert a.scenario == b.scenario and np.array_equal(a.world.xy0, b.world.xy0)
        names.append(a.scenario.name)
    assert names == [f"{MIXED}#5+1", f"{MIXED}#5+2", f"{MIXED}#5+3"]
    c = copy.deepcopy(a)
    a.reset()
    c.reset()
    assert a.scenario == c.scenario and c.family is a.family


def test_pettingzoo_parallel_api_and_seed_tests_on_a_family() -> None:
    with warnings.catch_warnings():
        # a smaller team leaves possible agents that never play: PettingZoo only warns
        warnings.filterwarnings("ignore", message="No agents present but not all")
        parallel_api_test(CoverageParallelEnv(MIXED), num_cycles=100)
        parallel_api_test(CoverageParallelEnv("families/teams", n_uavs=3), num_cycles=100)
    parallel_seed_test(lambda: CoverageParallelEnv(MIXED))
    parallel_seed_test(lambda: CoverageParallelEnv("families/paper_like"))


def test_an_ordinary_scenario_is_untouched() -> None:
    env = CoverageParallelEnv("paper/large_var_k4")
    assert env.family is None and env.episode_info() == {}
    env.reset(seed=0)
    assert env.scenario.name == "paper/large_var_k4"


def test_evaluate_a_family_through_the_cli(tmp_path: Path, capsys) -> None:
    out = tmp_path / "x.json"
    argv = ["evaluate", "families/paper_like", "--policy", "greedy", "--episodes", "20"]
    argv += ["--out", str(out), "--no-progress"]
    assert main(argv) == 0
    res = load_results(out)
    assert res["scenario"] == "families/paper_like" and res["episodes"] == 20
    assert sorted(set(res["per_episode"]["seed"])) == list(range(20))
    first = out.read_bytes()
    assert main(argv) == 0 and out.read_bytes() == first  # reproducible bit for bit
    two = tmp_path / "two.json"
    argv2 = ["evaluate", MIXED, "--policy", "greedy", "--n-uavs", "2", "--episodes", "20"]
    assert main([*argv2, "--out", str(two), "--no-progress"]) == 0
    res2 = load_results(two)
    assert res2["scenario"] == MIXED and res2["family"]["n_uavs"] == {"min": 2, "max": 2}
    assert set(res2["per_episode"]["n_uavs"]) == {2}
    assert len(set(res2["per_episode"]["distinct_users"])) > 1
    capsys.readouterr()
    assert main(["validate", MIXED]) == 0
    line = capsys.readouterr().out.strip()
    assert line.count("\n") == 0 and "1–8 clusters" in line and "1–4 UAVs" in line
