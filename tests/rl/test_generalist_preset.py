"""The ``generalist`` preset and training rewards: the preset's settings and the SB3 arguments they
make (in SB3's units), the ``coverage`` training reward changing the training env's reward and
nothing else (probes, metadata, the check of a model against its scenario), and a smoke run on
the ``demand`` observation."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from uavmulti.envs.coverage import CoverageParallelEnv
from uavmulti.policies import make_policy
from uavmulti.rl.artifacts import model_metadata, read_model_metadata, save_model
from uavmulti.rl.config import (
    preset,
    scenario_overrides,
    training_budget,
    training_only,
    training_overrides,
    transitions_per_gradient_step,
)
from uavmulti.rl.dqn import dqn_kwargs
from uavmulti.rl.train import build_model, train_run
from uavmulti.rl.training_reward import TRAINING_REWARDS, training_reward
from uavmulti.rl.training_run import resolve_run
from uavmulti.scenario import ScenarioError


def _demand_exists() -> bool:
    try:
        CoverageParallelEnv("paper/large_var_k4", obs="demand")
    except ScenarioError:
        return False
    return True


def test_the_generalist_preset_is_valid_and_as_documented() -> None:
    cfg = preset("generalist")
    assert cfg.preset == "generalist"
    assert (cfg.obs, cfg.net, cfg.net_arch, cfg.reward) == ("demand", "mlp", [256, 256], "coverage")
    assert (cfg.n_envs, cfg.double_q, cfg.n_steps, cfg.gamma) == (8, True, 3, 0.95)
    assert (cfg.buffer_size, cfg.batch_size, cfg.learning_starts) == (300_000, 256, 5_000)
    assert (cfg.lr, cfg.lr_final) == (5e-4, 5e-5)
    assert (cfg.exploration_initial_eps, cfg.exploration_final_eps) == (0.1, 0.02)
    assert cfg.exploration_fraction == 0.2
    assert (cfg.probe_episodes, cfg.keep_best) == (40, True)
    # it learns from the look-ahead planner first, on every team size of a family
    assert (cfg.demo_episodes, cfg.demo_horizon, cfg.demo_noise) == (800, 2, 0.2)
    assert (cfg.pretrain_steps, cfg.dagger_rounds) == (30_000, 2)
    assert (cfg.pretrain_steps, cfg.demo_batch, cfg.demo_margin, cfg.demo_weight) == (
        30_000,
        64,
        0.8,
        1.0,
    )
    assert cfg.all_teams
    # a budget in transitions: T varies between the episodes of a family
    assert cfg.timesteps == 500_000
    assert training_budget(cfg, slots=44, n_uavs=1) == training_budget(cfg, 67, 4) == 500_000
    # CLI values override the preset, None keeps it; episodes asked for replace the budget
    assert preset("generalist", episodes=20, obs=None).episodes == 20
    assert preset("generalist", episodes=20).timesteps is None
    assert preset("generalist", episodes=20, timesteps=5_000).timesteps == 5_000
    assert preset("generalist", obs=None).obs == "demand"
    assert preset("generalist", obs=None).timesteps == 500_000


def test_the_budget_of_the_other_presets_is_in_episodes_as_before() -> None:
    for name in ("default", "paper"):
        cfg = preset(name)
        assert cfg.timesteps is None
        want = -(-cfg.episodes // cfg.n_envs) * cfg.n_envs * 67 * 2
        assert training_budget(cfg, 67, 2) == want
    assert training_budget(preset("default", episodes=5, n_envs=4), 20, 1) == 8 * 20
    assert training_budget(preset("default", timesteps=123), 20, 3) == 123
    for bad in (0, -5, 2.5, True):
        with pytest.raises(ValueError, match=r"^timesteps: expected a positive number or None"):
            preset("default", timesteps=bad)


def test_the_generalist_sb3_arguments_in_sb3_units() -> None:
    cfg = preset("generalist")
    kw = dqn_kwargs(cfg)
    assert kw["train_freq"] == (1, "step")  # every vector step ...
    assert kw["gradient_steps"] == 1  # ... one gradient step
    assert kw["batch_size"] == 256
    assert kw["target_update_interval"] == 4_000  # transitions over all UAVs and copies
    assert (kw["learning_starts"], kw["buffer_size"], kw["n_steps"]) == (5_000, 300_000, 3)
    assert (kw["gamma"], kw["exploration_fraction"], kw["exploration_final_eps"]) == (
        0.95,
        0.2,
        0.02,
    )
    lr = kw["learning_rate"]
    assert lr(1.0) == pytest.approx(5e-4) and lr(0.0) == pytest.approx(5e-5)
    # one gradient step per 8 transitions with one UAV per copy; with K UAVs per vector step 8K
    assert transitions_per_gradient_step(cfg, 1) == 8
    assert transitions_per_gradient_step(cfg, 4) == 32
    # the default preset: 4 copies, one step of batch 128 per vector step
    assert transitions_per_gradient_step(preset("default"), 1) == 4
    assert transitions_per_gradient_step(preset("paper"), 1) == 1  # gradient_steps None: n_envs


def test_sb3_counts_the_target_update_in_transitions() -> None:
    # the generalist's learning settings on the paper observation (it builds without demand)
    cfg = preset("generalist", obs="paper", buffer_size=1000, tensorboard=False, progress=False)
    model, venv = build_model(cfg)
    assert model.n_envs == 8 and model.train_freq.frequency == 1 and model.gradient_steps == 1
    # SB3 updates the target net every target_update_interval // n_envs vector steps
    assert model.target_update_interval == 4_000
    assert max(model.target_update_interval // model.n_envs, 1) == 500
    assert model.batch_size == 256 and model.n_steps == 3 and model.double_q
    assert [m.out_features for m in model.q_net.q_net if hasattr(m, "out_features")] == [
        256,
        256,
        9,
    ]
    venv.close()


def test_an_unknown_training_reward_is_one_line() -> None:
    with pytest.raises(ValueError, match=r"^reward: unknown training reward 'x' \(known: eq1, "):
        preset("default", reward="x")
    with pytest.raises(ValueError, match=r"^net_arch: expected a list of positive layer sizes"):
        preset("default", net_arch=[256, 0])


def _rewards_of(cfg, actions: list[int]) -> tuple[list[float], list[float], list[dict]]:
    """Rewards of the training vector env and of the plain env (its info terms too) on the same
    episode (seed cfg.seed) and actions."""
    model, venv = build_model(cfg)
    venv.reset()
    train_r = [float(venv.step(np.array([a]))[1][0]) for a in actions]
    venv.close()
    env = CoverageParallelEnv(cfg.scenario, **scenario_overrides(cfg))
    env.reset(seed=cfg.seed)
    plain_r, terms = [], []
    for a in actions:
        _, r, _, _, info = env.step({"uav_0": a})
        plain_r.append(float(r["uav_0"]))
        terms.append(info["uav_0"])
    return train_r, plain_r, terms


def test_the_coverage_reward_changes_the_training_reward_only(tmp_path: Path) -> None:
    base = dict(n_envs=1, overrides={"slots": 20}, tensorboard=False, progress=False, seed=4)
    actions = [1] * 14 + [0, 3, 3, 5, 5, 5]  # up to the area's edge (refused moves), then back
    eq1 = preset("default", **base)
    cov = preset("default", reward="coverage", **base)
    # eq1: the training env's rewards are the scenario's
    train_r, plain_r, terms = _rewards_of(eq1, actions)
    assert train_r == pytest.approx(plain_r, abs=1e-6)
    # coverage: new users / 10 - 0.05 per refused move
    train_r, plain_r, terms = _rewards_of(cov, actions)
    refused = [t["penalty"] < 0 for t in terms]
    assert any(refused) and any(t["new_users"] > 0 for t in terms)
    assert any(t["new_point"] > 0 or t["fairness"] > 0 for t in terms)  # eq1 terms left out
    want = [t["new_users"] / 10 - 0.05 * r for t, r in zip(terms, refused, strict=True)]
    assert train_r == pytest.approx(want, abs=1e-6)
    assert train_r != pytest.approx(plain_r, abs=1e-6)
    # ... and nothing else: the probes and the model's scenario are the scenario as it is
    assert training_overrides(cov) == {"slots": 20, **TRAINING_REWARDS["coverage"].overrides}
    assert scenario_overrides(cov) == scenario_overrides(eq1) == {"slots": 20}
    assert resolve_run(cov).env.scenario == resolve_run(eq1).env.scenario
    env = resolve_run(cov).env
    meta = model_metadata(cov, env)
    assert meta["overrides"] == {"slots": 20}
    assert meta["train_reward"] == training_reward("coverage").record()
    assert meta["train_reward"]["scale"] == 0.1
    model, venv = build_model(cov)
    path = save_model(model, tmp_path / "model.zip", {**meta, "timesteps": 0})
    venv.close()
    assert read_model_metadata(path)["train_reward"]["name"] == "coverage"
    policy = make_policy("dqn", model=str(path))
    env.reset(seed=0)
    policy.reset(env, 0)  # accepted on the scenario itself, no --allow-other-scenario
    eq1_meta = model_metadata(eq1, resolve_run(eq1).env)
    assert eq1_meta["train_reward"] == {
        "name": "eq1",
        "description": TRAINING_REWARDS["eq1"].description,
        "overrides": {},
        "scale": 1.0,
    }


@pytest.mark.slow
@pytest.mark.skipif(not _demand_exists(), reason="observation mode 'demand' does not exist yet")
def test_a_tiny_generalist_run_on_the_demand_observation(tmp_path: Path) -> None:
    small = dict(
        buffer_size=2_000,
        learning_starts=96,
        target_update_interval=96,
        demo_episodes=2,
        pretrain_steps=20,
    )
    cfg = training_only(
        "generalist",
        overrides={"slots": 12},
        episodes=16,
        eval_every=96,
        probe_episodes=2,
        device="cpu",
        out=str(tmp_path / "run"),
        **small,
    )
    out = train_run(cfg)
    assert out.status == "finished"
    meta = read_model_metadata(out.run / "model.zip")
    assert meta["obs_mode"] == "demand" and meta["preset"] == "generalist"
    assert meta["timesteps"] == 16 * 12 and meta["train_reward"]["name"] == "coverage"
    assert meta["train_device"] == "cpu" and meta["kept_best"]
    env = CoverageParallelEnv("paper/large_var_k4", slots=12, obs="demand")
    obs, _ = env.reset(seed=1)
    policy = make_policy("dqn", model=str(out.run / "model.zip"))
    policy.reset(env, 1)
    assert set(policy.act(env, obs)) == {"uav_0"}


def test_on_a_family_whose_lattice_varies_the_generalist_takes_its_own_values() -> None:
    from uavmulti.rl.config import PRESETS, VARYING_LATTICE, lattice_varies

    assert lattice_varies("families/city") and not lattice_varies("families/mixed")
    assert not lattice_varies("city/metro_6km_k32") and not lattice_varies("no/such/thing")
    city = preset("generalist", scenario="families/city")
    mixed = preset("generalist", scenario="families/mixed")
    for name, value in VARYING_LATTICE["generalist"].items():
        assert getattr(city, name) == value, name
    assert (city.demo_expert, city.obs) == ("coordinated", "demand_pyramid")
    # what the preset does not change there, and everything on a fixed lattice, as before
    for name, value in PRESETS["generalist"].items():
        if name not in VARYING_LATTICE["generalist"]:
            assert getattr(city, name) == value, name
        assert getattr(mixed, name) == value, name
    assert (mixed.demo_expert, mixed.demo_transitions) == ("lookahead", 0)
    # values given win; other presets take none of it
    assert preset("generalist", scenario="families/city", demo_episodes=3).demo_episodes == 3
    assert preset("default", scenario="families/city").demo_expert == "lookahead"
