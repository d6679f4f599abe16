"""Action masks in PettingZoo's convention, for ``observation.action_mask: true``.

A UAV's mask is an ``int8`` array of ``n_actions`` entries, 1 where the action is legal: where the
slot would carry it out rather than refuse it (:mod:`uavmulti.sim.legality`, the rule the slot
itself refuses by, through :meth:`uavmulti.sim.step.WorldRules.action_masks`). With the option
every observation is the dict ``{"observation": <the mode's array>, "action_mask": <mask>}`` in
one :class:`gymnasium.spaces.Dict` shared by every UAV, and every ``info`` (after ``reset`` and
after each ``step``) holds the same mask under ``"action_mask"``. The masks are read-only, like
the observations; without the option nothing here runs.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from gymnasium import spaces

__all__ = ["MASK_KEY", "OBS_KEY", "add_masks", "masked_space"]

#: The dict observation's keys (PettingZoo's names).
OBS_KEY, MASK_KEY = "observation", "action_mask"


def masked_space(space: spaces.Space, n_actions: int) -> spaces.Dict:
    """The dict observation space around an observation mode's ``space``."""
    mask = spaces.Box(0, 1, shape=(n_actions,), dtype=np.int8)
    return spaces.Dict({OBS_KEY: space, MASK_KEY: mask})


def add_masks(
    agents: Sequence[str],
    observations: dict[str, Any],
    infos: dict[str, dict[str, Any]],
    masks: np.ndarray,
) -> None:
    """Wrap each agent's observation in the dict and put its mask (row i of ``masks``, (K,
    n_actions), made read-only here) in its ``info``, in place."""
    masks.setflags(write=False)
    for i, a in enumerate(agents):
        m = masks[i]
        observations[a] = {OBS_KEY: observations[a], MASK_KEY: m}
        infos[a][MASK_KEY] = m
