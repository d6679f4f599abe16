"""PPO training: an end-to-end run with its report, the same weights from the same seed, the
safe format's round trip (the same action probabilities as SB3's own policy, every network),
poisoned files refused, and a resumed run equal to an uninterrupted one."""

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

from uavmulti.cli.train_args import train_and_report
from uavmulti.rl import callbacks
from uavmulti.rl.artifacts import METADATA_NAME, model_metadata, save_model
from uavmulti.rl.config import TrainConfig, training_only
from uavmulti.rl.loader import ModelFileError, load_model, load_ppo_model
from uavmulti.rl.ppo import UavPPO, ppo_kwargs
from uavmulti.rl.train import build_model, train, train_run
from uavmulti.rl.training_run import resolve_run

#: 20-slot episodes on 2 copies: a rollout is 4 episodes per copy (80 vector steps, 160
#: transitions), minibatches of 40.
TINY = dict(
    algo="ppo",
    overrides={"slots": 20, "start": "random"},
    timesteps=640,
    n_envs=2,
    ppo_epochs=2,
    eval_every=100,
    probe_episodes=2,
    checkpoint_every=8,
)


def tiny(out: Path, **changes) -> TrainConfig:
    return training_only(**{**TINY, "out": str(out), **changes})


def _tensors(model: Path, member: str = "policy.pth") -> dict:
    with zipfile.ZipFile(model) as zf:
        return torch.load(io.BytesIO(zf.read(member)), weights_only=True)


def _flat(d: dict, prefix: str = "") -> dict:
    out = {}
    for k, v in d.items():
        if isinstance(v, dict):
            out.update(_flat(v, f"{prefix}{k}."))
        elif isinstance(v, list):
            out.update(_flat(dict(enumerate(v)), f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = v
    return out


def _same(a: Path, b: Path, member: str) -> bool:
    x, y = _flat(_tensors(a, member)), _flat(_tensors(b, member))
    if x.keys() != y.keys():
        return False
    return all(
        torch.equal(x[k], y[k]) if isinstance(x[k], torch.Tensor) else x[k] == y[k] for k in x
    )


def _observations(run, n: int = 16) -> np.ndarray:
    env = run.probe_env()
    obs, _ = env.reset(seed=3)
    rows = [obs[a] for a in env.agents]
    rng = np.random.default_rng(0)
    shape = rows[0].shape
    rows += [rng.random(shape, dtype=np.float32) for _ in range(n - len(rows))]
    return np.stack(rows)


def test_ppo_kwargs_make_whole_episode_rollouts_and_quarter_minibatches() -> None:
    cfg = training_only(algo="ppo", n_envs=2)
    kw = ppo_kwargs(cfg, slots=20, entries=2)
    assert kw["n_steps"] == 80 and kw["batch_size"] == 40  # 4 episodes; 160 / 4
    kw = ppo_kwargs(replace(cfg, ppo_n_steps=7, ppo_batch_size=5), slots=20, entries=3)
    assert kw["n_steps"] == 7 and kw["batch_size"] == 5


@pytest.mark.parametrize(
    ("net", "obs"),
    [
        ("mlp", None),
        pytest.param("cnn", None, marks=pytest.mark.slow),
        pytest.param("rnn", None, marks=pytest.mark.slow),
        pytest.param("map", "map", marks=pytest.mark.slow),
        pytest.param("mlp", "team", marks=pytest.mark.slow),
    ],
)
def test_the_safe_format_gives_exactly_sb3s_action_probabilities(
    tmp_path: Path, net: str, obs: str | None
) -> None:
    cfg = training_only(algo="ppo", net=net, obs=obs, n_uavs=2 if obs == "team" else None)
    run = resolve_run(cfg)
    model, venv = build_model(run)
    venv.close()
    with torch.no_grad():  # perturb the weights so that no layer is at its initial value
        for p in model.policy.parameters():
            p.add_(0.01 * torch.randn_like(p))
    path = save_model(model, tmp_path / "model.zip", model_metadata(cfg, run.env))
    obs_batch = torch.as_tensor(_observations(run))
    with torch.no_grad():
        want = model.policy.get_distribution(obs_batch).distribution.probs
        value = model.policy.predict_values(obs_batch)
    loaded = load_ppo_model(path)
    with torch.no_grad():
        assert torch.equal(loaded.net.probabilities(obs_batch), want)
        assert torch.equal(loaded.net.value(obs_batch), value)
    assert not loaded.net.training


@pytest.fixture(scope="module")
def ppo_run(tmp_path_factory) -> Path:
    return train(tiny(tmp_path_factory.mktemp("ppo") / "run", checkpoint_every=0))


def _rewrite(src: Path, dst: Path, **members: bytes) -> Path:
    with zipfile.ZipFile(src) as zf:
        data = {n: zf.read(n) for n in zf.namelist()}
    data.update(members)
    with zipfile.ZipFile(dst, "w") as zf:
        for name, raw in data.items():
            zf.writestr(name, raw)
    return dst


def _torch_bytes(obj) -> bytes:
    buf = io.BytesIO()
    torch.save(obj, buf)
    return buf.getvalue()


class _Payload:
    def __init__(self, marker: Path) -> None:
        self.marker = marker

    def __reduce__(self):
        return (Path.touch, (self.marker,))


@pytest.mark.slow
def test_poisoned_or_mismatched_ppo_files_are_refused(ppo_run: Path, tmp_path: Path) -> None:
    model = ppo_run / "model.zip"
    state = _tensors(model)
    marker = tmp_path / "ran"
    evil = _rewrite(model, tmp_path / "evil.zip", **{"policy.pth": _torch_bytes(_Payload(marker))})
    with pytest.raises(ModelFileError, match="holds more than tensors"):
        load_ppo_model(evil)
    assert not marker.exists()
    cut = {k: v for k, v in state.items() if not k.startswith("value_net.")}
    short = _rewrite(model, tmp_path / "short.zip", **{"policy.pth": _torch_bytes(cut)})
    with pytest.raises(ModelFileError, match="no tensor value_net.bias"):
        load_ppo_model(short)
    nan = {**state, "action_net.bias": torch.full_like(state["action_net.bias"], float("nan"))}
    bad = _rewrite(model, tmp_path / "nan.zip", **{"policy.pth": _torch_bytes(nan)})
    with pytest.raises(ModelFileError, match="NaN or infinite"):
        load_ppo_model(bad)
    meta = json.loads(zipfile.ZipFile(model).read(METADATA_NAME))
    as_dqn = _rewrite(
        model,
        tmp_path / "as_dqn.zip",
        **{METADATA_NAME: json.dumps({**meta, "kind": "uavmulti-dqn"}).encode()},
    )
    with pytest.raises(ModelFileError, match="unexpected tensor"):
        load_model(as_dqn)  # PPO tensors under DQN metadata
    with pytest.raises(ModelFileError, match="a uavmulti-ppo model, not a DQN"):
        load_model(model)
    other = {**meta, "kind": "uavmulti-a2c"}
    odd = _rewrite(model, tmp_path / "odd.zip", **{METADATA_NAME: json.dumps(other).encode()})
    with pytest.raises(ModelFileError, match="kind: expected 'uavmulti-dqn' or 'uavmulti-ppo'"):
        load_ppo_model(odd)


def test_a_copy_of_the_extractor_that_differs_is_refused(tmp_path: Path) -> None:
    cfg = training_only(algo="ppo", net="cnn")
    run = resolve_run(cfg)
    model, venv = build_model(run)
    venv.close()
    path = save_model(model, tmp_path / "model.zip", model_metadata(cfg, run.env))
    state = _tensors(path)
    key = next(k for k in state if k.startswith("pi_features_extractor."))
    state[key] = state[key] + 1.0
    bad = _rewrite(path, tmp_path / "bad.zip", **{"policy.pth": _torch_bytes(state)})
    with pytest.raises(ModelFileError, match=f"{key} is not a copy of features_extractor"):
        load_ppo_model(bad)


@pytest.mark.slow
def test_a_ppo_run_writes_the_run_folder_and_its_report(tmp_path: Path) -> None:
    out = train_and_report(tiny(tmp_path / "run", eval_episodes=2, baselines=["greedy"]))
    assert out.status == "finished" and out.title.endswith(": ppo-mlp")
    for name in ("model.zip", "learning_curve.csv", "report.md", "train_info.json"):
        assert (out.run / name).is_file(), name
    results = json.loads((out.run / "results_ppo.json").read_text())
    assert results["policy"] == "ppo"
    report = (out.run / "report.md").read_text()
    assert report.startswith("# PPO on `paper/large_var_k4` — ppo-mlp")
    assert "| ppo |" in report and "deterministic PPO (the actor's likeliest action)" in report
    info = json.loads((out.run / "train_info.json").read_text())
    assert info["kind"] == "uavmulti-ppo" and info["timesteps"] == 640
    assert info["config"]["algo"] == "ppo" and len(info["probes"]) == 7  # 100, 200, .. 600, end


@pytest.mark.slow
def test_the_same_seed_gives_the_same_weights(ppo_run: Path, tmp_path: Path) -> None:
    again = train(tiny(tmp_path / "again", checkpoint_every=0))
    assert _same(ppo_run / "model.zip", again / "model.zip", "policy.pth")
    other = train(tiny(tmp_path / "other", checkpoint_every=0, seed=1))
    assert not _same(ppo_run / "model.zip", other / "model.zip", "policy.pth")


@pytest.mark.slow
@pytest.mark.parametrize(("n_steps", "at"), [(None, 320), (15, 210)])
def test_ctrl_c_then_resume_equals_an_uninterrupted_run(
    tmp_path: Path, monkeypatch, n_steps: int | None, at: int
) -> None:
    """Default rollouts (4 whole episodes) and rollouts of 15 slots, which stop in the middle
    of the copies' 20-slot episodes: the checkpoint at the next rollout's start replays them."""
    whole = train(tiny(tmp_path / "whole", keep_best=False, ppo_n_steps=n_steps))
    calls = {"n": 0}
    real_probe = callbacks.probe_policy

    def ctrl_c_probe(*args, **kwargs):
        calls["n"] += 1
        if calls["n"] == 2:  # at transition 200, inside the second rollout
            os.kill(os.getpid(), signal.SIGINT)
        return real_probe(*args, **kwargs)

    monkeypatch.setattr(callbacks, "probe_policy", ctrl_c_probe)
    cfg = tiny(tmp_path / "run", keep_best=False, ppo_n_steps=n_steps)
    out = train_run(cfg)
    monkeypatch.setattr(callbacks, "probe_policy", real_probe)
    assert out.status == "interrupted"
    state = json.loads((out.run / "checkpoints" / "state.json").read_text())
    assert state["num_timesteps"] == at  # the start of the rollout after the Ctrl-C
    assert any("actions" in c for c in state["rng"]["env_copies"]) == (n_steps is not None)
    assert train_run(replace(cfg, resume=True)).status == "finished"
    for member in ("policy.pth", "policy.optimizer.pth"):
        assert _same(whole / "model.zip", out.run / "model.zip", member), member
    assert (whole / "learning_curve.csv").read_text() == (
        out.run / "learning_curve.csv"
    ).read_text()
    ia, ib = (json.loads((r / "train_info.json").read_text()) for r in (whole, out.run))
    assert ia["probes"] == ib["probes"] and ia["timesteps"] == ib["timesteps"]


def test_a_checkpointed_ppo_loads_as_ppo(tmp_path: Path) -> None:
    cfg = training_only(algo="ppo")
    model, venv = build_model(cfg)
    venv.close()
    assert isinstance(model, UavPPO) and model.replay_buffer is None
    assert model.q_net(torch.zeros((1, 10, 5))).shape == (1, 9)


@pytest.mark.slow
def test_an_exported_ppo_policy_keeps_the_actor_and_critic_only(ppo_run: Path, tmp_path) -> None:
    from uavmulti.rl.artifacts import export_policy

    src = ppo_run / "model.zip"
    a = export_policy(src, tmp_path / "a.zip")
    assert a.read_bytes() == export_policy(src, tmp_path / "b.zip").read_bytes()
    assert sorted(zipfile.ZipFile(a).namelist()) == sorted([METADATA_NAME, "policy.pth"])
    assert not any(k.startswith(("pi_", "vf_")) for k in _tensors(a))
    obs = torch.rand((12, 10, 5), generator=torch.Generator().manual_seed(0))
    with torch.no_grad():
        want = load_ppo_model(src).net.probabilities(obs)
        assert torch.equal(load_ppo_model(a).net.probabilities(obs), want)
