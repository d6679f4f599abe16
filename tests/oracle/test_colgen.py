"""The arrival LP by column generation: never below the best of every joint action sequence
(brute force), the LP's own optimum to the integer (HiGHS on the whole LP), and the bound the
oracle reports at scale. (Random tiny worlds: ``test_lp_bound.test_random_tiny_worlds``.)"""

from __future__ import annotations

import pytest
from test_lp_bound import _two_corners
from test_solve import brute_force, tiny

from uavmulti.envs.coverage import CoverageParallelEnv
from uavmulti.oracle import build_instance, solve_episode, trivial_bound
from uavmulti.oracle.colgen import colgen_bound
from uavmulti.oracle.lp_bound import lp_relaxation


def _check(env: CoverageParallelEnv, seed: int) -> tuple[int, int]:
    """(column-generation bound, brute-force optimum), checked against the whole LP."""
    env.reset(seed=seed)
    best = brute_force(env)[0]
    env.reset(seed=seed)
    inst = build_instance(env)
    cg = colgen_bound(inst, iters=10_000)
    lp = lp_relaxation(inst)
    assert cg.bound is not None and lp.bound is not None, (cg.reason, lp.reason)
    assert cg.value >= lp.value - 1e-6  # every Lagrangian value is at least the LP optimum
    assert cg.bound == lp.bound  # stopped where the master and the bound share their floor
    assert best <= cg.bound <= trivial_bound(inst)
    return cg.bound, best


@pytest.mark.parametrize(("n_uavs", "slots"), [(1, 3), (2, 2), (1, 5)])
def test_never_below_the_brute_force_optimum(n_uavs: int, slots: int) -> None:
    env = CoverageParallelEnv(tiny(n_users=10, slots=slots, n_uavs=n_uavs, start="random"))
    for seed in range(3):
        _check(env, seed)


def test_travel_is_charged_as_the_lp_charges_it() -> None:
    """One UAV, 3 slots, two groups 3 moves away in opposite directions: the bound is the larger
    group (the optimum); with two UAVs, both groups."""
    env = CoverageParallelEnv(_two_corners(10, 3))
    bound, best = _check(env, 0)
    assert bound == best < 10
    assert _check(CoverageParallelEnv(_two_corners(10, 3, n_uavs=2)), 0) == (10, 10)


def test_nobody_reachable_and_moving_users() -> None:
    env = CoverageParallelEnv(_two_corners(6, 2))  # 3 moves needed, 2 slots
    env.reset(seed=0)
    got = colgen_bound(build_instance(env))
    assert (got.bound, got.value) == (0, 0.0)
    env = CoverageParallelEnv(tiny(n_users=5, slots=3, mobile=True))
    env.reset(seed=0)
    got = colgen_bound(build_instance(env))
    assert got.bound is None and got.reason == "coverage changes per slot"


def test_stops_at_a_plan_it_proves_optimal() -> None:
    """Given the optimum as ``lower``, the steps stop once the bound reaches it."""
    env = CoverageParallelEnv(_two_corners(10, 3))
    env.reset(seed=0)
    best = brute_force(env)[0]
    env.reset(seed=0)
    assert colgen_bound(build_instance(env), lower=best).bound == best


def test_the_oracle_at_scale_reports_it(monkeypatch: pytest.MonkeyPatch) -> None:
    """At scale (static coverage) the oracle's bound is the column generation's wherever the
    plan is below reachability, and never below the brute-force optimum."""
    import uavmulti.oracle.solve as solve_mod

    monkeypatch.setattr(solve_mod, "AT_SCALE", 1)
    calls: list[int] = []

    def spy(inst, iters, lower, upper):  # type: ignore[no-untyped-def]
        got = colgen_bound(inst, iters, lower, upper)
        calls.append(got.bound)
        return got

    monkeypatch.setattr(solve_mod, "colgen_bound", spy)
    env = CoverageParallelEnv(_two_corners(10, 3, n_uavs=1))
    env.reset(seed=0)
    best = brute_force(env)[0]
    env.reset(seed=0)
    sol = solve_episode(env, delay_time_limit=0)
    assert calls and sol.upper_bound == min(calls[0], 10) == best
    assert sol.method.endswith("/lp") and sol.optimal
