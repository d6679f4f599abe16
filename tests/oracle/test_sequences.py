"""The local search on visit sequences (uavmulti.oracle.sequences), on hand-worked worlds."""

from __future__ import annotations

from uavmulti.envs.coverage import CoverageParallelEnv
from uavmulti.oracle import build_instance, plan_value
from uavmulti.oracle.sequences import improve_plan
from uavmulti.scenario import Scenario


def two_corners() -> Scenario:
    """3×3 cells of 100 m; UAV 0 starts at (0, 0), UAV 1 at (300, 300). Three users sit at
    (50, 50), one step from UAV 0; five at (250, 150), two steps from UAV 1 and out of UAV 0's
    reach in three slots (coverage radius 50 m, σ = 1 m)."""
    return Scenario.model_validate(
        {
            "name": "t/two-corners",
            "area": {"side": 300, "cells_per_side": 3},
            "uavs": {"count": 2, "slots": 3, "start": [[0, 0], [300, 300]]},
            "users": {
                "count": 8,
                "clusters": [
                    {"weight": 0.375, "mean": [50, 50], "std": 1},
                    {"weight": 0.625, "mean": [250, 150], "std": 1},
                ],
            },
        }
    )


def test_the_local_search_moves_each_uav_from_its_own_start() -> None:
    """From a plan where both UAVs stay, the local search improves each UAV in turn: UAV 0
    covers its 3 users in slot 1, UAV 1 its 5 users in slot 2 (every user: 8, Σ delay
    3·1 + 5·2 = 13, the best any plan can do). The second UAV's actions must start from its
    own start point: played from UAV 0's they lead elsewhere, and its users are lost."""
    env = CoverageParallelEnv(two_corners())
    env.reset(seed=0)
    inst = build_instance(env)
    assert inst.n_users == 8 and inst.start[0] != inst.start[1]
    stay = [[0, 0] for _ in range(inst.slots)]
    assert plan_value(inst, stay) == (0, 0)
    plan, evals = improve_plan(inst, stay)
    assert evals > 0
    assert plan_value(inst, plan) == (8, 13)
    # each UAV moved: UAV 1 alone covers the five users at (250, 150)
    only_uav1 = [[0, acts[1]] for acts in plan]
    assert plan_value(inst, only_uav1) == (5, 10)
