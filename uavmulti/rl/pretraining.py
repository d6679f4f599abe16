"""Learning from a planner before the DQN's own training: demonstrations, pre-training and
DAgger rounds (:mod:`uavmulti.rl.demonstrations` collects, this module runs the steps in order
and reports them).

1. Collect ``demo_episodes`` planner episodes per team size (``demo_expert``'s labels); the
   model keeps them (:meth:`~uavmulti.rl.dqn.UavDQN.use_demonstrations`) for every later
   gradient step.
2. Pre-train ``pretrain_steps`` gradient steps on them alone.
3. ``dagger_rounds`` times: the pre-trained network flies ``demo_episodes`` more episodes per team
   size (every other one with the ε noise on its own actions; its team decoded as the run's
   ``team_decode`` says), the planner labels every state it
   visits (Ross et al.'s DAgger, AISTATS 2011: the learner's own mistakes become training
   states), the rows join the demonstrations, and ``pretrain_steps`` more steps run on all of
   them.

Everything is deterministic for a given configuration and seed. A resumed run needs the same
demonstrations but not the weights (its checkpoint has them): it reads them from its folder
(:mod:`uavmulti.rl.demo_store`); where it cannot, without DAgger it collects them again; with
DAgger the rounds depend on the pre-trained weights, so it replays steps 1–3 on a scratch model
built from the same seed (:func:`demonstrations_of_a_resumed_run`).
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from ..envs.coverage import CoverageParallelEnv
from .config import TrainConfig
from .demonstrations import Actor, Demonstrations, demonstrations_for, joined
from .dqn import UavDQN
from .greedy import TeamDecoding, q_values

__all__ = ["demonstrations_of_a_resumed_run", "learn_from_demonstrations"]


def _say(text: str) -> None:
    print(text, file=sys.stderr)


def _actor(model: UavDQN, team_decode: str) -> Actor:
    """The learner's actions in a DAgger round, decoded as the run says (``team_decode``)."""
    decoding = TeamDecoding(team_decode)

    def act(obs: np.ndarray, env: CoverageParallelEnv) -> np.ndarray:
        return decoding.actions(q_values(model.q_net, obs, model.device), env, list(env.agents))

    return act


def _pretrain(cfg: TrainConfig, model: UavDQN, info: dict[str, Any], tag: str) -> None:
    t1 = time.perf_counter()
    losses = model.pretrain(cfg.pretrain_steps, cfg.batch_size)
    secs = time.perf_counter() - t1
    info["pretrain_steps"] = info.get("pretrain_steps", 0) + cfg.pretrain_steps
    info.setdefault("pretrain_loss", []).append([round(x, 5) for x in losses])
    info["pretrain_s"] = round(info.get("pretrain_s", 0.0) + secs, 2)
    _say(
        f"pre-training{tag}: {cfg.pretrain_steps} steps, loss {losses[0]:.3f} -> "
        f"{losses[-1]:.3f} ({secs:.0f} s)"
    )


def _collected(cfg: TrainConfig, teams: list[int]) -> tuple[Demonstrations, dict[str, Any]] | None:
    """Step 1: the planner's demonstrations and what was collected (None without
    ``demo_episodes``)."""
    t0 = time.perf_counter()
    demos = demonstrations_for(cfg, teams)
    if demos is None:
        return None
    planner = (
        f"lookahead h={cfg.demo_horizon}" if cfg.demo_expert == "lookahead" else cfg.demo_expert
    )
    info: dict[str, Any] = {"planner": planner, "planner_users": round(demos.users, 3)}
    _say(
        f"demonstrations: {demos.episodes} episodes of {planner}, "
        f"{len(demos)} transitions, {demos.users:.1f} users per clean episode "
        f"({time.perf_counter() - t0:.0f} s)"
    )
    return demos, info


def _summed_up(info: dict[str, Any], demos: Demonstrations, t0: float) -> dict[str, Any]:
    info["episodes"] = demos.episodes
    info["transitions"] = len(demos)
    info["collect_s"] = round(time.perf_counter() - t0 - info.get("pretrain_s", 0.0), 2)
    return info


def learn_from_demonstrations(
    cfg: TrainConfig, model: UavDQN, teams: list[int]
) -> dict[str, Any] | None:
    """Steps 1–3 of the module docstring on ``model`` for the team sizes ``teams``; what was
    done, for ``train_info.json``, or None without ``demo_episodes``."""
    t0 = time.perf_counter()
    collected = _collected(cfg, teams)
    if collected is None:
        return None
    demos, info = collected
    model.use_demonstrations(demos, cfg.demo_batch, cfg.demo_margin, cfg.demo_weight)
    if cfg.pretrain_steps:
        _pretrain(cfg, model, info, "")
        for r in range(1, cfg.dagger_rounds + 1):
            t1 = time.perf_counter()
            more = demonstrations_for(cfg, teams, actor=_actor(model, cfg.team_decode), round_=r)
            assert more is not None
            demos = joined(demos, more)
            model.use_demonstrations(demos, cfg.demo_batch, cfg.demo_margin, cfg.demo_weight)
            _say(
                f"DAgger round {r}: the network flew {more.episodes} episodes, "
                f"{len(more)} states labelled ({time.perf_counter() - t1:.0f} s)"
            )
            _pretrain(cfg, model, info, f" {r}")
        info["dagger_rounds"] = cfg.dagger_rounds
    return _summed_up(info, demos, t0)


def demonstrations_of_a_resumed_run(
    cfg: TrainConfig, teams: list[int], scratch: Callable[[], UavDQN]
) -> tuple[Demonstrations | None, dict[str, Any] | None]:
    """The demonstrations a fresh run of ``cfg`` ended its steps 1–3 with, rebuilt for a resume
    (its checkpoint holds the weights): without DAgger step 1 again; with DAgger steps 1–3
    replayed on ``scratch()``, a model built afresh from the run's seed (the rounds depend on
    its pre-trained weights)."""
    if cfg.dagger_rounds:
        model = scratch()
        info = learn_from_demonstrations(cfg, model, teams)  # first: it sets model.demos
        return model.demos, info
    t0 = time.perf_counter()
    collected = _collected(cfg, teams)
    if collected is None:
        return None, None
    demos, info = collected
    return demos, _summed_up(info, demos, t0)
