"""The uavmulti world as a BenchMARL task: :class:`UavTask` and :class:`FlatObservations`.

:class:`FlatObservations` is a PettingZoo parallel env over
:class:`~uavmulti.rl.vec_env.EpisodeStatsWrapper` (the training reward's scale, the first
reset's seed, the episode's figures at its end): each UAV's observation flattened to one
float32 vector (BenchMARL's MLP reads vectors), with ``observation.action_mask`` on a dict of
that vector and the mask (TorchRL moves the mask to ``("agents", "action_mask")``, which
MAPPO/IPPO's masked categorical and QMIX/VDN/IQL's Q-value argmax read), the global
:meth:`~uavmulti.envs.coverage.CoverageParallelEnv.state` for MAPPO's critic and QMIX's mixer,
and no infos (each finished episode's figures go to ``sink`` instead, for the learning curve).

:class:`UavTask` is BenchMARL's ``TaskClass`` for it: every UAV in one group ``agents`` (the
parameters are shared), TorchRL's ``PettingZooWrapper`` over :class:`FlatObservations`, env
copy i seeded ``seed + i`` (as the DQN's copies). Needs BenchMARL (the ``marl`` extra).
"""

from __future__ import annotations

import warnings
from collections.abc import Callable
from typing import Any

import numpy as np
from benchmarl.environments.common import TaskClass
from benchmarl.experiment.callback import Callback
from gymnasium import spaces
from pettingzoo import ParallelEnv
from torchrl.data import Composite
from torchrl.envs import EnvBase, PettingZooWrapper

from ..envs.action_masks import MASK_KEY, OBS_KEY
from ..envs.coverage import CoverageParallelEnv
from .vec_env import EPISODE_KEY, EpisodeStatsWrapper

__all__ = ["GROUP", "CurveCallback", "FlatObservations", "UavTask"]

#: The one agent group: every UAV, one network.
GROUP = "agents"


class FlatObservations(ParallelEnv):
    """The env of a run for TorchRL (module docstring)."""

    metadata = {"name": "uavmulti_coverage_flat_v0", "render_modes": [], "is_parallelizable": True}

    def __init__(
        self,
        env: CoverageParallelEnv,
        seed: int,
        reward_scale: float,
        sink: list[dict[str, Any]] | None = None,
    ) -> None:
        self.env = env
        self.inner = EpisodeStatsWrapper(env, first_seed=seed, reward_scale=reward_scale)
        self.sink = sink
        self.render_mode = None
        self.possible_agents = env.possible_agents
        self.masked = env.masked
        base = env.obs_mode.space
        flat = spaces.Box(
            np.asarray(base.low, dtype=np.float32).ravel(),
            np.asarray(base.high, dtype=np.float32).ravel(),
            dtype=np.float32,
        )
        mask = spaces.Box(0, 1, shape=(env.n_actions,), dtype=np.int8)
        self._space: spaces.Space = (
            spaces.Dict({OBS_KEY: flat, MASK_KEY: mask}) if self.masked else flat
        )
        self.state_space = env.state_space

    @property
    def agents(self) -> list[str]:  # type: ignore[override]
        return self.env.agents

    def observation_space(self, agent: str) -> spaces.Space:
        return self._space

    def action_space(self, agent: str) -> spaces.Space:
        return self.env.action_space(agent)

    def _flat(self, obs: dict[str, Any]) -> dict[str, Any]:
        if self.masked:
            return {
                a: {OBS_KEY: np.asarray(o[OBS_KEY], np.float32).ravel(), MASK_KEY: o[MASK_KEY]}
                for a, o in obs.items()
            }
        return {a: np.asarray(o, np.float32).ravel() for a, o in obs.items()}

    def reset(self, seed: int | None = None, options: dict | None = None) -> tuple[dict, dict]:
        obs, _ = self.inner.reset(seed=seed, options=options)
        return self._flat(obs), {a: {} for a in obs}

    def step(self, actions: dict[str, Any]) -> tuple[dict, dict, dict, dict, dict]:
        acts = {a: int(x) for a, x in actions.items()}
        obs, rew, term, trunc, info = self.inner.step(acts)
        first = self.possible_agents[0]
        episode = info.get(first, {}).get(EPISODE_KEY)
        if episode is not None and self.sink is not None:
            self.sink.append(dict(episode))
        return self._flat(obs), rew, term, trunc, {a: {} for a in obs}

    def state(self) -> np.ndarray:
        return self.env.state()

    def render(self) -> None:
        return None

    def close(self) -> None:
        self.inner.close()


class _EnvFactory:
    """A new :class:`FlatObservations` in TorchRL per call; call i seeds its first reset with
    ``seed + i``."""

    def __init__(self, make: Callable[[], CoverageParallelEnv], seed: int, task: UavTask) -> None:
        self.make, self.seed, self.task, self.calls = make, seed, task, 0

    def __call__(self) -> EnvBase:
        seed = self.seed + self.calls
        self.calls += 1
        flat = FlatObservations(self.make(), seed, self.task.config["reward_scale"], self.task.sink)
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message=".*PettingZoo in TorchRL is tested.*")
            return PettingZooWrapper(
                env=flat,
                return_state=True,
                group_map={GROUP: list(flat.possible_agents)},
                categorical_actions=True,
                seed=seed,
                device=self.task.config["device"],
            )


def _group_entry(env: EnvBase, name: str) -> Composite:
    """The env's observation spec with the group's entry ``name`` only (no state)."""
    spec = env.observation_spec.clone()
    for key in list(spec[GROUP].keys()):
        if key != name:
            del spec[GROUP][key]
    del spec["state"]
    return spec


class UavTask(TaskClass):
    """A uavmulti scenario as a BenchMARL task. ``make``: a function giving a training env
    (:class:`CoverageParallelEnv`); ``config``: ``slots`` (episode length), ``reward_scale``,
    ``device`` (of the envs' tensors); ``sink``: where finished episodes' figures go."""

    def __init__(
        self,
        name: str,
        config: dict[str, Any],
        make: Callable[[], CoverageParallelEnv],
        sink: list[dict[str, Any]],
    ) -> None:
        super().__init__(name, config)
        self.make, self.sink = make, sink
        self._calls = 0

    def get_env_fun(
        self, num_envs: int, continuous_actions: bool, seed: int | None, device: Any
    ) -> Callable[[], EnvBase]:
        # BenchMARL asks for the test env first, then the training envs' function: keep the
        # training copies' seeds those of the DQN's (seed + i) and the test env's apart
        first = int(seed or 0) + (1_000_000 if self._calls == 0 else 0)
        self._calls += 1
        return _EnvFactory(self.make, first, self)

    def supports_continuous_actions(self) -> bool:
        return False

    def supports_discrete_actions(self) -> bool:
        return True

    def max_steps(self, env: EnvBase) -> int:
        return int(self.config["slots"])

    def has_render(self, env: EnvBase) -> bool:
        return False

    def group_map(self, env: EnvBase) -> dict[str, list[str]]:
        return env.group_map

    def state_spec(self, env: EnvBase) -> Composite | None:
        return Composite({"state": env.observation_spec["state"].clone()})

    def action_mask_spec(self, env: EnvBase) -> Composite | None:
        if (GROUP, "action_mask") not in env.observation_spec.keys(True, True):
            return None
        return _group_entry(env, "action_mask")

    def observation_spec(self, env: EnvBase) -> Composite:
        return _group_entry(env, "observation")

    def info_spec(self, env: EnvBase) -> Composite | None:
        return None

    def action_spec(self, env: EnvBase) -> Composite:
        return env.full_action_spec

    @staticmethod
    def env_name() -> str:
        return "uavmulti"

    def __getstate__(self) -> dict[str, Any]:
        # BenchMARL pickles its task into its folder: the name and settings, no env factory
        return {"name": self.name, "config": dict(self.config)}


class CurveCallback(Callback):
    """After each collected batch: the episodes that finished in it (``sink``) become
    learning-curve rows (``curve``) with the transitions so far (frames × ``n_uavs``) and the
    exploration ε of the collection policy (0 for MAPPO and IPPO)."""

    def __init__(self, sink: list[dict[str, Any]], n_uavs: int) -> None:
        super().__init__()
        self.sink, self.n_uavs = sink, n_uavs
        self.curve: list[dict[str, Any]] = []

    def on_batch_collected(self, batch: Any) -> None:
        eps = 0.0
        for m in self.experiment.policy.modules():
            if hasattr(m, "eps"):
                eps = float(m.eps)
        steps = int(self.experiment.total_frames) * self.n_uavs
        for ep in self.sink:
            self.curve.append({"episode": len(self.curve) + 1, "timesteps": steps, **ep})
            self.curve[-1]["epsilon"] = eps
        self.sink.clear()

    def __getstate__(self) -> dict[str, Any]:
        # BenchMARL pickles its callbacks into its folder: not the experiment nor the curve
        return {"n_uavs": self.n_uavs}
