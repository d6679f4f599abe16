"""Model artifacts: the metadata a trained model carries, and saving a model with it.

A model is SB3's ``model.zip`` with one more member, ``uavmulti.json`` (:data:`METADATA_NAME`):
what the model was made for (scenario, its full settings, number of UAVs, observation mode,
shape and dtype, number of actions, slots, network with every size resolved, preset, seed,
scenario overrides, the training reward, the device it was trained on, the full training
configuration and the package version; see :func:`model_metadata`). The recorded scenario
(``scenario_config``; for a scenario family, the family's definition, ``family``) and overrides
are the scenario's (what the model is checked against when
it is evaluated); a training reward's overrides are recorded apart, in ``train_reward``, and the
training device never stops a model from loading elsewhere. This module writes that member;
:func:`read_model_metadata` reads it back through the safe loader
(:func:`uavmulti.rl.loader.read_metadata`: size limits, checked types). The member names live
in :mod:`uavmulti.rl.model_zip`, below both.
"""

from __future__ import annotations

import json
import zipfile
from dataclasses import asdict
from pathlib import Path
from typing import Any

from .. import __version__
from ..envs.coverage import CoverageParallelEnv
from ..io import atomic_path
from ..scenario import Scenario, ScenarioFamily, load_scenario
from .config import TrainConfig, scenario_overrides
from .loader import read_metadata
from .model_zip import METADATA_FORMAT, METADATA_NAME, MODEL_KINDS
from .networks import network_record
from .training_reward import training_reward

__all__ = [
    "export_policy",
    "METADATA_NAME",
    "METADATA_FORMAT",
    "model_metadata",
    "save_model",
    "write_model_zip",
    "read_model_metadata",
]


def _family_record(
    cfg: TrainConfig, family: ScenarioFamily, base: Scenario | ScenarioFamily | None
) -> dict[str, Any]:
    """The family a model is checked against: the training family with the run's scenario
    overrides but without the team size the run fixed (``--n-uavs``: SuperSuit trains one team
    size, and the demand observation does not depend on it), so the model is accepted for every
    team size in the family's range. Where the family cannot take the overrides without that
    fixed size (an observation whose shape depends on the team), the env's family is kept.
    ``base``: ``cfg.scenario`` already loaded (None: loaded here)."""
    base = load_scenario(base or cfg.scenario)
    if isinstance(base, ScenarioFamily):
        try:
            family = base.replace(**scenario_overrides(cfg))
        except ValueError:  # ScenarioError included
            pass
    return family.model_dump(mode="json")


def model_metadata(
    cfg: TrainConfig,
    env: CoverageParallelEnv,
    *,
    base: Scenario | ScenarioFamily | None = None,
    **extra: Any,
) -> dict[str, Any]:
    """What a model was made for: scenario, observation mode and shape, actions, network, version
    (``env``: the run's probe env; ``base``: ``cfg.scenario`` already loaded; ``extra``: more
    fields)."""
    space = env.obs_mode.space  # the observation without its action mask (BenchMARL's runs)
    # the same scenario with one more UAV (a start list fits one N only: the start does not
    # change the observation's shape, so probe from the centre)
    other = CoverageParallelEnv(env.scenario.replace(start="center"), n_uavs=env.n_uavs + 1)
    depends = tuple(other.obs_mode.space.shape) != tuple(space.shape)
    return {
        "format": METADATA_FORMAT,
        "kind": MODEL_KINDS[cfg.algo],
        "uavmulti_version": __version__,
        "scenario": env.scenario.name,
        "n_uavs": env.n_uavs,
        "obs_mode": env.scenario.observation.mode,
        "obs_shape": [int(s) for s in space.shape],
        "obs_dtype": str(space.dtype),
        "obs_shape_depends_on_n_uavs": bool(depends),
        "n_actions": int(env.action_space(env.possible_agents[0]).n),
        "slots": env.slots,
        "net": cfg.net,
        "network": network_record(cfg.net, space, cfg.net_arch),
        # the full settings: of the scenario, or of the family episodes are drawn from
        **(
            {"family": _family_record(cfg, family, base)}
            if (family := getattr(env, "family", None)) is not None
            else {"scenario_config": env.scenario.model_dump(mode="json")}
        ),
        "preset": cfg.preset,
        "seed": cfg.seed,
        "overrides": scenario_overrides(cfg),
        "train_reward": training_reward(cfg.reward).record(),
        "config": asdict(cfg),
        **extra,
    }


def save_model(model: Any, path: str | Path, meta: dict[str, Any]) -> Path:
    """Save an SB3 model to ``path`` (atomically) with ``uavmulti.json`` added inside the zip."""
    path = Path(path)
    with atomic_path(path, suffix=".zip") as tmp:
        model.save(tmp)
        with zipfile.ZipFile(tmp, "a") as zf:
            zf.writestr(METADATA_NAME, json.dumps(meta, indent=1, default=str))
    return path


def export_policy(src: str | Path, dst: str | Path) -> Path:
    """Write to ``dst`` (atomically) the model ``src`` as evaluation reads it: ``uavmulti.json``
    and the network's tensors only, deflated: a DQN's Q-network, a PPO model's actor and critic
    (its extractor once). The target network, the optimizer state and SB3's ``data`` are left
    out (a quarter of a training run's ``model.zip``: what ships with the package). ``src`` is
    read through the safe loader; the metadata gains ``exported_from`` (the source's sha256).
    The same source gives the same bytes."""
    import hashlib

    from .loader import load_model, load_ppo_model
    from .model_zip import PPO_KINDS, WEIGHTS_NAME

    src, dst = Path(src), Path(dst)
    if read_metadata(src)["kind"] in PPO_KINDS:
        ppo = load_ppo_model(src)
        loaded_meta, kept = ppo.meta, f"{WEIGHTS_NAME} (actor and critic)"
        state = {k: v.detach().clone() for k, v in ppo.net.state_dict().items()}
    else:
        dqn = load_model(src)
        loaded_meta, kept = dqn.meta, f"{WEIGHTS_NAME} (q_net only)"
        state = {f"q_net.{k}": v.detach().clone() for k, v in dqn.q_net.state_dict().items()}
    meta = {
        **loaded_meta,
        "exported_from": {
            "sha256": hashlib.sha256(src.read_bytes()).hexdigest(),
            "kept": [METADATA_NAME, kept],
        },
    }
    return write_model_zip(dst, meta, state)


def write_model_zip(dst: str | Path, meta: dict[str, Any], state: dict[str, Any]) -> Path:
    """Write ``dst`` (atomically): ``uavmulti.json`` (``meta``) and ``policy.pth`` (the tensors
    ``state``, saved with ``torch.save``), deflated, with fixed dates (the same input gives the
    same bytes): what evaluation reads of a model."""
    import io

    import torch

    from .model_zip import WEIGHTS_NAME

    dst = Path(dst)
    weights = io.BytesIO()
    torch.save(state, weights)
    with atomic_path(dst, suffix=".zip") as tmp:
        with zipfile.ZipFile(tmp, "w") as zf:
            for name, data in (
                (METADATA_NAME, json.dumps(meta, indent=1, default=str).encode("utf-8")),
                (WEIGHTS_NAME, weights.getvalue()),
            ):
                info = zipfile.ZipInfo(name, date_time=(1980, 1, 1, 0, 0, 0))
                info.compress_type = zipfile.ZIP_DEFLATED
                zf.writestr(info, data)
    return dst


def read_model_metadata(path: str | Path) -> dict[str, Any]:
    """The checked ``uavmulti.json`` of model ``path``, read within the loader's size limits
    (:func:`uavmulti.rl.loader.read_metadata`); a one-line
    :class:`~uavmulti.rl.model_zip.ModelFileError` (a ValueError) when it is not such a model."""
    return read_metadata(path)
