"""The network a BenchMARL run exports, as plain torch modules: :class:`MarlNet`.

A multi-agent run (:mod:`uavmulti.rl.marl`) trains one network shared by every UAV: for MAPPO
and IPPO the actor (observation -> action logits), for QMIX, VDN and IQL the agent Q-network
(observation -> Q-values; the mixer is training's only). Both are BenchMARL's MLP: linear
layers with tanh between them. :class:`MarlNet` holds the same layers (the same tensor names:
``mlp.0.weight``, ``mlp.0.bias``, ``mlp.2.weight``, ...) and is rebuilt from the model's
``marl_network`` record (:func:`check_record`, :func:`build_marl_net`), so an exported model
runs without BenchMARL installed. The input is the observation flattened (the training task
flattens it the same way).
"""

from __future__ import annotations

import math
from typing import Any

import torch as th
from torch import nn

from .model_zip import MAX_NETWORK_PARAMETERS, METADATA_NAME, fail

__all__ = [
    "ACTIVATIONS",
    "declared_marl_parameters",
    "MarlNet",
    "build_marl_net",
    "check_record",
    "marl_record",
    "n_inputs",
    "record_parameters",
]

#: Activation names a record may give -> the torch module (BenchMARL's MLP default: tanh).
ACTIVATIONS: dict[str, type[nn.Module]] = {"tanh": nn.Tanh, "relu": nn.ReLU}
_MAX_LAYERS = 16
_MAX_WIDTH = 2**20


class MarlNet(nn.Module):
    """Flattened observations ``(batch, *obs_shape)`` -> outputs ``(batch, n_actions)``: the
    actor's logits or the Q-values (:attr:`outputs` says which)."""

    def __init__(self, sizes: list[int], activation: str, outputs: str) -> None:
        super().__init__()
        layers: list[nn.Module] = []
        for i, (a, b) in enumerate(zip(sizes, sizes[1:], strict=False)):
            if i:
                layers.append(ACTIVATIONS[activation]())
            layers.append(nn.Linear(a, b))
        self.mlp = nn.Sequential(*layers)
        self.outputs = outputs

    def forward(self, obs: th.Tensor) -> th.Tensor:
        return self.mlp(obs.flatten(1))

    def probabilities(self, obs: th.Tensor) -> th.Tensor:
        """The actor's action probabilities (the softmax of its logits)."""
        return th.distributions.Categorical(logits=self(obs)).probs


def marl_record(sizes: list[int], activation: str, outputs: str) -> dict[str, Any]:
    """The ``marl_network`` metadata of a network of layer ``sizes`` (input first)."""
    return {"sizes": [int(s) for s in sizes], "activation": activation, "outputs": outputs}


def check_record(record: Any, n_inputs: int, n_actions: int) -> str | None:
    """What is wrong with a ``marl_network`` record for ``n_inputs`` observation floats and
    ``n_actions`` actions, to follow the record's name (``: expected ...``, ``.sizes: ...``);
    None: nothing."""
    if not isinstance(record, dict) or set(record) != {"sizes", "activation", "outputs"}:
        return ": expected an object with sizes, activation, outputs"
    sizes = record["sizes"]
    ok = isinstance(sizes, list) and 2 <= len(sizes) <= _MAX_LAYERS
    if not ok or not all(type(s) is int and 1 <= s <= _MAX_WIDTH for s in sizes):
        return f".sizes: expected a list of 2 to {_MAX_LAYERS} positive sizes"
    if sizes[0] != n_inputs or sizes[-1] != n_actions:
        return (
            f".sizes: {sizes[0]} inputs and {sizes[-1]} outputs, the model's observation has "
            f"{n_inputs} floats and {n_actions} actions"
        )
    if record["activation"] not in ACTIVATIONS:
        return f".activation: expected one of {', '.join(ACTIVATIONS)}"
    if record["outputs"] not in ("logits", "q_values"):
        return ".outputs: expected 'logits' or 'q_values'"
    return None


def record_parameters(record: dict[str, Any]) -> int:
    """Parameters of the network a (checked) record declares."""
    sizes = record["sizes"]
    return sum(a * b + b for a, b in zip(sizes, sizes[1:], strict=False))


def build_marl_net(record: dict[str, Any], device: Any = "cpu") -> MarlNet:
    """The network of a (checked) record on torch ``device`` (``meta``: shapes only)."""
    with th.device(device):
        return MarlNet(list(record["sizes"]), record["activation"], record["outputs"])


def n_inputs(obs_shape: list[int]) -> int:
    """Floats of a flattened observation of ``obs_shape``."""
    return math.prod(obs_shape)


def declared_marl_parameters(meta: dict[str, Any], path: Any) -> int:
    """Parameters of the ``marl_network`` a BenchMARL model's (checked) metadata declares,
    checked against its observation and actions and within the loader's
    :data:`~uavmulti.rl.model_zip.MAX_NETWORK_PARAMETERS`; a one-line ``ModelFileError``
    naming the field otherwise."""
    record = meta.get("marl_network")
    wrong = check_record(record, n_inputs(meta["obs_shape"]), meta["n_actions"])
    if wrong is not None:
        raise fail(path, f"{METADATA_NAME}: marl_network{wrong}")
    total = record_parameters(record)
    if total > MAX_NETWORK_PARAMETERS:
        raise fail(
            path,
            f"{METADATA_NAME}: marl_network.sizes: {record['sizes']} declares a network of "
            f"{total} parameters, over the limit of {MAX_NETWORK_PARAMETERS}",
        )
    return total
