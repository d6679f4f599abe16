"""Loading a BenchMARL model safely: :func:`load_marl_model`.

A model of ``--algo mappo|ippo|qmix|vdn|iql`` (:mod:`uavmulti.rl.marl`) holds ``uavmulti.json``
and ``policy.pth`` like every model; its network is the plain MLP its ``marl_network`` record
describes (:mod:`uavmulti.rl.marl_net`). It is read with the rules of :mod:`uavmulti.rl.loader`
(the container's limits, metadata types, the declared size before anything is built, tensors
only, names, shapes, dtypes and finite values matched exactly): nothing in the file is
unpickled, and BenchMARL is not needed.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from .loader import LoadedPPO, _check_tensors, _load_network, _parse_metadata
from .model_zip import MARL_KINDS, METADATA_NAME, fail, open_model_zip, read_member

__all__ = ["load_marl_model"]


def _build(meta: dict[str, Any], path: Path) -> Any:
    from .marl_net import build_marl_net

    return build_marl_net(meta["marl_network"], "meta")


def _match(state: dict[str, Any], net: Any, path: Path) -> dict[str, Any]:
    from torch import nn

    linears = [m for m in net.mlp if isinstance(m, nn.Linear)]
    sizes = [linears[0].in_features, *(m.out_features for m in linears)]
    _check_tensors(state, net, path, "", f"the recorded network (sizes {sizes})")
    return state


def load_marl_model(path: str | Path) -> LoadedPPO:
    """Read a BenchMARL model ``path`` safely: its metadata and its network,
    :class:`~uavmulti.rl.marl_net.MarlNet` (CPU, eval mode: the actor's logits or the agent
    Q-network's values); a one-line :class:`~uavmulti.rl.model_zip.ModelFileError` otherwise."""
    path = Path(path)
    with open_model_zip(path) as zf:
        kind = _parse_metadata(read_member(zf, METADATA_NAME, path), path)["kind"]
    if kind not in MARL_KINDS:
        raise fail(path, f"a {kind} model, not a BenchMARL one")
    meta, net = _load_network(path, {kind}, "not a BenchMARL one", _build, _match)
    return LoadedPPO(path=path, meta=meta, net=net)
