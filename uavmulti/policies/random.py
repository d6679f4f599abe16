"""``random``: a uniform action per UAV per slot (the paper's random baseline), out of the env's
``rules.n_actions`` (9 moves; 11 with altitude levels)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .base import Policy, register_policy

if TYPE_CHECKING:
    from ..envs.coverage import CoverageParallelEnv


@register_policy("random")
class RandomPolicy(Policy):
    name = "random"

    def act(self, env: CoverageParallelEnv, observations: dict[str, np.ndarray]) -> dict[str, int]:
        acts = self.rng.integers(0, env.rules.n_actions, size=len(env.agents)).tolist()
        return dict(zip(env.agents, acts, strict=True))
