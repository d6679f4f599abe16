"""Demonstrations from a planner, for a DQN that learns from them first (DQfD).

The ``generalist`` preset does not start from random weights: it first collects episodes of a
planner — ``demo_expert``: the ``lookahead`` planner (h = ``demo_horizon``,
:mod:`uavmulti.planners.lookahead`) or the ``coordinated`` team planner
(:mod:`uavmulti.planners.coordinated`) — on the training scenario or family, for every team size
the run's env copies have, and pre-trains the Q-network on them
(:meth:`uavmulti.rl.dqn.UavDQN.pretrain`); during the DQN's own training a minibatch of
demonstrations joins every gradient step. This is Hester et al.'s *Deep Q-learning from
Demonstrations* (AAAI 2018) without its prioritised replay: the loss on a demonstration is the
n-step double-Q TD error plus a large-margin term,

    J_E = max_a [Q(s, a) + m · 1(a ≠ a_E)] − Q(s, a_E),

which pushes the planner's action a_E at least ``m`` above every other action.

**What is collected.** Team size K in ``teams``, episode e = 0 .. ``episodes`` − 1 (with a
budget of ``transitions`` rows per team size: no more episodes once it is reached): the scenario
(a family draws one) and users of seed :func:`demo_seed` (far from the training copies', the
probes' and the evaluation's seeds). Every UAV's observation, the planner's action a_E, the action
carried out and the training reward (the run's training env: its reward overrides and scale).
The actions carried out are the planner's, or in a DAgger round the learner's (``actor``); odd
episodes replace each by a uniform random action with probability ``noise`` per UAV and slot (a
generator seeded by ``(seed, K)``), so the demonstrations also show the planner's choice from
states it would not reach itself; the label stays a_E. Per UAV and slot the n-step return
``R = Σ_{i<k} γ^i r_{t+i}`` (k = min(n, slots left)), the row of the observation k slots later
and ``γ^k`` (0 where the episode ended within the n slots).

Collection is deterministic: the same arguments give the same arrays (a run keeps them in its
folder for a resume, :mod:`uavmulti.rl.demo_store`). Memory: ``M × F × 4`` bytes for M
transitions of F floats (the demand observation: 733 floats, ≈ 2.9 kB a transition;
``demand_pyramid``: 1,033 floats, ≈ 4.1 kB).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from ..envs.coverage import CoverageParallelEnv
from ..planners.coordinated import CoordinatedPlanner
from ..planners.lookahead import check_horizon, plan_team
from ..planners.planning import PlanningView
from ..scenario import load_scenario
from .config import TrainConfig, check_demo_expert, copy_teams, training_overrides
from .training_reward import training_reward

__all__ = [
    "Actor",
    "DEMO_SEED_BASE",
    "DEMO_SEED_BASE_LARGE",
    "Demonstrations",
    "collect_demonstrations",
    "demo_also_teams",
    "demo_seed",
    "demonstrations_for",
    "joined",
]

#: A DAgger round's learner: the actions of the live UAVs of ``env`` (in ``env.agents``' order)
#: from their stacked observations (K, F).
Actor = Callable[[np.ndarray, CoverageParallelEnv], np.ndarray]

#: Demonstration episode seeds start here (training copies use seed + i, probes 10,000 + i, the
#: evaluations 0 + i or 7,000,000 + i).
DEMO_SEED_BASE = 1_000_000_000


#: Demonstration episode seeds of teams of 10 or more UAVs start here.
DEMO_SEED_BASE_LARGE = 1_000_000_000_000


def demo_seed(seed: int, team: int, episode: int) -> int:
    """The episode seed of demonstration ``episode`` with ``team`` UAVs in a run of ``seed``:
    ``1e9 + 1e7 · seed + 1e6 · team + episode`` for a team of fewer than 10 UAVs, else
    ``1e12 + 1e9 · seed + 1e6 · team + episode`` (team < 1000; episode < 1e6 in both)."""
    if int(team) < 10:
        return DEMO_SEED_BASE + 10_000_000 * int(seed) + 1_000_000 * int(team) + int(episode)
    return DEMO_SEED_BASE_LARGE + 1_000_000_000 * int(seed) + 1_000_000 * int(team) + int(episode)


def _expert(env: CoverageParallelEnv, name: str, horizon: int) -> Callable[[], np.ndarray]:
    """The planner ``name`` for the episode ``env`` has just been reset to: a function giving
    every live UAV's action for the coming slot (``uav_0`` first)."""
    view = PlanningView(env)
    if name == "coordinated":
        planner = CoordinatedPlanner(view, radius=env.rules.radius)

        def coordinated() -> np.ndarray:
            assert env.world is not None
            return np.array([d.action for d in planner.decide(env.world.t)])

        return coordinated
    return lambda: np.array([p.actions[0] for p in plan_team(env, view, horizon)])


@dataclass(frozen=True)
class Demonstrations:
    """Transitions of the planner's episodes (one row per UAV and slot)."""

    obs: np.ndarray
    """(M, F) float32 observations."""
    actions: np.ndarray
    """(M,) int64 actions carried out."""
    expert: np.ndarray
    """(M,) int64 actions the planner chose."""
    returns: np.ndarray
    """(M,) float32 n-step discounted training rewards."""
    next_index: np.ndarray
    """(M,) int64 row of the observation n slots later (the row itself where none is)."""
    discounts: np.ndarray
    """(M,) float32 γ^k, or 0 where the episode ended within n slots."""
    episodes: int
    """Episodes collected (over all team sizes)."""
    users: float
    """The planner's mean distinct users over the episodes without noise (NaN if none)."""

    def __len__(self) -> int:
        return int(self.actions.shape[0])


def _episode_rows(
    obs: list[np.ndarray], rewards: list[np.ndarray], gamma: float, n_steps: int, offset: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """n-step returns, next rows and discounts of one episode: ``obs[t]`` (K, F), ``rewards[t]``
    (K,); rows are slot-major (slot t, UAV k -> offset + t·K + k)."""
    slots = len(rewards)
    k_uavs = rewards[0].shape[0]
    r = np.stack(rewards).astype(np.float64)  # (T, K)
    ret = np.zeros_like(r)
    nxt = np.zeros((slots, k_uavs), dtype=np.int64)
    disc = np.zeros((slots, k_uavs), dtype=np.float64)
    for t in range(slots):
        k = min(n_steps, slots - t)
        g = np.zeros(k_uavs)
        for i in range(k):
            g += gamma**i * r[t + i]
        ret[t] = g
        rows = offset + t * k_uavs + np.arange(k_uavs)
        if t + k < slots:
            nxt[t] = rows + k * k_uavs
            disc[t] = gamma**k
        else:
            nxt[t] = rows
    return ret.reshape(-1).astype(np.float32), nxt.reshape(-1), disc.reshape(-1).astype(np.float32)


def collect_demonstrations(
    scenario: Any,
    teams: Sequence[int],
    episodes: int,
    seed: int,
    horizon: int = 2,
    noise: float = 0.2,
    overrides: dict[str, Any] | None = None,
    gamma: float = 0.95,
    n_steps: int = 3,
    reward_scale: float = 1.0,
    progress: Callable[[int], None] | None = None,
    actor: Actor | None = None,
    first_episode: int = 0,
    expert: str = "lookahead",
    transitions: int = 0,
) -> Demonstrations:
    """Run the planner ``expert`` ``episodes`` times per team size in ``teams`` and return the
    transitions (see the module docstring). ``overrides``: the training env's scenario overrides;
    ``reward_scale`` multiplies its rewards (the vector env's scale). ``progress(k)`` is called
    after each episode with the episodes done so far.

    ``actor`` (DAgger): the actions carried out are ``actor(obs, env)`` for the (K, F) observations
    of the env's live UAVs (the learner's) instead of the planner's, which stay the labels; ``first_episode``: episode
    indices (and seeds) start there, so that rounds draw other episodes.

    ``expert``: the planner whose actions are the labels (:data:`~uavmulti.rl.config.DEMO_EXPERTS`: ``lookahead`` with
    h = ``horizon``, or ``coordinated`` with its default options). ``transitions`` > 0: per team
    size, no more episodes once that many rows are collected (at most ``episodes`` episodes;
    a budget in rows for a family whose teams and episodes are large)."""
    horizon = check_horizon(horizon)
    expert_name = check_demo_expert(expert)
    if transitions < 0:
        raise ValueError(f"demo_transitions: expected a number >= 0, got {transitions}")
    if episodes < 1:
        raise ValueError(f"demo_episodes: expected a positive number, got {episodes}")
    if not 0 <= noise <= 1:
        raise ValueError(f"demo_noise: expected a value in [0, 1], got {noise}")
    obs_rows: list[np.ndarray] = []
    act_rows: list[np.ndarray] = []
    exp_rows: list[np.ndarray] = []
    ret_rows: list[np.ndarray] = []
    nxt_rows: list[np.ndarray] = []
    disc_rows: list[np.ndarray] = []
    clean_users: list[int] = []
    offset = 0
    done = 0
    for team in teams:
        env = CoverageParallelEnv(scenario, n_uavs=int(team), **(overrides or {}))
        n_act = env.action_space(env.possible_agents[0]).n
        rng = np.random.default_rng([int(seed), int(team)])
        team_rows = 0
        for e in range(first_episode, first_episode + episodes):
            if transitions and team_rows >= transitions:
                break
            obs, _ = env.reset(seed=demo_seed(seed, int(team), e))
            label = _expert(env, expert_name, horizon)
            eps = noise if e % 2 else 0.0
            ep_obs: list[np.ndarray] = []
            ep_rew: list[np.ndarray] = []
            while env.agents:
                agents = list(env.agents)
                expert = label()
                stacked = np.stack([obs[a] for a in agents])
                acted = expert.copy() if actor is None else np.asarray(actor(stacked, env))
                if eps > 0:
                    flip = rng.random(len(agents)) < eps
                    draws = rng.integers(0, n_act, size=len(agents))
                    acted = np.where(flip, draws, acted)
                ep_obs.append(stacked)
                act_rows.append(acted.astype(np.int64))
                exp_rows.append(expert.astype(np.int64))
                obs, rew, _, _, _ = env.step(dict(zip(agents, acted.tolist(), strict=True)))
                ep_rew.append(np.array([rew[a] * reward_scale for a in agents], dtype=np.float64))
            ret, nxt, disc = _episode_rows(ep_obs, ep_rew, gamma, n_steps, offset)
            obs_rows.append(np.concatenate(ep_obs).astype(np.float32, copy=False))
            ret_rows.append(ret)
            nxt_rows.append(nxt)
            disc_rows.append(disc)
            offset += ret.shape[0]
            team_rows += ret.shape[0]
            if eps == 0 and actor is None:
                assert env.world is not None
                clean_users.append(int(env.world.distinct_users))
            done += 1
            if progress is not None:
                progress(done)
    return Demonstrations(
        obs=np.concatenate(obs_rows),
        actions=np.concatenate(act_rows),
        expert=np.concatenate(exp_rows),
        returns=np.concatenate(ret_rows),
        next_index=np.concatenate(nxt_rows),
        discounts=np.concatenate(disc_rows),
        episodes=done,
        users=float(np.mean(clean_users)) if clean_users else float("nan"),
    )


def joined(a: Demonstrations, b: Demonstrations) -> Demonstrations:
    """``a``'s rows, then ``b``'s (its next rows shifted); ``users`` is ``a``'s."""
    return Demonstrations(
        obs=np.concatenate([a.obs, b.obs]),
        actions=np.concatenate([a.actions, b.actions]),
        expert=np.concatenate([a.expert, b.expert]),
        returns=np.concatenate([a.returns, b.returns]),
        next_index=np.concatenate([a.next_index, b.next_index + len(a)]),
        discounts=np.concatenate([a.discounts, b.discounts]),
        episodes=a.episodes + b.episodes,
        users=a.users,
    )


def demonstrations_for(
    cfg: TrainConfig,
    teams: list[int],
    actor: Actor | None = None,
    round_: int = 0,
) -> Demonstrations | None:
    """The demonstrations a run of ``cfg`` learns from (None without ``demo_episodes``): the
    planner ``cfg.demo_expert`` on the training env (its reward overrides and scale, the run's γ and n) for every
    team size in ``teams`` (:attr:`uavmulti.rl.training_run.TrainingRun.demo_teams`); DAgger round ``round_`` ≥ 1 with the
    learner's ``actor`` flying (episodes ``round_ · demo_episodes`` on). Then, joined after them
    in that order, the same on each of ``cfg.demo_also`` at its own team sizes
    (:func:`demo_also_teams`); ``users`` stays the training scenario's."""
    if not cfg.demo_episodes:
        return None
    demos = _demonstrations_on(cfg, cfg.scenario, teams, actor, round_)
    for name in cfg.demo_also:
        extra = load_scenario(name)
        more = _demonstrations_on(cfg, extra, demo_also_teams(cfg, extra), actor, round_)
        demos = joined(demos, more)
    return demos


def demo_also_teams(cfg: TrainConfig, scenario: Any) -> list[int]:
    """The team sizes the planner demonstrates on ``scenario``, one of ``cfg.demo_also``: each
    size of a family whose team size varies (spread as
    :func:`~uavmulti.rl.config.copy_teams` spreads them over ``n_envs`` copies), else the
    scenario's (or family's) one team."""
    spread = copy_teams(replace(cfg, all_teams=True, n_uavs=None), scenario)
    return sorted(set(spread)) if spread else [CoverageParallelEnv(scenario).n_uavs]


def _demonstrations_on(
    cfg: TrainConfig, scenario: Any, teams: list[int], actor: Actor | None, round_: int
) -> Demonstrations:
    """:func:`collect_demonstrations` on ``scenario`` with the settings of ``cfg``."""
    return collect_demonstrations(
        scenario,
        teams,
        cfg.demo_episodes,
        cfg.seed,
        horizon=cfg.demo_horizon,
        noise=cfg.demo_noise,
        overrides=training_overrides(cfg),
        gamma=cfg.gamma,
        n_steps=cfg.n_steps,
        reward_scale=training_reward(cfg.reward).scale,
        actor=actor,
        first_episode=round_ * cfg.demo_episodes,
        expert=cfg.demo_expert,
        transitions=cfg.demo_transitions,
    )
