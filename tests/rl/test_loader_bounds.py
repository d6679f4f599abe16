"""The safe model loader against files that claim more than they hold: a small file declaring a
huge network, tensors that broadcast a few bytes into gigabytes, tensors behind larger storages.

The network's size is worked out from the metadata before anything is built, so a refusal
costs no memory; the count itself is checked against the network torch builds.
"""

from __future__ import annotations

import io
import json
import zipfile
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
import torch

from uavmulti.cli.app import main
from uavmulti.rl.loader import (
    MAX_NETWORK_PARAMETERS,
    ModelFileError,
    _build_q_net,
    declared_parameters,
    load_model,
    read_metadata,
)
from uavmulti.rl.networks import NETWORKS, policy_kwargs_for

from test_loader import MLP, MODEL, _members, _refused, _torch_bytes  # isort: skip


def _zip(path: Path, members: dict[str, bytes]) -> Path:
    with zipfile.ZipFile(path, "w", compression=zipfile.ZIP_DEFLATED) as zf:
        for name, raw in members.items():
            zf.writestr(name, raw)
    return path


def _meta(source: Path = MODEL, **changes: Any) -> dict[str, Any]:
    meta = json.loads(_members(source)["uavmulti.json"])
    meta.update(changes)
    return meta


def _expanded_model(tmp_path: Path, hidden: list[int]) -> Path:
    """An rnn model whose metadata declares hidden layers ``hidden`` and whose weights are
    every tensor of that network as a stride-0 expansion of a single value (a few KB)."""
    meta = _meta(network={"name": "rnn", "net_arch": hidden, "extractor_kwargs": {"hidden": 64}})
    shapes: dict[str, tuple[int, ...]] = {}
    sizes = [64, *hidden, 9]
    for i, (a, b) in enumerate(zip(sizes, sizes[1:], strict=False)):
        shapes[f"q_net.{2 * i}.weight"] = (b, a)
        shapes[f"q_net.{2 * i}.bias"] = (b,)
    state = torch.load(io.BytesIO(_members(MODEL)["policy.pth"]), weights_only=True)
    state = {k: v for k, v in state.items() if "gru" in k and k.startswith("q_net.")}
    for key, shape in shapes.items():
        state[f"q_net.{key}"] = torch.zeros(1).expand(*shape)
    members = {"uavmulti.json": json.dumps(meta).encode(), "policy.pth": _torch_bytes(state)}
    return _zip(tmp_path / "huge.zip", members)


@pytest.mark.parametrize("width", [32768, 1048576])
def test_a_small_file_declaring_a_huge_network_is_refused_before_it_is_built(
    tmp_path: Path, width: int
) -> None:
    path = _expanded_model(tmp_path, [width, width])
    assert path.stat().st_size < 100_000
    n = (64 * width + width) + (width * width + width) + (width * 9 + 9) + 3 * 64 * (5 + 64) + 384
    msg = _refused(path, "network.net_arch")
    assert f"declares a network of {n} parameters, over the limit of 33554432" in msg
    with pytest.raises(ModelFileError, match="network.net_arch"):
        read_metadata(path)  # the metadata alone is refused


def test_the_cli_refuses_it_in_one_line(tmp_path: Path, capsys) -> None:
    path = _expanded_model(tmp_path, [32768, 32768])
    out = tmp_path / "r.json"
    args = ["evaluate", "paper/large_var_k4", "--policy", "dqn", "--model", str(path)]
    code = main([*args, "--episodes", "1", "--out", str(out)])
    err = capsys.readouterr().err.strip()
    assert code == 2 and not out.exists()
    assert err.startswith(f"uavmulti: error: model {path}: uavmulti.json: network.net_arch")
    assert "\n" not in err


@pytest.mark.parametrize(
    ("changes", "field"),
    [
        ({"config_arch": [6000, 6000]}, "config.net_arch"),
        ({"extractor_kwargs": {"hidden": 4096, "layers": 1024}}, "network.extractor_kwargs"),
        ({"obs_shape": [1024, 1024, 64]}, "obs_shape"),
    ],
)
def test_every_field_that_sizes_the_network_is_bounded(
    tmp_path: Path, changes: dict[str, Any], field: str
) -> None:
    source = MLP if "obs_shape" in changes or "config_arch" in changes else MODEL
    meta = _meta(source)
    if "config_arch" in changes:
        meta["config"] = {**meta["config"], "net_arch": changes["config_arch"]}
        meta.pop("network", None)
    if "extractor_kwargs" in changes:
        meta["network"] = {"name": "rnn", "extractor_kwargs": changes["extractor_kwargs"]}
    if "obs_shape" in changes:
        meta["obs_shape"] = changes["obs_shape"]
        meta.pop("network", None)
    path = _zip(tmp_path / "m.zip", _members(source) | {"uavmulti.json": json.dumps(meta).encode()})
    _refused(path, f"uavmulti.json: {field}: .* over the limit of {MAX_NETWORK_PARAMETERS}")


def test_the_limit_is_far_above_the_bundled_models() -> None:
    for path in (MODEL, MLP):
        meta = read_metadata(path)
        assert 0 < declared_parameters(meta, path) < MAX_NETWORK_PARAMETERS // 100


def _metas() -> list[Any]:
    """Metadata of every network with default and changed sizes."""
    out = []
    for net, shape, record in [
        ("mlp", [10, 5], None),
        ("mlp", [3, 4, 5], {"net_arch": [7, 11, 13]}),
        ("mlp", [6], {"net_arch": []}),
        ("cnn", [10, 5], None),
        ("cnn", [4, 3], {"net_arch": [16], "extractor_kwargs": {"filters": [2, 3]}}),
        ("rnn", [10, 5], None),
        ("rnn", [6, 7], {"net_arch": [5, 6], "extractor_kwargs": {"hidden": 9, "layers": 3}}),
        ("map", [5, 9, 9], None),
        ("map", [6, 8, 7], {"net_arch": [10], "extractor_kwargs": {"channels": [3, 4]}}),
        ("map", [2, 5, 6], {"extractor_kwargs": {"channels": [3, 2], "features": 17}}),
    ]:
        meta = _meta(net=net, obs_shape=shape, n_actions=9)
        meta["config"] = {**meta["config"], "net_arch": None}
        meta.pop("network", None)
        if record is not None:
            meta["network"] = {"name": net, **record}
        out.append(pytest.param(meta, id=f"{net}-{shape}-{record}"))
    return out


def test_every_network_has_a_count() -> None:
    space = gym.spaces.Box(-1, 1, shape=(10, 5), dtype=np.float32)
    for net in NETWORKS:
        if net == "map":
            space = gym.spaces.Box(-1, 1, shape=(5, 9, 9), dtype=np.float32)
        assert policy_kwargs_for(net, space)["features_extractor_class"] is not None
    assert {p.values[0]["net"] for p in _metas()} == set(NETWORKS)


@pytest.mark.parametrize("meta", _metas())
def test_the_count_is_the_number_of_parameters_torch_builds(meta: dict[str, Any]) -> None:
    q_net = _build_q_net(meta, Path("m.zip"))
    assert declared_parameters(meta, Path("m.zip")) == sum(p.numel() for p in q_net.parameters())


def _with_weights(tmp_path: Path, change: Any) -> Path:
    state = dict(torch.load(io.BytesIO(_members(MODEL)["policy.pth"]), weights_only=True))
    change(state)
    members = _members(MODEL) | {"policy.pth": _torch_bytes(state)}
    return _zip(tmp_path / "w.zip", members)


KEY = "q_net.q_net.0.weight"  # (64, 64)


@pytest.mark.parametrize(
    "how",
    ["expanded", "transposed", "view_of_larger", "offset", "strided"],
)
def test_tensors_not_stored_as_their_own_bytes_are_refused(tmp_path: Path, how: str) -> None:
    def change(state: dict[str, torch.Tensor]) -> None:
        t = state[KEY]
        state[KEY] = {
            "expanded": lambda: t[:1, :1].clone().expand(64, 64),
            "transposed": lambda: t.t().contiguous().t(),
            "view_of_larger": lambda: torch.cat([t, t]).reshape(128, 64)[:64],
            "offset": lambda: torch.cat([t.reshape(-1), t.reshape(-1)])[4096:].reshape(64, 64),
            "strided": lambda: torch.cat([t, t], dim=1)[:, ::2],
        }[how]()

    path = _with_weights(tmp_path, change)
    _refused(path, f"policy.pth: '{KEY}' of shape \\(64, 64\\) is not a contiguous tensor")


def test_contiguous_tensors_of_their_own_bytes_load(tmp_path: Path) -> None:
    def change(state: dict[str, torch.Tensor]) -> None:
        state[KEY] = state[KEY].clone()

    model = load_model(_with_weights(tmp_path, change))
    assert model.q_net.q_net[0].weight.shape == (64, 64)
