"""``lookahead``: a receding-horizon planner over h slots (a strong non-learned baseline).

In every slot each UAV enumerates all A^h action sequences of the next h slots (A = 9 moves, or 11
with altitude levels), scores each by the number of distinct not-yet-covered users it would cover
within those slots, and carries out the first action of the best one; the next slot plans again.
Several UAVs plan one after another (``uav_0`` first), each treating what the earlier UAVs' plans
cover as covered. The search, its tie-breaks (earlier coverage, then ending nearer the closest
uncovered user, then the lowest action), capacity and cost are described in
:mod:`uavmulti.planners.lookahead`.

**Information.** The planner is *privileged* like the greedy baselines and the oracle: it reads
the users' positions in the coming slots and the set of users covered so far from the env's
state. It draws no random numbers: an episode depends only on its seed through the env.

**Batteries** (``uavs.energy``). The search does not count energy; a first action that would
land the UAV (empty its battery) while a stay would keep it flying is replaced by a stay,
except in the episode's last slot (:meth:`uavmulti.sim.step.WorldRules.energy_safe`).

Options: ``horizon`` (1 to :data:`~uavmulti.planners.lookahead.MAX_HORIZON`, default 2;
``--set lookahead.horizon=3`` on the command line).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from ..planners.lookahead import DEFAULT_HORIZON, MAX_HORIZON, Plan, check_horizon, plan_team
from ..planners.planning import PlanningView
from .base import Policy, register_policy

if TYPE_CHECKING:
    from ..envs.coverage import CoverageParallelEnv

__all__ = ["DEFAULT_HORIZON", "MAX_HORIZON", "LookaheadPolicy"]


@register_policy("lookahead")
class LookaheadPolicy(Policy):
    """Receding-horizon search over ``horizon`` slots; see the module docstring."""

    name = "lookahead"
    privileged = True

    def __init__(self, horizon: int = DEFAULT_HORIZON, **unknown: Any) -> None:
        if unknown:
            raise ValueError(f"lookahead: unknown option {sorted(unknown)[0]!r} (known: horizon)")
        self.horizon = check_horizon(horizon)
        self._view: PlanningView | None = None
        #: The plans behind the last :meth:`act` (one per UAV), for inspection and tests.
        self.last_plans: list[Plan] = []

    def reset(self, env: CoverageParallelEnv, seed: int | None) -> None:
        super().reset(env, seed)
        self._view = PlanningView(env)

    def _episode(self, env: CoverageParallelEnv) -> PlanningView:
        view = self._view
        if view is None or not view.matches(env):
            view = self._view = PlanningView(env)
        return view

    def plan(self, env: CoverageParallelEnv) -> list[Plan]:
        """Every UAV's chosen sequence from the env's current state, ``uav_0`` first."""
        return plan_team(env, self._episode(env), self.horizon)

    def act(self, env: CoverageParallelEnv, observations: dict[str, np.ndarray]) -> dict[str, int]:
        plans = self.last_plans = self.plan(env)
        world = env.world
        down = world.landed() if world is not None else [False] * len(plans)
        acts = [0 if d else p.actions[0] for p, d in zip(plans, down, strict=True)]  # landed: stay
        if world is not None and world.energy is not None:  # no move that lands it (docstring)
            acts = [env.rules.energy_safe(world, i, a) for i, a in enumerate(acts)]
        return dict(zip(env.agents, acts, strict=True))

    def describe(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "horizon": self.horizon,
            "planning": "sequential",
            "tie_breaks": "earlier coverage, then nearer the closest uncovered user, then "
            "lowest action",
        }
