"""The ``learned`` policy: a DQN model runs as ``dqn`` does; a PPO model acts with its actor
(SB3's deterministic action, or samples reproducible from the episode seed); both are refused
on another scenario in one line, and ``dqn`` refuses a PPO model in one line."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import torch

from uavmulti.analysis.evaluation import evaluate
from uavmulti.cli.app import main
from uavmulti.envs.coverage import CoverageParallelEnv
from uavmulti.policies import make_policy
from uavmulti.policies.dqn import DQNPolicy
from uavmulti.policies.learned import PPOPolicy
from uavmulti.rl.artifacts import model_metadata, save_model
from uavmulti.rl.config import training_only
from uavmulti.rl.train import build_model
from uavmulti.rl.training_run import resolve_run

DATA = Path(__file__).resolve().parents[1] / "data"
SCENARIO = "paper/large_var_k4"


@pytest.fixture(scope="module")
def ppo_model(tmp_path_factory) -> tuple[Path, object]:
    """An untrained PPO model with perturbed weights (its actor prefers no single action)."""
    cfg = training_only(algo="ppo")
    run = resolve_run(cfg)
    model, venv = build_model(run)
    venv.close()
    gen = torch.Generator().manual_seed(0)
    with torch.no_grad():
        for p in model.policy.parameters():
            p.add_(0.5 * torch.randn(p.shape, generator=gen))
    path = tmp_path_factory.mktemp("ppo") / "model.zip"
    save_model(model, path, model_metadata(cfg, run.env))
    return path, model


def test_a_dqn_model_runs_as_the_dqn_policy() -> None:
    model = str(DATA / "legacy_mlp_v1.zip")
    policy = make_policy("learned", model=model)
    assert type(policy) is DQNPolicy
    a, b = (
        evaluate(SCENARIO, name, episodes=2, policy_kwargs={"model": model})
        for name in ("learned", "dqn")
    )
    assert a["per_episode"] == b["per_episode"]


def test_a_ppo_model_takes_sb3s_deterministic_actions(ppo_model) -> None:
    path, model = ppo_model
    policy = make_policy("learned", model=str(path))
    assert isinstance(policy, PPOPolicy) and policy.describe()["name"] == "ppo"
    env = CoverageParallelEnv(SCENARIO)
    seen = set()
    for seed in range(3):
        obs, _ = env.reset(seed=seed)
        policy.reset(env, seed)
        while env.agents:
            acts = policy.act(env, obs)
            batch = np.stack([obs[a] for a in env.agents])
            want, _ = model.predict(batch, deterministic=True)
            assert [acts[a] for a in env.agents] == [int(x) for x in want]
            seen.update(acts.values())
            obs = env.step(acts)[0]
    assert len(seen) > 1  # the check saw more than one action


def test_sampled_actions_follow_the_episode_seed(ppo_model) -> None:
    path, _ = ppo_model
    runs = [
        evaluate(
            SCENARIO,
            "learned",
            episodes=2,
            seed=s,
            policy_kwargs={"model": str(path), "deterministic": False},
        )["per_episode"]
        for s in (0, 0, 1)
    ]
    assert runs[0] == runs[1] and runs[0] != runs[2]


def test_the_probabilities_sum_to_one(ppo_model) -> None:
    policy = make_policy("learned", model=str(ppo_model[0]))
    env = CoverageParallelEnv(SCENARIO)
    obs, _ = env.reset(seed=0)
    p = policy.probabilities(np.stack(list(obs.values())))
    assert p.shape == (1, 9) and np.all(p > 0) and abs(float(p.sum()) - 1.0) < 1e-6


def _one_line_error(capsys, argv: list[str], match: str) -> None:
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("uavmulti: error: ") and match in err, err


def test_a_ppo_model_is_refused_elsewhere_in_one_line(ppo_model, tmp_path: Path, capsys) -> None:
    path = str(ppo_model[0])
    out = str(tmp_path / "r.json")
    base = ["evaluate", "--episodes", "1", "--out", out, "--model", path]
    _one_line_error(
        capsys,
        ["evaluate", "paper/large_var_k8", "--policy", "learned", *base[1:]],
        "made for scenario 'paper/large_var_k4', the env is 'paper/large_var_k8'",
    )
    _one_line_error(
        capsys,
        ["evaluate", SCENARIO, "--policy", "learned", "--set", "slots=20", *base[1:]],
        "trained on other scenario settings (uavs.slots",
    )
    _one_line_error(
        capsys,
        ["evaluate", SCENARIO, "--policy", "dqn", *base[1:]],
        "a uavmulti-ppo model, not a DQN (evaluate it with --policy learned)",
    )
    assert main(["evaluate", SCENARIO, "--policy", "learned", *base[1:]]) == 0
    assert json.loads(Path(out).read_text())["policy"] == "ppo"


def test_learned_needs_a_model(capsys) -> None:
    with pytest.raises(ValueError, match="needs a model file"):
        make_policy("learned")


@pytest.mark.parametrize("deterministic", [True, False])
def test_a_ppo_model_never_picks_a_masked_action(ppo_model, deterministic: bool) -> None:
    """With ``observation.action_mask`` on and random starts (UAVs meet the edges), every
    action the PPO policy takes is legal, sampled or not."""
    model = str(ppo_model[0])
    policy = make_policy(
        "learned", model=model, deterministic=deterministic, allow_other_scenario=True
    )
    env = CoverageParallelEnv(SCENARIO, action_mask=True, start="random", slots=15)
    masked_off = 0
    for seed in range(6):
        obs, _ = env.reset(seed=seed)
        policy.reset(env, seed)
        while env.agents:
            acts = policy.act(env, obs)
            for a, act in acts.items():
                mask = obs[a]["action_mask"]
                assert mask[act] == 1, (seed, a, act)
                masked_off += int(mask.sum() < len(mask))
            obs = env.step(acts)[0]
    assert masked_off > 0
