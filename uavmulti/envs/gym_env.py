"""The single-UAV Gymnasium env ``uavmulti/Coverage-v0``: the parallel env with K = 1, unwrapped.

``gymnasium.make("uavmulti/Coverage-v0", scenario="paper/large_var_k4")``; keyword overrides of
scenario fields pass through (``slots=20``). Observation, action, reward and episode end are
those of :class:`uavmulti.envs.coverage.CoverageParallelEnv` for ``uav_0``; ``info`` holds the reward terms
(and ``altitude`` / ``served`` where the scenario has altitude levels / a capacity). The action
space is the parallel env's: ``Discrete(9)``, or ``Discrete(11)`` (9 climb, 10 descend) with
``uavs.altitudes``.

Action masks: :meth:`CoverageEnv.action_masks` gives the UAV's legal actions now as a bool array
(1 = the slot carries the action out; :mod:`uavmulti.sim.legality`), the method sb3-contrib's
``MaskablePPO`` asks an env for; it changes nothing else. With the scenario option
``observation.action_mask: true`` the observation is the parallel env's dict
``{"observation": ..., "action_mask": ...}`` and ``info["action_mask"]`` holds the int8 mask
(:mod:`uavmulti.envs.action_masks`).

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
        return _own(obs["uav_0"]), infos["uav_0"]

    def step(self, action: Any):
        if isinstance(action, np.ndarray):
            action = action.item()
        obs, rew, term, trunc, info = self.par.step({"uav_0": action})
        return (
            _own(obs["uav_0"]),
            rew["uav_0"],
            term["uav_0"],
            trunc["uav_0"],
            info["uav_0"],
        )

    def action_masks(self) -> np.ndarray:
        """The UAV's legal actions now, bool (n_actions,) (module docstring)."""
        return self.par.action_mask(0).astype(bool)

    def render(self):
        return self.par.render()


def _own(obs: Any) -> Any:
    """A copy the caller owns of an observation (an array, or the dict of arrays with masks)."""
    if isinstance(obs, dict):
        return {k: np.array(v, copy=True) for k, v in obs.items()}
    return np.array(obs, copy=True)
