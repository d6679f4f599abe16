"""The single-UAV Gymnasium env ``uavmulti/Coverage-v0``: the parallel env with K = 1, unwrapped.

``gymnasium.make("uavmulti/Coverage-v0", scenario="paper/large_var_k4")``; keyword overrides of
scenario fields pass through (``slots=20``). Observation, action, reward and episode end are
those of :class:`uavmulti.envs.coverage.CoverageParallelEnv` for ``uav_0``; ``info`` holds the reward terms
(and ``altitude`` / ``served`` where the scenario has altitude levels / a capacity). The action
space is the parallel env's: ``Discrete(9)``, or ``Discrete(11)`` (9 climb, 10 descend) with
``uavs.altitudes``.

Observations are copies the caller owns (writable, sharing memory with nothing): the parallel
env hands out read-only views of one episode buffer whose consecutive windows overlap in memory,
and Gymnasium's ``check_env`` requires that no two returned observations share memory.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from ..scenario import Scenario
from .coverage import CoverageParallelEnv

__all__ = ["CoverageEnv"]


class CoverageEnv(gym.Env):
    """One UAV over the hover lattice (the paper's setting) as a Gymnasium env."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 4}

    def __init__(
        self,
        scenario: Scenario | str = "paper/large_var_k4",
        render_mode: str | None = None,
        **overrides: Any,
    ):
        self.par = CoverageParallelEnv(scenario, n_uavs=1, render_mode=render_mode, **overrides)
        self.render_mode = render_mode
        self.observation_space = self.par.observation_space("uav_0")
        self.action_space = self.par.action_space("uav_0")

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        obs, infos = self.par.reset(seed=seed, options=options)
        return np.array(obs["uav_0"], copy=True), infos["uav_0"]

    def step(self, action: Any):
        if isinstance(action, np.ndarray):
            action = action.item()
        obs, rew, term, trunc, info = self.par.step({"uav_0": action})
        return (
            np.array(obs["uav_0"], copy=True),
            rew["uav_0"],
            term["uav_0"],
            trunc["uav_0"],
            info["uav_0"],
        )

    def render(self):
        return self.par.render()
