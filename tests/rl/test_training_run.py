"""A training run resolved once: scenario, team sizes, budget, device, folder, probe envs."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Any

import pytest

import uavmulti.envs.coverage as coverage
import uavmulti.rl.artifacts as artifacts
import uavmulti.rl.config as config
import uavmulti.rl.training_run as training_run
from uavmulti.rl.artifacts import model_metadata
from uavmulti.rl.config import copy_teams, preset, training_budget, training_only
from uavmulti.rl.training_run import resolve_run


def test_a_family_with_every_team_size_is_resolved_once(monkeypatch) -> None:
    """The scenario file is read once; every later step gets the loaded family. (The preset
    reads it first, to see whether the family's lattice varies.)"""
    cfg = preset("generalist", scenario="families/mixed", n_envs=6, timesteps=600, device="cpu")
    reads: list[Any] = []
    for module in (config, training_run, artifacts, coverage):
        real = module.load_scenario

        def counting(src: Any, real: Any = real) -> Any:
            if isinstance(src, str | Path):
                reads.append(src)
            return real(src)

        monkeypatch.setattr(module, "load_scenario", counting)
    run = resolve_run(cfg)
    model_metadata(run.cfg, run.env, base=run.scenario)
    envs = run.probe_envs()
    assert reads == ["families/mixed"]
    assert run.teams == (1, 2, 3, 4, 1, 2)
    assert run.demo_teams == [1, 2, 3, 4]
    assert run.probe_team == 1 and run.env.n_uavs == 1
    assert [e.n_uavs for e in envs[:5]] == [1, 2, 3, 4, 1] and len(envs) == cfg.probe_episodes
    assert run.budget == 600 and run.device == "cpu"
    assert run.folder == Path("runs") / f"{run.scenario.name.replace('/', '_')}__dqn-mlp__0"


def test_a_budget_in_episodes_caps_the_copies_and_counts_the_scenarios_slots() -> None:
    cfg = training_only(
        "default", scenario="paper/small_var_k4", episodes=3, overrides={"slots": 20}
    )
    run = resolve_run(cfg)
    assert cfg.n_envs == 4 and run.cfg.n_envs == 3  # no more copies than episodes
    assert run.teams is None and run.probe_team is None and run.demo_teams == [1]
    assert run.budget == training_budget(run.cfg, 20, 1) == 3 * 20
    assert run.title == "paper/small_var_k4: dqn-mlp"
    assert copy_teams(run.cfg, run.scenario) is None


def test_bad_runs_are_refused_in_one_line_before_anything_is_built(tmp_path) -> None:
    with pytest.raises(ValueError, match=r"^n_uavs: the family 'families/mixed' draws 1–4 UAVs"):
        resolve_run(preset("default", scenario="families/mixed", out=str(tmp_path / "r")))
    with pytest.raises(ValueError, match="slotz"):
        resolve_run(preset("default", overrides={"slotz": 3}, out=str(tmp_path / "r")))
    assert not (tmp_path / "r").exists()


def test_probes_also_fly_the_worlds_demonstrated_beside_the_training_one() -> None:
    cfg = preset("generalist", scenario="families/mixed", n_envs=4, probe_episodes=5,
                 demo_also=["families/paper_like", "multi/k8_four_uavs"], demo_also_probes=3)  # fmt: skip
    envs = resolve_run(cfg).probe_envs()
    assert len(envs) == 5 + 2 * 3
    assert [e.scenario.name.split("#")[0] for e in envs[5:]] == ["families/paper_like"] * 3 + [
        "multi/k8_four_uavs"
    ] * 3
    assert [e.n_uavs for e in envs] == [1, 2, 3, 4, 1, 1, 1, 1, 4, 4, 4]
    assert {e.scenario.observation.mode for e in envs} == {cfg.obs}
    # without probes of their own: the training scenario's alone; probes on no world: refused
    assert len(resolve_run(replace(cfg, demo_also_probes=0)).probe_envs()) == 5
    with pytest.raises(ValueError, match=r"^demo_also_probes: needs worlds to probe"):
        resolve_run(replace(cfg, demo_also=[]))
