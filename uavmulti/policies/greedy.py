"""The reward-based greedy baselines (the paper's Section III.B; ``docs/model.md``).

``greedy``: each UAV takes the action with the largest immediate reward of Eq. 1, ties broken
uniformly at random; with several UAVs each decides alone on the state at the start of the slot.
``greedy-seq``: UAVs decide one after another (``uav_0`` first), each counting the coverage,
hover points and credit split of the UAVs that decided before it.

Both score actions with the world's own look-ahead,
:meth:`uavmulti.sim.step.WorldRules.action_rewards` on ``env.world`` (the env's reward code term by
term; :meth:`CoverageParallelEnv.action_rewards` is the same call): one value per action of the
env, 9 moves or, with altitude levels, 11 (climb and descend too), with the channel's coverage and
the capacity rule applied as the env's step applies them. They are privileged: the look-ahead uses
where the users are, as the paper's greedy does.

With batteries (``uavs.energy``) neither takes an action that would land the UAV (empty its
battery) while a stay would keep it flying, except in the episode's last slot
(:meth:`uavmulti.sim.step.WorldRules.emptying`).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from .base import Policy, register_policy

if TYPE_CHECKING:
    from ..envs.coverage import CoverageParallelEnv

__all__ = ["GreedyPolicy", "GreedySeqPolicy", "argmax_random_tie"]


def argmax_random_tie(values: list[float], rng: np.random.Generator) -> int:
    """Index of the largest value; among exact ties, one chosen uniformly at random.

    A unique maximum (the common case) is found with C-level ``max``/``index``/``count`` and draws
    nothing from ``rng``; a tie draws one ``rng.integers(len(ties))``.
    """
    if not isinstance(values, list):
        values = list(values)
    best = max(values)
    if values.count(best) == 1:
        return values.index(best)
    ties = [i for i, v in enumerate(values) if v == best]
    return ties[int(rng.integers(len(ties)))]


def _scores(
    env: CoverageParallelEnv, i: int, committed: dict[int, int] | None = None
) -> list[float]:
    """UAV ``i``'s action rewards; with ``uavs.energy`` an action that would land it while a stay
    would not scores −∞ (:meth:`uavmulti.sim.step.WorldRules.emptying`)."""
    rules, world = env.rules, env.world
    assert world is not None
    values = rules.action_rewards(world, i, committed)
    bad = rules.emptying(world, i)
    if bad is None or not any(bad):
        return values
    return [-math.inf if b else v for v, b in zip(values, bad, strict=True)]


@register_policy("greedy")
class GreedyPolicy(Policy):
    name = "greedy"
    privileged = True

    def act(self, env: CoverageParallelEnv, observations: dict[str, np.ndarray]) -> dict[str, int]:
        agents, world, score = env.agents, env.world, env.rules.action_rewards
        if world is None:
            raise RuntimeError("reset() first")
        if world.energy is not None:
            return {a: argmax_random_tie(_scores(env, i), self.rng) for i, a in enumerate(agents)}
        if len(agents) == 1:
            return {agents[0]: argmax_random_tie(score(world, 0), self.rng)}
        return {a: argmax_random_tie(score(world, i), self.rng) for i, a in enumerate(agents)}


@register_policy("greedy-seq")
class GreedySeqPolicy(Policy):
    name = "greedy-seq"
    privileged = True

    def act(self, env: CoverageParallelEnv, observations: dict[str, np.ndarray]) -> dict[str, int]:
        world = env.world
        if world is None:
            raise RuntimeError("reset() first")
        chosen: dict[int, int] = {}
        for i in range(len(env.agents)):
            chosen[i] = argmax_random_tie(_scores(env, i, chosen), self.rng)
        return {a: chosen[i] for i, a in enumerate(env.agents)}
