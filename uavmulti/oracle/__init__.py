"""The offline oracle: the best plan of K UAVs for one episode and a proven upper bound.

Modules, one search each: :mod:`.instance` (the episode as arrays of UAV states — hover point and
altitude level —, plan values with the capacity rule, the reachability bound), :mod:`.beam` (and
its exhaustive form), :mod:`.sequences` (visit-sequence evaluation and local search),
:mod:`.branch_and_bound`, :mod:`.milp`, :mod:`.rollout` (receding horizon, for capacitated
episodes), :mod:`.lp_bound` (the arrival LP bound), :mod:`.colgen` (that LP by column generation, at
scale), :mod:`.relaxed` (relaxations for SINR coverage, batteries and no-fly zones), and
:mod:`.solve` (the driver :func:`solve_episode`).
"""

from __future__ import annotations

from .instance import Instance, build_instance, plan_value, trivial_bound
from .solve import OracleSolution, at_scale, solve_episode

__all__ = [
    "Instance",
    "OracleSolution",
    "at_scale",
    "build_instance",
    "plan_value",
    "solve_episode",
    "trivial_bound",
]
