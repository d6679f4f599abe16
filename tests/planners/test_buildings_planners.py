"""Among buildings the look-ahead planner's distance tie-break aims only at users some hover point
can cover: an indoor user nobody reaches no longer holds the UAV beside it for the rest of the
episode (without that rule it stalls on ``radio/buildings_k4_urban``). The coordinated planner
covers every reachable user there as it is."""

from __future__ import annotations

import pytest

import uavmulti
from uavmulti.analysis.evaluation import run_episode
from uavmulti.planners.planning import PlanningView
from uavmulti.policies import make_policy


def reachable(env) -> int:  # type: ignore[no-untyped-def]
    """How many users some hover point covers (stationary users: one table)."""
    bits = 0
    for b in env.world.coverages[0].table:
        bits |= b
    return bits.bit_count()


@pytest.mark.slow
@pytest.mark.parametrize("policy", ["lookahead", "coordinated"])
def test_every_reachable_user_is_covered(policy, monkeypatch):
    env = uavmulti.parallel_env("radio/buildings_k4_urban", slots=40)
    run_episode(env, make_policy(policy), 0)
    reach = reachable(env)
    assert reach < env.n_users  # some users are indoors
    assert env.world.distinct_users == reach
    if policy == "lookahead":
        monkeypatch.setattr(PlanningView, "coverable", lambda self, t: None)  # the rule off
        run_episode(env, make_policy(policy), 0)
        assert env.world.distinct_users < reach
