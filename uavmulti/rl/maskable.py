"""MaskablePPO for training (``--algo maskable_ppo``, the ``maskable`` extra: sb3-contrib).

:class:`UavMaskablePPO` is sb3-contrib's ``MaskablePPO`` (PPO whose distribution gives the
refused actions probability 0, in the rollouts and in the updates) with what the run's
callback and checkpoints read of a model (:class:`~uavmulti.rl.ppo.OnPolicyRun`); it is built,
seeded, checkpointed, resumed and saved exactly as our PPO (:mod:`uavmulti.rl.ppo`,
:mod:`uavmulti.rl.train`), on the same network (its policy has the same modules, so a model
file has the same tensors and the safe loader reads it as a PPO model's).

The masks: MaskablePPO asks its vector env for ``env_method("action_masks")`` before every
step. SuperSuit's vector env has no such method, so :func:`masked_vec_env` wraps the run's
vector env in :class:`ActionMaskVecEnv`, which answers it from the env copies themselves:
entry ``i`` (copy by copy, the UAVs in ``possible_agents`` order, as SuperSuit orders them)
gets its UAV's :meth:`~uavmulti.envs.coverage.CoverageParallelEnv.action_mask` now, the rule
the slot refuses by (:mod:`uavmulti.sim.legality`). The observations stay plain arrays: the
scenario's ``observation.action_mask`` is not needed (and, as for every SB3 learner, refused
in training).
"""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np
from sb3_contrib import MaskablePPO
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper
from stable_baselines3.common.vec_env.base_vec_env import VecEnvIndices

from .ppo import OnPolicyRun
from .vec_env import copies_of

__all__ = ["ActionMaskVecEnv", "UavMaskablePPO", "entry_masks", "masked_vec_env"]

#: The env method MaskablePPO calls for the masks (sb3-contrib's ``EXPECTED_METHOD_NAME``).
MASKS_METHOD = "action_masks"


class UavMaskablePPO(OnPolicyRun, MaskablePPO):
    """sb3-contrib's MaskablePPO, with the attributes the run's callback and checkpoints read."""


def entry_masks(venv: Any) -> np.ndarray:
    """The legal actions of every entry of a vector env made by
    :func:`uavmulti.rl.vec_env.make_vec_env`: bool ``(entries, n_actions)``, entries in the
    vector env's order (copy by copy, each copy's UAVs in ``possible_agents`` order)."""
    rows = [
        copy.unwrapped.action_mask(agent)
        for copy in copies_of(venv)
        for agent in copy.possible_agents
    ]
    return np.stack(rows).astype(bool)


class ActionMaskVecEnv(VecEnvWrapper):
    """A vector env of :func:`~uavmulti.rl.vec_env.make_vec_env` that answers
    ``env_method("action_masks")`` with each entry's legal actions (:func:`entry_masks`)."""

    def __init__(self, venv: VecEnv) -> None:
        super().__init__(venv)

    def reset(self) -> Any:
        return self.venv.reset()

    def step_wait(self) -> Any:
        return self.venv.step_wait()

    def has_attr(self, attr_name: str) -> bool:
        return attr_name == MASKS_METHOD or self.venv.has_attr(attr_name)

    def env_method(
        self,
        method_name: str,
        *method_args: Any,
        indices: VecEnvIndices = None,
        **method_kwargs: Any,
    ) -> list[Any]:
        if method_name != MASKS_METHOD:
            return self.venv.env_method(method_name, *method_args, indices=indices, **method_kwargs)
        masks = entry_masks(self.venv)
        return list(masks[list(self._get_indices(indices))])


def masked_vec_env(venv: VecEnv) -> ActionMaskVecEnv:
    """``venv`` (from :func:`~uavmulti.rl.vec_env.make_vec_env`) telling MaskablePPO the legal
    actions of its entries."""
    with warnings.catch_warnings():  # SuperSuit's vector env has no per-entry render_mode
        warnings.filterwarnings("ignore", message=".*render_mode.*")
        return ActionMaskVecEnv(venv)
