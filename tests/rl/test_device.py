"""Devices: ``auto`` / ``cpu`` / ``cuda`` resolved against what torch sees, ``cuda`` without a GPU
refused in one line before any work, the training device recorded in a model that still loads
(and evaluates) on the CPU, and ``device`` a setting a resumed run may change."""

from __future__ import annotations

import io
import json
import zipfile
from dataclasses import asdict
from pathlib import Path

import numpy as np
import pytest
import torch

from uavmulti.envs.coverage import CoverageParallelEnv
from uavmulti.policies import make_policy
from uavmulti.rl.artifacts import METADATA_NAME, model_metadata, save_model
from uavmulti.rl.checkpoints import check_resume_config
from uavmulti.rl.config import TrainConfig, preset, replace_config
from uavmulti.rl.device import resolve_device
from uavmulti.rl.train import build_model, train_run


@pytest.fixture
def no_gpu(monkeypatch):
    monkeypatch.setattr(torch.cuda, "is_available", lambda: False)


@pytest.fixture
def a_gpu(monkeypatch):
    monkeypatch.setattr(torch.cuda, "is_available", lambda: True)


def test_auto_is_cuda_only_with_a_gpu(no_gpu) -> None:
    assert resolve_device("auto") == "cpu"
    assert resolve_device("cpu") == "cpu"
    with pytest.raises(ValueError, match=r"^device: 'cuda' asked for, but torch finds no CUDA GPU"):
        resolve_device("cuda")


def test_auto_picks_the_gpu(a_gpu) -> None:
    assert resolve_device("auto") == "cuda"
    assert resolve_device("cuda") == "cuda"
    assert resolve_device("cpu") == "cpu"


@pytest.mark.parametrize("bad", ["gpu", "CUDA", "", None, 0])
def test_a_bad_device_name_is_one_line(bad) -> None:
    with pytest.raises(ValueError, match=r"^device: expected one of auto, cpu, cuda, got"):
        resolve_device(bad)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"^device: expected one of auto, cpu, cuda"):
        preset("default", device=bad if bad is not None else 1)


def test_the_default_device_is_auto() -> None:
    assert TrainConfig().device == "auto"
    assert preset("default").device == preset("generalist").device == "auto"


@pytest.mark.slow
def test_cuda_without_a_gpu_fails_before_the_run_folder_exists(tmp_path: Path, no_gpu) -> None:
    cfg = preset("default", device="cuda", episodes=1, out=str(tmp_path / "run"))
    with pytest.raises(ValueError, match=r"^device: 'cuda' asked for"):
        train_run(cfg)
    assert not (tmp_path / "run").exists()


def _saved_model(tmp_path: Path, cfg: TrainConfig, **meta_extra) -> Path:
    """A model (untrained weights) saved with the metadata training gives it."""
    model, venv = build_model(cfg)
    env = CoverageParallelEnv(cfg.scenario)
    meta = {**model_metadata(cfg, env, **meta_extra), "timesteps": 0}
    path = save_model(model, tmp_path / "model.zip", meta)
    venv.close()
    return path


def _rewrite_metadata(path: Path, **changes) -> None:
    with zipfile.ZipFile(path) as zf:
        members = {i.filename: zf.read(i) for i in zf.infolist()}
    meta = json.loads(members[METADATA_NAME])
    for key, value in changes.items():
        if key == "config":
            meta["config"].update(value)
        else:
            meta[key] = value
    members[METADATA_NAME] = json.dumps(meta).encode()
    with zipfile.ZipFile(path, "w") as zf:
        for name, data in members.items():
            zf.writestr(name, data)


def test_a_model_records_its_training_device_and_loads_on_the_cpu(tmp_path: Path) -> None:
    cfg = preset("default", device="cpu", n_envs=1, tensorboard=False, progress=False)
    path = _saved_model(tmp_path, cfg, train_device="cpu")
    with zipfile.ZipFile(path) as zf:
        meta = json.loads(zf.read(METADATA_NAME))
        weights = torch.load(io.BytesIO(zf.read("policy.pth")), weights_only=True)
    assert meta["train_device"] == "cpu" and meta["config"]["device"] == "cpu"
    # a model trained on a GPU: the same file, recorded as such, still loads and runs on the CPU
    _rewrite_metadata(path, train_device="cuda", config={"device": "cuda"})
    env = CoverageParallelEnv(cfg.scenario)
    obs, _ = env.reset(seed=3)
    policy = make_policy("dqn", model=str(path), device="cpu")
    policy.reset(env, 3)
    assert policy.device == "cpu"
    assert next(policy.q_net.parameters()).device.type == "cpu"
    got = policy.act(env, obs)
    q = policy.q_net(torch.as_tensor(np.stack([obs["uav_0"]])))
    assert got == {"uav_0": int(q.argmax(dim=1)[0])}
    assert torch.equal(policy.q_net.state_dict()["q_net.0.weight"], weights["q_net.q_net.0.weight"])


def test_dqn_evaluation_on_cuda_without_a_gpu_is_refused(tmp_path: Path, no_gpu) -> None:
    cfg = preset("default", device="cpu", n_envs=1, tensorboard=False, progress=False)
    path = _saved_model(tmp_path, cfg, train_device="cpu")
    with pytest.raises(ValueError, match=r"^device: 'cuda' asked for"):
        make_policy("dqn", model=str(path), device="cuda")
    assert make_policy("dqn", model=str(path), device="auto").device == "cpu"


def test_a_resumed_run_may_change_its_device(tmp_path: Path) -> None:
    cfg = preset("default", device="cpu")
    saved = asdict(cfg)
    check_resume_config(saved, replace_config(cfg, device="auto"), tmp_path)
    with pytest.raises(ValueError, match="resume: gamma is 0.5 here but 0.9"):
        check_resume_config(saved, replace_config(cfg, gamma=0.5), tmp_path)


def test_a_checkpoint_older_than_a_setting_resumes_only_with_its_default(tmp_path: Path) -> None:
    saved = asdict(preset("default"))
    del saved["reward"]  # written before training rewards existed: the scenario's own reward
    check_resume_config(saved, preset("default"), tmp_path)
    with pytest.raises(ValueError, match=r"does not record 'reward'.*keep its default 'eq1'"):
        check_resume_config(saved, preset("default", reward="coverage"), tmp_path)
