"""Which PPO learner trains a run: :func:`ppo_class` (the model class) and :func:`learner_env`
(the vector env it trains on), by ``TrainConfig.algo`` (:data:`~uavmulti.rl.learners.SB3_PPO`).

``ppo`` is SB3's PPO on the run's vector env (:mod:`uavmulti.rl.ppo`); ``maskable_ppo`` is
sb3-contrib's MaskablePPO (:mod:`uavmulti.rl.maskable`, imported only for it: the ``maskable``
extra) on the same vector env telling each entry's legal actions.
"""

from __future__ import annotations

from typing import Any

from .ppo import UavPPO

__all__ = ["learner_env", "ppo_class"]


def ppo_class(algo: str) -> type[Any]:
    """The model class of PPO learner ``algo`` (``ppo`` or ``maskable_ppo``)."""
    if algo == "maskable_ppo":
        from .maskable import UavMaskablePPO  # the ``maskable`` extra

        return UavMaskablePPO
    return UavPPO


def learner_env(algo: str, venv: Any) -> Any:
    """The vector env PPO learner ``algo`` trains on: ``venv``, or for ``maskable_ppo`` ``venv``
    telling each entry's legal actions (:func:`uavmulti.rl.maskable.masked_vec_env`)."""
    if algo == "maskable_ppo":
        from .maskable import masked_vec_env

        return masked_vec_env(venv)
    return venv
