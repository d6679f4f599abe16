"""A model's metadata: the full scenario and the resolved network are recorded, and reading the
metadata back goes through the safe loader (size limits, checked fields)."""

from __future__ import annotations

import hashlib
import json
import zipfile
from pathlib import Path

import numpy as np
import pytest
import torch

from uavmulti.envs.coverage import CoverageParallelEnv
from uavmulti.policies import make_policy
from uavmulti.rl.artifacts import METADATA_NAME, model_metadata, read_model_metadata, save_model
from uavmulti.rl.config import preset
from uavmulti.rl.loader import load_model
from uavmulti.rl.model_zip import MAX_METADATA_BYTES, ModelFileError
from uavmulti.rl.train import build_model
from uavmulti.rl.training_run import resolve_run


def _saved(tmp_path: Path, **changes) -> tuple[Path, dict, object]:
    cfg = preset("default", n_envs=1, tensorboard=False, progress=False, device="cpu", **changes)
    model, venv = build_model(cfg)
    env = resolve_run(cfg).env
    meta = {**model_metadata(cfg, env), "timesteps": 0}
    path = save_model(model, tmp_path / f"{cfg.net}.zip", meta)
    venv.close()
    return path, meta, model


@pytest.mark.parametrize(
    ("net", "obs", "arch", "kwargs"),
    [
        ("mlp", "paper", [64, 64], {}),
        ("cnn", "paper", [], {"filters": [40, 45, 55]}),
        ("rnn", "paper", [64], {"hidden": 64, "layers": 1}),
        ("map", "map", [], {"channels": [16, 32], "features": 128}),
    ],
)
def test_a_new_model_records_its_network_and_scenario(tmp_path, net, obs, arch, kwargs) -> None:
    path, meta, model = _saved(tmp_path, net=net, obs=obs, overrides={"slots": 9})
    env = CoverageParallelEnv("paper/large_var_k4", obs=obs, slots=9)
    assert meta["network"] == {"name": net, "net_arch": arch, "extractor_kwargs": kwargs}
    assert meta["scenario_config"] == env.scenario.model_dump(mode="json")
    assert meta["scenario_config"]["uavs"]["slots"] == 9
    # read back as written, and the rebuilt network is the trained one, bit for bit
    assert read_model_metadata(path) == json.loads(json.dumps(meta, default=str))
    loaded = load_model(path)
    obs_batch, _ = env.reset(seed=2)
    x = torch.as_tensor(np.stack([obs_batch["uav_0"]] * 3))
    with torch.no_grad():
        assert torch.equal(loaded.q_net(x), model.q_net(x))


def test_the_recorded_scenario_is_what_the_policy_checks(tmp_path) -> None:
    path, _, _ = _saved(tmp_path, overrides={"slots": 9, "users__count": 40})
    policy = make_policy("dqn", model=str(path))
    policy.reset(CoverageParallelEnv("paper/large_var_k4", slots=9, users__count=40), 0)
    with pytest.raises(ValueError, match=r"users.count: trained with 40, the env has 41"):
        policy.reset(CoverageParallelEnv("paper/large_var_k4", slots=9, users__count=41), 0)


def _with_metadata(path: Path, raw: bytes, out: Path) -> Path:
    with zipfile.ZipFile(path) as zf:
        members = {i.filename: zf.read(i) for i in zf.infolist()}
    members[METADATA_NAME] = raw
    with zipfile.ZipFile(out, "w", compression=zipfile.ZIP_DEFLATED) as zf:
        for name, data in members.items():
            zf.writestr(name, data)
    return out


def test_reading_the_metadata_keeps_the_loaders_limits(tmp_path) -> None:
    path, meta, _ = _saved(tmp_path)
    # a metadata member over the limit (it compresses to a few kB): refused before it is read
    huge = json.dumps({**meta, "pad": "x" * MAX_METADATA_BYTES}).encode()
    bomb = _with_metadata(path, huge, tmp_path / "bomb.zip")
    assert bomb.stat().st_size < MAX_METADATA_BYTES // 10
    with pytest.raises(ModelFileError, match=r"uavmulti.json' decompresses to \d+ bytes, over"):
        read_model_metadata(bomb)
    # fields of the wrong type: one line naming the field
    bad = _with_metadata(path, json.dumps({**meta, "n_uavs": "2"}).encode(), tmp_path / "b.zip")
    with pytest.raises(ModelFileError, match=r"uavmulti.json: n_uavs: expected a positive integer"):
        read_model_metadata(bad)
    with pytest.raises(ValueError, match=r"no such file"):
        read_model_metadata(tmp_path / "missing.zip")


def test_export_policy_keeps_what_evaluation_reads_and_nothing_else(tmp_path):
    # the metadata and the Q-network only: the same Q-values as the source, smaller, the same
    # bytes from the same source, and read by the safe loader like any model
    import zipfile

    import torch

    from uavmulti.rl.artifacts import export_policy
    from uavmulti.rl.loader import load_model

    src = Path(__file__).resolve().parents[1] / "data" / "legacy_mlp_v1.zip"
    a = export_policy(src, tmp_path / "a.zip")
    b = export_policy(src, tmp_path / "b.zip")
    assert a.read_bytes() == b.read_bytes()
    assert sorted(zipfile.ZipFile(a).namelist()) == ["policy.pth", "uavmulti.json"]
    assert a.stat().st_size < src.stat().st_size
    before, after = load_model(src), load_model(a)
    assert after.meta["exported_from"]["sha256"] == hashlib.sha256(src.read_bytes()).hexdigest()
    assert {k: v for k, v in after.meta.items() if k != "exported_from"} == before.meta
    x = torch.randn(16, *before.meta["obs_shape"], generator=torch.Generator().manual_seed(0))
    with torch.no_grad():
        assert torch.equal(before.q_net(x), after.q_net(x))  # the same tensors, one machine
