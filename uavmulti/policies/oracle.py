"""The ``oracle`` policy: plans the whole episode with :func:`uavmulti.oracle.solve_episode` at
reset, then replays the planned actions. Privileged: it knows every user's path in advance.

Its plan is proved best only where ``episode_info()["optimal"]`` is True; elsewhere it is the best
plan found, and another policy may cover more users in that episode. With altitude levels the plan
uses climb and descend (actions 9 and 10); with a capacity its numbers are the env's own replay of
the plan and the bound is that of the uncapacitated episode (see :mod:`uavmulti.oracle.solve`).
Under ``coverage.model: sinr``, batteries (``uavs.energy``) and no-fly zones (``area.no_fly``)
the bound is that of a relaxed episode (no interference, no landing after the last slot a
battery allows, the zones open) and the plan is the relaxed plan replayed by the env's rules
(:mod:`uavmulti.oracle.relaxed`); ``method`` names the relaxation.

On city-size episodes (:func:`uavmulti.oracle.at_scale`) the oracle's full search takes minutes;
there the policy first plays the ``coordinated`` policy on a copy of the episode and hands its
actions to the solver as the seed plan (the solver then improves it by local search and
coordinate descent and proves the LP bound). Elsewhere the solver runs unseeded, as before.

With the default ``time_limit=None`` the plan is deterministic (the searches are bounded by counted
work), so results files are reproducible bit for bit; a ``time_limit`` makes them depend on the
machine and its load.
"""

from __future__ import annotations

import copy
import math
from typing import TYPE_CHECKING, Any

import numpy as np

from ..oracle import OracleSolution, at_scale, solve_episode
from .base import Policy, register_policy
from .coordinated import CoordinatedPolicy

if TYPE_CHECKING:
    from ..envs.coverage import CoverageParallelEnv

__all__ = ["OraclePolicy", "coordinated_rollout"]


def coordinated_rollout(env: CoverageParallelEnv, seed: int | None) -> list[list[int]]:
    """The ``coordinated`` policy's actions (T lists of K) on a copy of the episode ``env`` was
    just reset to (the env itself is not stepped)."""
    sim = copy.deepcopy(env)
    pol = CoordinatedPolicy()
    pol.reset(sim, seed)
    plan = []
    while sim.agents:
        acts = pol.act(sim, {})  # the planner reads the world, not the observations
        plan.append([int(acts[a]) for a in sim.possible_agents])
        sim.step(acts)
    return plan


@register_policy("oracle")
class OraclePolicy(Policy):
    """Replays the oracle's plan.

    ``episode_info`` carries ``optimal`` (the plan is proved best), ``upper_bound`` (proven, for
    every policy), ``delay_optimal``, ``method`` and ``nodes`` (all deterministic without a time
    limit; the solve time is left out on purpose).
    ``effort`` scales the oracle's work budgets; ``time_limit`` / ``delay_time_limit`` are
    optional wall-clock caps in seconds (not reproducible; ``delay_time_limit=0`` skips the delay
    search).
    """

    name = "oracle"
    privileged = True

    def __init__(
        self,
        time_limit: float | None = None,
        delay_time_limit: float | None = None,
        effort: float = 1.0,
    ) -> None:
        if time_limit is not None and not time_limit > 0:
            raise ValueError(
                f"oracle time_limit: expected a positive number of seconds, got {time_limit!r}"
            )
        if delay_time_limit is not None and not delay_time_limit >= 0:
            raise ValueError(
                f"oracle delay_time_limit: expected a number of seconds ≥ 0, got {delay_time_limit!r}"
            )
        if not effort > 0 or math.isinf(effort):
            raise ValueError(f"oracle effort: expected a positive finite number, got {effort!r}")
        self.time_limit = time_limit
        self.delay_time_limit = delay_time_limit
        self.effort = float(effort)
        self.solution: OracleSolution | None = None
        self._slot = 0

    def reset(self, env: CoverageParallelEnv, seed: int | None) -> None:
        super().reset(env, seed)
        self.solution = solve_episode(
            env,
            time_limit=self.time_limit,
            delay_time_limit=self.delay_time_limit,
            effort=self.effort,
            seeds=[coordinated_rollout(env, seed)] if at_scale(env) else [],
        )
        self._slot = 0

    def act(self, env: CoverageParallelEnv, observations: dict[str, np.ndarray]) -> dict[str, int]:
        if self.solution is None:
            raise RuntimeError("oracle policy: reset(env, seed) first")
        acts = self.solution.actions[self._slot]
        self._slot += 1
        return {a: int(acts[i]) for i, a in enumerate(env.agents)}

    def episode_info(self) -> dict[str, Any]:
        if self.solution is None:
            return {}
        s = self.solution
        return {
            "optimal": bool(s.optimal),
            "upper_bound": int(s.upper_bound),
            "delay_optimal": bool(s.delay_optimal),
            "method": str(s.method),
            "nodes": int(s.nodes),
        }

    def describe(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "time_limit": self.time_limit,
            "delay_time_limit": self.delay_time_limit,
            "effort": self.effort,
        }
