"""MaskablePPO (``--algo maskable_ppo``): the vector env tells each entry's legal actions, the
learner never takes a refused move (in training, probes and evaluation, where PPO does), an
end-to-end run with its report, the safe format's round trip (SB3-contrib's own masked
decisions), and a resumed run equal to an uninterrupted one."""

from __future__ import annotations

import io
import json
import os
import signal
import zipfile
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import torch

from uavmulti.analysis.evaluation import evaluate
from uavmulti.cli.train_args import train_and_report
from uavmulti.envs.coverage import CoverageParallelEnv
from uavmulti.policies import make_policy
from uavmulti.policies.learned import MaskablePPOPolicy
from uavmulti.rl import callbacks
from uavmulti.rl.artifacts import export_policy
from uavmulti.rl.config import TrainConfig, training_only
from uavmulti.rl.loader import load_ppo_model
from uavmulti.rl.train import build_model, train, train_run
from uavmulti.rl.vec_env import copies_of

pytest.importorskip("sb3_contrib")

from uavmulti.rl.maskable import UavMaskablePPO, entry_masks  # noqa: E402

#: A 2 × 2-cell area (5 × 5 hover points, 16 of 25 on the border: most starts refuse moves),
#: 20-slot episodes on 2 copies of 2 UAVs; a rollout is 4 episodes per copy.
TINY = dict(
    algo="maskable_ppo",
    n_uavs=2,
    overrides={"slots": 20, "start": "random", "area__cells_per_side": 2},
    timesteps=640,
    n_envs=2,
    ppo_epochs=2,
    eval_every=160,
    probe_episodes=2,
    checkpoint_every=8,
)


def tiny(out: Path, **changes) -> TrainConfig:
    return training_only(**{**TINY, "out": str(out), **changes})


def _member(run: Path, member: str) -> object:
    with zipfile.ZipFile(run / "model.zip") as zf:
        return torch.load(io.BytesIO(zf.read(member)), weights_only=True)


def _equal(a: object, b: object) -> bool:
    """Nested state dicts equal, tensors bit for bit."""
    if isinstance(a, torch.Tensor) and isinstance(b, torch.Tensor):
        return torch.equal(a, b)
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(_equal(a[k], b[k]) for k in a)
    if isinstance(a, list | tuple) and isinstance(b, list | tuple):
        return len(a) == len(b) and all(_equal(x, y) for x, y in zip(a, b, strict=True))
    return a == b


@pytest.fixture
def refusals(monkeypatch: pytest.MonkeyPatch) -> list[int]:
    """Every env's steps counted: ``[refused actions, actions]`` (refused: 0 in the UAV's mask
    just before the step, the rule the slot refuses by)."""
    count = [0, 0]
    real = CoverageParallelEnv.step

    def step(self, actions):
        for agent, action in actions.items():
            count[0] += int(self.action_mask(agent)[int(action)] == 0)
            count[1] += 1
        return real(self, actions)

    monkeypatch.setattr(CoverageParallelEnv, "step", step)
    return count


@pytest.mark.slow
def test_each_entry_of_the_vector_env_gets_its_own_uavs_mask() -> None:
    model, venv = build_model(training_only(**{**TINY, "n_envs": 3}))
    try:
        assert isinstance(model, UavMaskablePPO) and model.replay_buffer is None
        assert venv.has_attr("action_masks") and venv.num_envs == 6
        venv.reset()
        rng = np.random.default_rng(0)
        for _ in range(25):  # past an episode's end: the copies reset themselves
            want = entry_masks(venv)
            got = np.stack(venv.env_method("action_masks"))
            assert got.dtype == bool and np.array_equal(got, want)
            assert not want.all()  # border starts: some moves are refused
            venv.step(np.array([rng.choice(np.flatnonzero(m)) for m in want]))
        # entry i is copy i // 2, UAV i % 2: the env's own mask
        for i, row in enumerate(entry_masks(venv)):
            env = copies_of(venv)[i // 2].unwrapped
            assert np.array_equal(row, env.action_mask(env.possible_agents[i % 2]) == 1)
        now = np.stack(venv.env_method("action_masks", indices=[4]))
        assert np.array_equal(now, entry_masks(venv)[4:5])
    finally:
        venv.close()


@pytest.fixture(scope="module")
def masked_run(tmp_path_factory) -> Path:
    return train(tiny(tmp_path_factory.mktemp("maskable") / "run", checkpoint_every=0))


@pytest.mark.slow
@pytest.mark.parametrize("algo", ["ppo", "maskable_ppo"])
def test_the_masked_learner_never_takes_a_refused_move(
    algo: str, refusals: list[int], tmp_path: Path
) -> None:
    run = train(tiny(tmp_path / "run", algo=algo, checkpoint_every=0))
    trained = list(refusals)  # training's rollouts and probes
    evaluate(
        "paper/large_var_k4",
        "learned",
        episodes=4,
        n_uavs=2,
        policy_kwargs={"model": str(run / "model.zip"), "deterministic": algo == "ppo"},
        overrides=TINY["overrides"],
    )
    assert trained[1] >= 640 and refusals[1] > trained[1]
    if algo == "ppo":  # the same runs unmasked do refuse moves: the check can fail
        assert trained[0] > 0 and refusals[0] > trained[0]
    else:  # sampled in training, sampled again in evaluation (deterministic=False)
        assert refusals[0] == 0


@pytest.mark.slow
def test_a_maskable_run_writes_the_run_folder_and_its_report(tmp_path: Path) -> None:
    out = train_and_report(tiny(tmp_path / "run", eval_episodes=2, baselines=["greedy"]))
    assert out.status == "finished" and out.title.endswith(": maskable_ppo-mlp")
    for name in ("model.zip", "learning_curve.csv", "report.md", "train_info.json"):
        assert (out.run / name).is_file(), name
    assert json.loads((out.run / "results_maskable_ppo.json").read_text())["policy"] == (
        "maskable_ppo"
    )
    report = (out.run / "report.md").read_text()
    assert report.startswith("# MaskablePPO on `paper/large_var_k4` — maskable_ppo-mlp")
    info = json.loads((out.run / "train_info.json").read_text())
    assert info["kind"] == "uavmulti-maskable_ppo" and info["timesteps"] == 640
    assert len(info["probes"]) == 5  # 160, 320, 480, 640 and the end


@pytest.mark.slow
def test_the_safe_format_decides_as_sb3_contrib_masked(masked_run: Path, tmp_path) -> None:
    """The exported file gives the model file's probabilities bit for bit; the policy's
    decisions are MaskablePPO's own ``predict`` with the env's masks."""
    src = masked_run / "model.zip"
    exported = export_policy(src, tmp_path / "exported.zip")
    obs = torch.rand((12, 10, 5), generator=torch.Generator().manual_seed(0))
    with torch.no_grad():
        want = load_ppo_model(src).net.probabilities(obs)
        assert torch.equal(load_ppo_model(exported).net.probabilities(obs), want)
    sb3 = UavMaskablePPO.load(src, device="cpu")
    for path in (src, exported):
        policy = make_policy("learned", model=str(path))
        assert isinstance(policy, MaskablePPOPolicy)
        env = CoverageParallelEnv("paper/large_var_k4", n_uavs=2, **TINY["overrides"])
        observations, _ = env.reset(seed=5)
        policy.reset(env, 5)
        while env.agents:
            acts = policy.act(env, observations)
            masks = np.stack([env.action_mask(a) for a in env.agents]) == 1
            batch = np.stack([observations[a] for a in env.agents])
            theirs, _ = sb3.predict(batch, action_masks=masks, deterministic=True)
            assert [acts[a] for a in env.agents] == [int(x) for x in theirs]
            observations = env.step(acts)[0]


@pytest.mark.slow
def test_ctrl_c_then_resume_equals_an_uninterrupted_run(tmp_path: Path, monkeypatch) -> None:
    whole = train(tiny(tmp_path / "whole", keep_best=False))
    calls = {"n": 0}
    real_probe = callbacks.probe_policy

    def ctrl_c_probe(*args, **kwargs):
        calls["n"] += 1
        if calls["n"] == 2:  # at transition 320
            os.kill(os.getpid(), signal.SIGINT)
        return real_probe(*args, **kwargs)

    monkeypatch.setattr(callbacks, "probe_policy", ctrl_c_probe)
    cfg = tiny(tmp_path / "run", keep_best=False)
    out = train_run(cfg)
    monkeypatch.setattr(callbacks, "probe_policy", real_probe)
    assert out.status == "interrupted"
    assert train_run(replace(cfg, resume=True)).status == "finished"
    for member in ("policy.pth", "policy.optimizer.pth"):
        assert _equal(_member(whole, member), _member(out.run, member)), member
    ia, ib = (json.loads((r / "train_info.json").read_text()) for r in (whole, out.run))
    assert ia["probes"] == ib["probes"] and ia["timesteps"] == ib["timesteps"]
