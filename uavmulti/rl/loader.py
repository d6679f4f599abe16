"""Loading a trained model without running anything from the file.

A model zip is stable-baselines3's ``model.zip`` plus our ``uavmulti.json``. SB3's own loader
unpickles every serialized entry of the ``data`` member (spaces, schedules, classes) and so runs
whatever code a crafted file carries. This loader reads two members only:

* ``uavmulti.json`` (plain JSON, at most :data:`MAX_METADATA_BYTES`): what the model was made
  for: observation shape and dtype, number of actions, network name and sizes;
* ``policy.pth``: the network's tensors, read with ``torch.load(..., weights_only=True)``, which
  refuses anything but tensors and plain containers.

The Q-network is rebuilt from the metadata (SB3's ``QNetwork`` with our feature extractor, the
same modules training used, so its outputs are bit for bit those of ``DQN.load``), first on
torch's ``meta`` device (no memory, no random draws), and filled with the file's tensors once
their names, shapes and dtypes match it exactly. Nothing in the file is unpickled; the other
SB3 members (``data``, the optimizer state, ...) are checked for their name and size and never
read.

Everything that is not such a model is refused with :class:`ModelFileError` (a ``ValueError``),
one line naming the file and what is wrong: not a zip, a truncated file, unexpected or missing
members, a member or a whole file decompressing to more than :data:`MAX_MODEL_BYTES`, metadata
that is not JSON or has wrong types, tensors that disagree with the recorded network.
See ``docs/security.md``.
"""

from __future__ import annotations

import inspect
import io
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .model_zip import (
    MARL_KINDS,
    MAX_METADATA_BYTES,
    MAX_MODEL_BYTES,
    MAX_NETWORK_PARAMETERS,
    METADATA_FORMAT,
    METADATA_NAME,
    MODEL_KINDS,
    MODEL_MEMBERS,
    PPO_KINDS,
    WEIGHTS_NAME,
    ModelFileError,
    fail,
    open_model_zip,
    read_member,
)

__all__ = [
    "ModelFileError",
    "LoadedModel",
    "load_model",
    "LoadedPPO",
    "load_ppo_model",
    "read_metadata",
    "MAX_MODEL_BYTES",
    "MAX_METADATA_BYTES",
    "MAX_NETWORK_PARAMETERS",
    "MODEL_MEMBERS",
    "declared_parameters",
]


# bounds on sizes named in the metadata (the file's tensors bound the network anyway; these
# keep the rebuild itself small)
_MAX_DIMS = 4
_MAX_INT = 2**20
_MAX_LIST = 64


@dataclass(frozen=True)
class LoadedModel:
    """A model read by :func:`load_model`: its metadata and its Q-network (in eval mode)."""

    path: Path
    meta: dict[str, Any]
    q_net: Any
    """SB3 ``QNetwork``: observations ``(batch, *obs_shape)`` float32 -> Q-values ``(batch, n)``."""

    @property
    def epsilon(self) -> float:
        """The final ε of training (for ε-greedy acting)."""
        return float(self.meta["config"]["exploration_final_eps"])


# ---------------------------------------------------------------------------------- metadata


def _int(value: Any, low: int = 1, high: int = _MAX_INT) -> bool:
    return type(value) is int and low <= value <= high


def _int_list(value: Any, min_len: int = 0, max_len: int = _MAX_LIST) -> bool:
    return isinstance(value, list) and min_len <= len(value) <= max_len and all(map(_int, value))


def _check_metadata(meta: Any, path: Path) -> dict[str, Any]:
    """Types and ranges of the fields the loader and the policy use."""
    from .networks import NETWORKS

    def bad(field: str, expected: str) -> ModelFileError:
        got = meta.get(field) if isinstance(meta, dict) else meta
        text = json.dumps(got, default=str)
        text = text if len(text) <= 60 else text[:57] + "..."
        return fail(path, f"{METADATA_NAME}: {field}: expected {expected}, got {text}")

    if not isinstance(meta, dict):
        raise fail(path, f"{METADATA_NAME}: expected a JSON object, got {type(meta).__name__}")
    if meta.get("kind") not in MODEL_KINDS.values():
        raise bad("kind", " or ".join(repr(k) for k in MODEL_KINDS.values()))
    if not _int(meta.get("format"), 1, METADATA_FORMAT):
        raise bad("format", f"a layout version from 1 to {METADATA_FORMAT}")
    if not isinstance(meta.get("scenario"), str) or not meta["scenario"]:
        raise bad("scenario", "a scenario name")
    if not _int(meta.get("n_uavs")):
        raise bad("n_uavs", "a positive integer")
    if not isinstance(meta.get("obs_mode"), str):
        raise bad("obs_mode", "an observation mode name")
    if not _int_list(meta.get("obs_shape"), 1, _MAX_DIMS):
        raise bad("obs_shape", f"a list of 1 to {_MAX_DIMS} positive integers")
    if meta.get("obs_dtype") != "float32":
        raise bad("obs_dtype", "'float32'")
    if not _int(meta.get("n_actions")):
        raise bad("n_actions", "a positive integer")
    if meta.get("net") not in NETWORKS:
        raise bad("net", f"one of {', '.join(sorted(NETWORKS))}")
    if not isinstance(meta.get("overrides", {}), dict):
        raise bad("overrides", "an object of scenario overrides")
    if not isinstance(meta.get("obs_shape_depends_on_n_uavs", False), bool):
        raise bad("obs_shape_depends_on_n_uavs", "true or false")
    cfg = meta.get("config")
    if not isinstance(cfg, dict):
        raise bad("config", "an object (the training configuration)")
    arch = cfg.get("net_arch")
    if arch is not None and not _int_list(arch):
        raise fail(path, f"{METADATA_NAME}: config.net_arch: expected null or a list of sizes")
    eps = cfg.get("exploration_final_eps")
    if type(eps) not in (int, float) or not 0.0 <= eps <= 1.0:
        raise fail(
            path, f"{METADATA_NAME}: config.exploration_final_eps: expected a number in [0, 1]"
        )
    network = meta.get("network")
    if network is not None:
        _check_network_record(network, meta["net"], path)
    return meta


def _check_network_record(network: Any, net: str, path: Path) -> None:
    """The optional ``network`` record: ``{"net_arch": [...], "extractor_kwargs": {...}}``."""
    where = f"{METADATA_NAME}: network"
    if not isinstance(network, dict) or set(network) - {"name", "net_arch", "extractor_kwargs"}:
        raise fail(path, f"{where}: expected an object with name, net_arch, extractor_kwargs")
    if network.get("name", net) != net:
        raise fail(path, f"{where}.name: {network.get('name')!r} disagrees with net {net!r}")
    if "net_arch" in network and not _int_list(network["net_arch"]):
        raise fail(path, f"{where}.net_arch: expected a list of sizes")
    kwargs = network.get("extractor_kwargs", {})
    ok = isinstance(kwargs, dict) and all(
        isinstance(k, str) and (_int(v) or _int_list(v, 1)) for k, v in kwargs.items()
    )
    if not ok:
        raise fail(path, f"{where}.extractor_kwargs: expected sizes (integers or lists of them)")


def _parse_metadata(raw: bytes, path: Path) -> dict[str, Any]:
    try:
        meta = json.loads(raw.decode("utf-8"))
    except (UnicodeDecodeError, ValueError, RecursionError) as exc:  # ValueError: JSON, digits
        raise fail(path, f"{METADATA_NAME} is not valid JSON ({exc})") from None
    meta = _check_metadata(meta, path)
    declared_parameters(meta, path)  # before anything is built or read
    return meta


def read_metadata(path: str | Path) -> dict[str, Any]:
    """The checked ``uavmulti.json`` of model ``path`` (nothing else of the zip is read)."""
    path = Path(path)
    with open_model_zip(path) as zf:
        return _parse_metadata(read_member(zf, METADATA_NAME, path), path)


# ---------------------------------------------------------------------------------- network


def _policy_kwargs(meta: dict[str, Any], space: Any, path: Path) -> dict[str, Any]:
    """SB3 ``policy_kwargs`` of the recorded network (our builders' defaults where unrecorded)."""
    from .networks import policy_kwargs_for

    network = meta.get("network") or {}
    arch = network.get("net_arch", meta["config"].get("net_arch"))
    try:
        pkw = policy_kwargs_for(meta["net"], space, arch)
    except ValueError as exc:
        raise fail(path, f"{METADATA_NAME}: {exc}") from None
    if "extractor_kwargs" in network:
        cls = pkw["features_extractor_class"]
        params = set(inspect.signature(cls.__init__).parameters) - {"self", "observation_space"}
        unknown = sorted(set(network["extractor_kwargs"]) - params)
        if unknown:
            raise fail(
                path, f"{METADATA_NAME}: network.extractor_kwargs: unknown option {unknown[0]!r}"
            )
        pkw["features_extractor_kwargs"] = dict(network["extractor_kwargs"])
    return pkw


def _linear(n_in: int, n_out: int) -> int:
    return n_in * n_out + n_out


def _extractor_size(cls: type, kwargs: dict[str, Any], shape: tuple[int, ...]) -> tuple[int, int]:
    """(parameters, features) of feature extractor ``cls`` with ``kwargs`` on observations of
    ``shape``, worked out from the sizes alone (nothing is built: a module of a million
    layers would cost memory and time even on the ``meta`` device)."""
    from stable_baselines3.common.torch_layers import FlattenExtractor

    from .networks import GRUExtractor, MapCNN, TableVCNN

    opts = {
        name: p.default
        for name, p in inspect.signature(cls.__init__).parameters.items()
        if p.default is not p.empty
    } | kwargs
    if cls is FlattenExtractor:
        return 0, math.prod(shape)
    if cls is GRUExtractor:
        hidden, layers = int(opts["hidden"]), int(opts["layers"])
        first = 3 * hidden * (shape[-1] + hidden) + 6 * hidden  # weights and biases, 3 gates
        return first + (layers - 1) * (3 * hidden * 2 * hidden + 6 * hidden), hidden
    if cls is TableVCNN:
        c_in, params = 1, 0
        for c_out in opts["filters"]:
            params, c_in = params + 4 * c_in * c_out + c_out, int(c_out)
        return params, c_in * math.prod(shape)
    if cls is MapCNN:
        (c0, c1), features = opts["channels"], int(opts["features"])
        conv = 9 * shape[0] * c0 + c0 + 9 * c0 * c1 + c1
        dim = c1 * -(-shape[1] // 2) * -(-shape[2] // 2)  # stride 2, padding 1: ceil(H / 2)
        return conv + _linear(dim, features), features
    raise TypeError(f"no parameter count for extractor {cls.__name__}")  # tests cover NETWORKS


def declared_parameters(meta: dict[str, Any], path: Path) -> int:
    """The number of parameters of the Q-network ``meta`` declares (extractor, hidden layers,
    head), from its sizes alone; a :class:`ModelFileError` naming the field when it is over
    :data:`MAX_NETWORK_PARAMETERS`."""
    import gymnasium as gym
    import numpy as np

    if meta["kind"] in MARL_KINDS:  # a BenchMARL model's plain MLP
        from .marl_net import declared_marl_parameters

        return declared_marl_parameters(meta, path)

    shape = tuple(meta["obs_shape"])
    space = gym.spaces.Box(-np.inf, np.inf, shape=shape, dtype=np.float32)
    pkw = _policy_kwargs(meta, space, path)
    kwargs = pkw.get("features_extractor_kwargs", {})
    try:
        extractor, features = _extractor_size(pkw["features_extractor_class"], kwargs, shape)
    except (TypeError, ValueError, KeyError, IndexError):
        raise fail(
            path, f"{METADATA_NAME}: network.extractor_kwargs: sizes of an unexpected form"
        ) from None
    # a DQN's Q-head; a PPO model's actor and critic heads
    outputs = [meta["n_actions"]] + ([1] if meta["kind"] in PPO_KINDS else [])
    head = 0
    for out in outputs:
        sizes = [features, *pkw["net_arch"], out]
        head += sum(_linear(a, b) for a, b in zip(sizes, sizes[1:], strict=False))
    total = extractor + head
    if total > MAX_NETWORK_PARAMETERS:
        network = meta.get("network") or {}
        arch = pkw["net_arch"]
        if extractor > head:
            field, value = "network.extractor_kwargs", kwargs
        elif "net_arch" in network and max(arch, default=0) >= features:
            field, value = "network.net_arch", arch
        elif meta["config"].get("net_arch") and max(arch, default=0) >= features:
            field, value = "config.net_arch", arch
        else:  # the flattened observation (or the actions) dominates
            field, value = "obs_shape", list(shape)
        raise fail(
            path,
            f"{METADATA_NAME}: {field}: {json.dumps(value)[:80]} declares a network of {total} "
            f"parameters, over the limit of {MAX_NETWORK_PARAMETERS}",
        )
    return total


def _build_q_net(meta: dict[str, Any], path: Path) -> Any:
    """The recorded Q-network on torch's ``meta`` device (shapes only, no memory, no RNG)."""
    import gymnasium as gym
    import numpy as np
    import torch
    from stable_baselines3.dqn.policies import QNetwork
    from torch import nn

    space = gym.spaces.Box(-np.inf, np.inf, shape=tuple(meta["obs_shape"]), dtype=np.float32)
    actions = gym.spaces.Discrete(meta["n_actions"])
    pkw = _policy_kwargs(meta, space, path)
    try:
        with torch.device("meta"):
            extractor = pkw["features_extractor_class"](
                space, **pkw.get("features_extractor_kwargs", {})
            )
            return QNetwork(
                space,
                actions,
                features_extractor=extractor,
                features_dim=extractor.features_dim,
                net_arch=pkw["net_arch"],
                activation_fn=nn.ReLU,
                normalize_images=pkw.get("normalize_images", True),
            )
    except (ValueError, TypeError, RuntimeError) as exc:
        raise fail(path, f"cannot build its network {meta['net']!r} ({exc})") from None


def _load_tensors(raw: bytes, path: Path) -> dict[str, Any]:
    import pickle

    import torch

    try:
        state = torch.load(io.BytesIO(raw), map_location="cpu", weights_only=True)
    except pickle.UnpicklingError:
        raise fail(
            path, f"{WEIGHTS_NAME} holds more than tensors (refused: loading it would run code)"
        ) from None
    except Exception as exc:  # torch raises many kinds on a damaged file
        msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise fail(path, f"{WEIGHTS_NAME} is not a tensor file ({msg[:200]})") from None
    if not isinstance(state, dict) or not all(isinstance(k, str) for k in state):
        raise fail(path, f"{WEIGHTS_NAME}: expected a mapping of tensor names to tensors")
    for key, value in state.items():
        if type(value) is not torch.Tensor or value.layout != torch.strided or value.is_quantized:
            raise fail(path, f"{WEIGHTS_NAME}: {key!r} is not a plain tensor")
        # each tensor owns exactly its bytes: no stride-0 broadcast or view of a small storage
        # standing for a large tensor, no large storage behind a small one
        stored = value.untyped_storage().nbytes()
        needed = value.numel() * value.element_size()
        if not value.is_contiguous() or value.storage_offset() != 0 or stored != needed:
            raise fail(
                path,
                f"{WEIGHTS_NAME}: {key!r} of shape {tuple(value.shape)} is not a contiguous "
                f"tensor of its own {needed} bytes (it is stored in {stored} bytes, strides "
                f"{value.stride()})",
            )
    return state


def _check_tensors(
    tensors: dict[str, Any], net: Any, path: Path, prefix: str, network: str
) -> None:
    """``tensors`` (named as in ``net``'s state dict) have exactly ``net``'s names, shapes and
    dtypes, and finite values; the errors name a tensor as ``prefix + name`` and the network
    as ``network``."""
    import torch

    expected = {k: (tuple(v.shape), v.dtype) for k, v in net.state_dict().items()}
    for what, names in (
        ("no tensor", set(expected) - set(tensors)),
        ("unexpected tensor", set(tensors) - set(expected)),
    ):
        if names:
            raise fail(path, f"{WEIGHTS_NAME}: {what} {prefix}{min(names)} (not {network})")
    for key, (shape, dtype) in expected.items():
        got = tensors[key]
        if tuple(got.shape) != shape or got.dtype != dtype:
            raise fail(
                path,
                f"{WEIGHTS_NAME}: {prefix}{key} has shape {tuple(got.shape)} {got.dtype}, "
                f"{network} needs {shape} {dtype}",
            )
        if not bool(torch.isfinite(got).all()):
            raise fail(path, f"{WEIGHTS_NAME}: {prefix}{key} holds NaN or infinite values")


def _match(state: dict[str, Any], q_net: Any, path: Path) -> dict[str, Any]:
    """The ``q_net.*`` tensors of ``state``, checked against the network's names, shapes, dtypes.

    ``q_net_target.*`` (SB3 saves the target network too) must be absent or mirror ``q_net``."""
    groups: dict[str, dict[str, Any]] = {"q_net": {}, "q_net_target": {}}
    for key, value in state.items():
        head, _, rest = key.partition(".")
        if head not in groups or not rest:
            raise fail(path, f"{WEIGHTS_NAME}: unexpected tensor {key!r}")
        groups[head][rest] = value
    network = f"the recorded network {_net_desc(q_net)}"
    for head, tensors in groups.items():
        if head != "q_net_target" or tensors:
            _check_tensors(tensors, q_net, path, f"{head}.", network)
    return groups["q_net"]


def _net_desc(q_net: Any) -> str:
    arch = [m.out_features for m in q_net.q_net if hasattr(m, "out_features")][:-1]
    name = type(q_net.features_extractor).__name__
    return f"({name}, hidden layers {arch})"


def load_model(path: str | Path) -> LoadedModel:
    """Read model ``path`` safely: its metadata and its Q-network (CPU, eval mode).

    A :class:`ModelFileError` (one line) when the file is not such a model. Leaves the
    process's global state (torch threads, random generators) alone.
    """
    path = Path(path)
    why = "not a DQN (evaluate it with --policy learned)"
    meta, q_net = _load_network(path, {MODEL_KINDS["dqn"]}, why, _build_q_net, _match)
    return LoadedModel(path=path, meta=meta, q_net=q_net)


def _load_network(
    path: Path, kinds: set[str] | frozenset[str], refusal: str, build: Any, match: Any
) -> tuple[dict[str, Any], Any]:
    """``(metadata, network)`` of model ``path`` of one of ``kinds`` (else ``refusal``): the
    network ``build(meta, path)`` makes on the meta device, filled on the CPU with the tensors
    ``match(state, net, path)`` accepts, in eval mode."""
    with open_model_zip(path) as zf:
        meta = _parse_metadata(read_member(zf, METADATA_NAME, path), path)
        raw = read_member(zf, WEIGHTS_NAME, path)
    if meta["kind"] not in kinds:
        raise fail(path, f"a {meta['kind']} model, {refusal}")
    net = build(meta, path)
    tensors = match(_load_tensors(raw, path), net, path)
    net = net.to_empty(device="cpu")
    net.load_state_dict(tensors, strict=True)
    net.train(False)
    return meta, net


# ---------------------------------------------------------------------------------- PPO


@dataclass(frozen=True)
class LoadedPPO:
    """A PPO model read by :func:`load_ppo_model`: its metadata and its actor-critic (eval mode)."""

    path: Path
    meta: dict[str, Any]
    net: Any
    """:class:`uavmulti.rl.ppo.ActorCritic`: observations -> action logits (``net.value``: values)."""


#: Copies of the feature extractor that SB3's PPO policy saves beside ``features_extractor``.
_EXTRACTOR_COPIES = ("pi_features_extractor", "vf_features_extractor")


def _build_actor_critic(meta: dict[str, Any], path: Path) -> Any:
    """The recorded actor-critic on torch's ``meta`` device (shapes only, no memory, no RNG)."""
    import gymnasium as gym
    import numpy as np
    import torch

    from .ppo import build_actor_critic

    space = gym.spaces.Box(-np.inf, np.inf, shape=tuple(meta["obs_shape"]), dtype=np.float32)
    pkw = _policy_kwargs(meta, space, path)
    try:
        with torch.device("meta"):
            extractor = pkw["features_extractor_class"](
                space, **pkw.get("features_extractor_kwargs", {})
            )
            return build_actor_critic(extractor, pkw["net_arch"], meta["n_actions"], "meta")
    except (ValueError, TypeError, RuntimeError) as exc:
        raise fail(path, f"cannot build its network {meta['net']!r} ({exc})") from None


def _match_ppo(state: dict[str, Any], net: Any, path: Path) -> dict[str, Any]:
    """The tensors of ``state`` the actor-critic takes, checked against its names, shapes and
    dtypes; SB3's copies of the extractor must be absent or equal to ``features_extractor``."""
    import torch

    own = {k: v for k, v in state.items() if k.partition(".")[0] not in _EXTRACTOR_COPIES}
    _check_tensors(own, net, path, "", "the recorded network")
    for key in sorted(set(state) - set(own)):
        twin = "features_extractor." + key.partition(".")[2]
        if twin not in own or not torch.equal(state[key], own[twin]):
            raise fail(path, f"{WEIGHTS_NAME}: {key} is not a copy of {twin}")
    return own


def load_ppo_model(path: str | Path) -> LoadedPPO:
    """Read PPO (or MaskablePPO) model ``path`` safely (as :func:`load_model` reads a DQN): its
    metadata and its actor-critic (CPU, eval mode); a one-line :class:`ModelFileError`
    otherwise."""
    path = Path(path)
    why = "not a PPO one"
    meta, net = _load_network(path, PPO_KINDS, why, _build_actor_critic, _match_ppo)
    return LoadedPPO(path=path, meta=meta, net=net)
