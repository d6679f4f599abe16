"""The training path's env side: PettingZoo parallel env -> SuperSuit -> an SB3 VecEnv.

``uavmulti.parallel_env`` (K UAVs) is wrapped in :class:`EpisodeStatsWrapper` (episode metrics in the
last step's info, a per-copy seed, and the training reward's scale), then SuperSuit's ``pettingzoo_env_to_vec_env_v1`` makes
each UAV one entry of a vector env and ``concat_vec_envs_v1(..., base_class="stable_baselines3")``
stacks C copies: the SB3 VecEnv has K·C entries and one network serves all UAVs (parameter
sharing). SB3 counts timesteps over all K·C entries.

Seeding: ``concat_vec_envs_v1`` copies the env with cloudpickle and SB3 resets without a seed,
so each copy gets its own seed (base seed + copy index) through :func:`seed_copies`, used by the
copy's first reset; later resets continue the copy's generator.

Each copy remembers how its last reset started (:attr:`EpisodeStatsWrapper.last_reset`: the seed, or
the state of the env's generator just before the reset drew the episode) and the actions it
took since (:attr:`EpisodeStatsWrapper.actions`). :func:`reset_records` and :func:`replay_resets` use
them to resume a run exactly: restored, the copies' next reset draws the same episodes again and
replays each copy's actions, so a copy stopped in the middle of an episode (copies whose T
differs, as on a scenario family, do not end their episodes together) continues from the same
slot, with the same world and generator state.
"""

from __future__ import annotations

import math
import warnings
from typing import Any

import numpy as np
import supersuit as ss
from pettingzoo import ParallelEnv
from stable_baselines3.common.vec_env import VecEnv, VecMonitor

from ..envs.coverage import CoverageParallelEnv
from ..scenario import Scenario
from ..sim.metrics import avg_delay, first_cover_counts

__all__ = [
    "EpisodeStatsWrapper",
    "make_vec_env",
    "seed_copies",
    "copies_of",
    "reset_records",
    "replay_resets",
    "EPISODE_KEY",
]

#: Key of the episode metrics dict put in the first UAV's info at the last slot.
EPISODE_KEY = "uavmulti_episode"


class EpisodeStatsWrapper(ParallelEnv):
    """A thin parallel-env wrapper: at the last slot it adds ``info[EPISODE_KEY]`` =
    ``{"distinct_users", "avg_delay", "fairness"}`` to the first UAV's info (read from the
    env's state before SuperSuit resets it), its first reset uses ``first_seed``, and every
    reward is multiplied by ``reward_scale`` (1: the env's rewards as they are)."""

    def __init__(
        self,
        env: CoverageParallelEnv,
        first_seed: int | None = None,
        reward_scale: float = 1.0,
    ) -> None:
        if not (isinstance(reward_scale, int | float) and reward_scale > 0):
            raise ValueError(f"reward_scale: expected a positive number, got {reward_scale!r}")
        self.env = env
        self.first_seed = first_seed
        self.reward_scale = float(reward_scale)
        self.last_reset: dict[str, Any] | None = None
        self.actions: list[list[int]] = []
        """The actions of this episode so far, one list per slot in ``agents`` order."""
        self.replay: list[list[int]] = []
        """Actions the next reset replays after drawing the episode (:func:`replay_resets`)."""
        self.metadata = env.metadata
        self.render_mode = env.render_mode
        self.possible_agents = env.possible_agents
        self.observation_spaces = env.observation_spaces
        self.action_spaces = env.action_spaces

    @property
    def unwrapped(self) -> CoverageParallelEnv:
        return self.env

    @property
    def agents(self) -> list[str]:  # type: ignore[override]
        return self.env.agents

    def observation_space(self, agent: str):
        return self.env.observation_space(agent)

    def action_space(self, agent: str):
        return self.env.action_space(agent)

    def reset(self, seed: int | None = None, options: dict | None = None):
        if seed is None and self.first_seed is not None:
            seed, self.first_seed = self.first_seed, None
        self.last_reset = {"seed": int(seed)} if seed is not None else {"rng": _states(self.env)}
        obs, infos = self.env.reset(seed=seed, options=options)
        self.actions = []
        replay, self.replay = self.replay, []
        for slot in replay:  # a resumed copy: back to the slot its checkpoint was taken in
            obs = self.step(dict(zip(self.env.agents, slot, strict=True)))[0]
            if not self.env.agents:
                raise ValueError("replay_resets: the recorded actions run past the episode's end")
        return obs, infos

    def step(self, actions: dict[str, Any]):
        self.actions.append([int(actions[a]) for a in self.env.agents])
        obs, rew, term, trunc, info = self.env.step(actions)
        if self.reward_scale != 1.0:
            rew = {a: r * self.reward_scale for a, r in rew.items()}
        if not self.env.agents:  # the episode ended in this slot
            st = self.env.world
            assert st is not None
            d = avg_delay(first_cover_counts(st.newly))
            first = self.env.possible_agents[0]
            info[first] = {
                **info[first],
                EPISODE_KEY: {
                    "distinct_users": int(st.distinct_users),
                    "avg_delay": None if math.isnan(d) else float(d),
                    "fairness": float(st.tally.jain),
                },
            }
        return obs, rew, term, trunc, info

    def render(self):
        return self.env.render()

    def close(self) -> None:
        self.env.close()

    def state(self) -> np.ndarray:  # pragma: no cover - PettingZoo API, unused
        raise NotImplementedError


def copies_of(venv: Any) -> list[EpisodeStatsWrapper]:
    """The :class:`EpisodeStatsWrapper` copies inside a vector env made by :func:`make_vec_env`."""
    inner = venv
    while not hasattr(inner, "vec_envs"):
        inner = inner.venv
    return [v.par_env for v in inner.vec_envs]


def _generators(env: CoverageParallelEnv) -> dict[str, np.random.Generator]:
    """The env's random generators by attribute name: the one its reset draws users and starts
    from (``_rng``) and any other it keeps (a scenario family's, which draws the scenario)."""
    return {k: v for k, v in sorted(vars(env).items()) if isinstance(v, np.random.Generator)}


def _states(env: CoverageParallelEnv) -> dict[str, Any]:
    return {name: g.bit_generator.state for name, g in _generators(env).items()}


def _set_states(env: CoverageParallelEnv, states: dict[str, Any]) -> None:
    if "bit_generator" in states:  # written when the env had one generator: ``_rng``'s state
        states = {"_rng": states}
    for name in states:  # a generator the env makes on its first reset (a family's): make it
        if getattr(env, name, 0) is None:
            setattr(env, name, np.random.default_rng())
    gens = _generators(env)
    if set(states) != set(gens):
        raise ValueError(
            f"replay_resets: the records name the generators {sorted(states)}, the env has "
            f"{sorted(gens)}"
        )
    for name, state in states.items():
        gens[name].bit_generator.state = state


def reset_records(venv: Any) -> list[dict[str, Any]]:
    """Per copy, how its last reset started and (``actions``, only where it took any) the
    actions of its episode so far (JSON-able; see :func:`replay_resets`)."""
    out = []
    for i, copy in enumerate(copies_of(venv)):
        if copy.last_reset is None:
            raise RuntimeError(f"copy {i} of the vector env was never reset")
        out.append({**copy.last_reset, **({"actions": copy.actions} if copy.actions else {})})
    return out


def replay_resets(venv: Any, records: list[dict[str, Any]]) -> None:
    """Make each copy's next reset start as its reset recorded in ``records`` did, then replay
    the recorded actions: the copy is back in the slot where the records were taken."""
    copies = copies_of(venv)
    if len(records) != len(copies):
        raise ValueError(f"expected {len(copies)} env copies, the records have {len(records)}")
    for copy, rec in zip(copies, records, strict=True):
        if "seed" in rec:
            copy.first_seed = int(rec["seed"])
        else:
            copy.first_seed = None
            _set_states(copy.env, rec["rng"])
        copy.replay = [[int(a) for a in slot] for slot in rec.get("actions", [])]


def _mixed_teams(
    scenario: Scenario | str, teams: list[int], overrides: dict[str, Any], reward_scale: float
) -> VecEnv:
    from supersuit.vector.concat_vec_env import ConcatVecEnv
    from supersuit.vector.sb3_vector_wrapper import SB3VecEnvWrapper

    def one(team: int) -> Any:
        env = CoverageParallelEnv(scenario, n_uavs=team, **overrides)
        return ss.pettingzoo_env_to_vec_env_v1(EpisodeStatsWrapper(env, reward_scale=reward_scale))

    vecs = [one(int(k)) for k in teams]
    spaces_ = {(repr(v.observation_space), repr(v.action_space)) for v in vecs}
    if len(spaces_) != 1:
        raise ValueError("teams: the copies' observation or action spaces differ by team size")
    fns = [lambda v=v: v for v in vecs]
    return SB3VecEnvWrapper(ConcatVecEnv(fns, vecs[0].observation_space, vecs[0].action_space))


def seed_copies(venv: Any, seed: int) -> None:
    """Give copy i of ``venv`` the seed ``seed + i`` for its next reset."""
    for i, copy in enumerate(copies_of(venv)):
        copy.first_seed = int(seed) + i


def make_vec_env(
    scenario: Scenario | str,
    n_uavs: int | None = None,
    n_envs: int = 1,
    seed: int = 0,
    overrides: dict[str, Any] | None = None,
    monitor: bool = True,
    reward_scale: float = 1.0,
    teams: list[int] | None = None,
) -> VecEnv:
    """An SB3 VecEnv of ``n_envs`` copies of the scenario's env, one entry per UAV and copy.

    Copy i resets first with seed ``seed + i``. ``monitor`` adds SB3's ``VecMonitor``
    (episode reward/length in the logs). ``reward_scale`` multiplies every reward. ``teams``
    (one size per copy): copy i has ``teams[i]`` UAVs (the same observation space for all,
    which the ``demand`` observation has; SuperSuit's ``ConcatVecEnv`` stacks copies of
    different sizes), the vector env ``sum(teams)`` entries; None: ``n_uavs`` for every copy.
    """
    if n_envs < 1:
        raise ValueError(f"n_envs: expected a positive number, got {n_envs}")
    if teams is None:
        env = CoverageParallelEnv(scenario, n_uavs=n_uavs, **(overrides or {}))
        base = EpisodeStatsWrapper(env, reward_scale=reward_scale)
        vec = ss.pettingzoo_env_to_vec_env_v1(base)
        venv = ss.concat_vec_envs_v1(vec, n_envs, num_cpus=0, base_class="stable_baselines3")
    else:
        venv = _mixed_teams(scenario, teams, overrides or {}, reward_scale)
    seed_copies(venv, seed)
    if monitor:
        # SuperSuit's wrapper has no per-entry render_mode: harmless
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message=".*render_mode.*")
            venv = VecMonitor(venv)
    return venv
