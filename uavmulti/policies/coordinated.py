"""``coordinated``: the team planner that gives every UAV a destination worth the most users per
slot spent, with claims over each region's users, and covers with claims passed from UAV to UAV
(:mod:`uavmulti.planners.coordinated`).

**Information.** Privileged like ``lookahead``, the greedy baselines and the oracle: it reads the
users' positions in the coming slots and the set of users covered so far from the env's state.
It draws no random numbers: an episode depends only on its seed through the env.

**Batteries** (``uavs.energy``). The slots a UAV has at a destination come from its battery
(:meth:`uavmulti.sim.energy.EnergyModel.slots_at`, :mod:`uavmulti.planners.coordinated`), and a
move that would land a UAV while a stay would keep it flying is replaced by a stay, except in
the episode's last slot (:meth:`uavmulti.sim.step.WorldRules.energy_safe`).

Options (``--set coordinated.reach=500`` on the command line): ``reach`` (metres around a
destination whose users are its region's, 0 to 5000, default 300), ``detour`` (a UAV away from
its destination covers on the way only where that pays this share of the users per slot it
expects there, 0 to 10, default 0.3; 0: whenever it can), ``power`` (the exponent of the slots
spent in a destination's value, 0 to 4, default 1), ``region`` (cells around a point whose
demand orders the destinations, and within which a UAV is near its destination, 1 to 10,
default 1) and ``keep`` (the value factor of a destination near the UAV's previous one, 1 to
10, default 1: off).
"""

from __future__ import annotations

import numbers
from typing import TYPE_CHECKING, Any

import numpy as np

from ..planners.coordinated import (
    DEFAULT_DETOUR,
    DEFAULT_KEEP,
    DEFAULT_POWER,
    DEFAULT_REACH,
    DEFAULT_REGION,
    CoordinatedPlanner,
    Decision,
)
from ..planners.planning import PlanningView
from .base import Policy, register_policy

if TYPE_CHECKING:
    from ..envs.coverage import CoverageParallelEnv

__all__ = ["CoordinatedPolicy"]


def _option(name: str, value: Any, low: float, high: float, integer: bool) -> Any:
    kind = numbers.Integral if integer else numbers.Real
    if isinstance(value, kind) and not isinstance(value, bool) and low <= value <= high:
        return int(value) if integer else float(value)
    what = "an integer" if integer else "a number"
    raise ValueError(f"coordinated.{name}: expected {what} from {low:g} to {high:g}, got {value!r}")


@register_policy("coordinated")
class CoordinatedPolicy(Policy):
    """Destinations by assignment, then claimed coverage; see the module docstring."""

    name = "coordinated"
    privileged = True

    def __init__(
        self,
        region: int = DEFAULT_REGION,
        keep: float = DEFAULT_KEEP,
        power: float = DEFAULT_POWER,
        reach: float = DEFAULT_REACH,
        detour: float = DEFAULT_DETOUR,
        **unknown: Any,
    ) -> None:
        if unknown:
            raise ValueError(
                f"coordinated: unknown option {sorted(unknown)[0]!r} (known: detour, keep, power, reach, region)"
            )
        self.region = _option("region", region, 1, 10, integer=True)
        self.keep = _option("keep", keep, 1, 10, integer=False)
        self.power = _option("power", power, 0, 4, integer=False)
        self.reach = _option("reach", reach, 0, 5000, integer=False)
        self.detour = _option("detour", detour, 0, 10, integer=False)
        self._planner: CoordinatedPlanner | None = None
        #: The decisions behind the last :meth:`act` (one per UAV), for inspection and tests.
        self.last_decisions: list[Decision] = []

    def _episode(self, env: CoverageParallelEnv) -> CoordinatedPlanner:
        p = self._planner
        if p is None or not p.view.matches(env):
            p = self._planner = CoordinatedPlanner(
                PlanningView(env),
                region=self.region,
                keep=self.keep,
                power=self.power,
                reach=self.reach,
                detour=self.detour,
                radius=env.rules.radius,
            )
        return p

    def reset(self, env: CoverageParallelEnv, seed: int | None) -> None:
        super().reset(env, seed)
        self._planner = None
        self._episode(env)

    def act(self, env: CoverageParallelEnv, observations: dict[str, np.ndarray]) -> dict[str, int]:
        world = env.world
        if world is None:
            raise RuntimeError("reset() first")
        if world.t >= env.slots:
            raise RuntimeError("the episode is over: call reset()")
        dec = self.last_decisions = self._episode(env).decide(world.t)
        acts = [0 if down else d.action for d, down in zip(dec, world.landed(), strict=True)]
        if world.energy is not None:  # a landed UAV stays; no move that lands one (docstring)
            acts = [env.rules.energy_safe(world, i, a) for i, a in enumerate(acts)]
        return dict(zip(env.agents, acts, strict=True))

    def describe(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "region": self.region,
            "keep": self.keep,
            "power": self.power,
            "reach": self.reach,
            "detour": self.detour,
            "planning": "assignment, then sequential claims",
        }
