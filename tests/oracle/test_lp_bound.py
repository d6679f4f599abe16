"""The arrival LP bound: never below the best of every joint action sequence (brute force), equal
to it where the relaxation is exact, its dual function never below the LP, and the solver's
bound never below its plan."""

from __future__ import annotations

import math
from types import SimpleNamespace

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from test_radio_oracle import brute_force as radio_brute_force
from test_radio_oracle import radio
from test_solve import brute_force, replay, tiny

from uavmulti.envs.coverage import CoverageParallelEnv
from uavmulti.oracle import build_instance, plan_value, solve_episode, trivial_bound
from uavmulti.oracle.colgen import colgen_bound
from uavmulti.oracle.lp_bound import lagrangian_bound, lp_relaxation
from uavmulti.scenario import Scenario


def _bounds(env: CoverageParallelEnv) -> tuple[int, float, int]:
    """(LP bound, LP value, dual-function bound), checking weak duality on the way."""
    inst = build_instance(env)
    lp = lp_relaxation(inst)
    lag = lagrangian_bound(inst)
    assert lp.bound is not None and lag.bound is not None, (lp.reason, lag.reason)
    assert lag.value >= lp.value - 1e-6  # every value of the dual function is ≥ the LP optimum
    assert lp.bound <= trivial_bound(inst)
    return lp.bound, lp.value, lag.bound


@pytest.mark.parametrize(
    ("n_uavs", "mobile", "slots"),
    [(1, False, 3), (2, False, 2), (1, True, 4), pytest.param(3, False, 2, marks=pytest.mark.slow)],
)
def test_never_below_the_brute_force_optimum(n_uavs: int, mobile: bool, slots: int) -> None:
    env = CoverageParallelEnv(
        tiny(n_users=10, slots=slots, n_uavs=n_uavs, mobile=mobile, start="random")
    )
    for seed in range(4):
        env.reset(seed=seed)
        best = brute_force(env)[0]
        env.reset(seed=seed)
        lp, _, lag = _bounds(env)
        assert lp >= best and lag >= best, seed


def _two_corners(n_users: int, slots: int, n_uavs: int = 1) -> Scenario:
    """Users at two opposite corners of the 3×3 world, 3 moves from the centre each."""
    return Scenario.model_validate(
        {
            "name": "corners",
            "area": {"side": 300, "cells_per_side": 3},
            "uavs": {"count": n_uavs, "slots": slots, "start": "center"},
            "users": {
                "count": n_users,
                "clusters": [
                    {"weight": 0.6, "mean": [8, 8], "std": 2},
                    {"weight": 0.4, "mean": [292, 292], "std": 2},
                ],
            },
        }
    )


def test_travel_is_charged_where_reachability_is_not() -> None:
    """One UAV, 3 slots, two groups each 3 moves away in opposite directions: it reaches one of
    them. Reachability counts both; the LP (and its dual) the larger one, the true optimum."""
    env = CoverageParallelEnv(_two_corners(10, 3))
    env.reset(seed=0)
    best = brute_force(env)[0]
    inst = build_instance(env)
    a = inst.cov_int[0][0].bit_count()  # the corner (0, 0)
    assert trivial_bound(inst) == 10 and 0 < a < 10 and best == max(a, 10 - a)
    lp, value, lag = _bounds(env)
    assert lp == lag == best
    assert value == pytest.approx(best)
    # two UAVs from the centre: one per corner, both groups
    env2 = CoverageParallelEnv(_two_corners(10, 3, n_uavs=2))
    env2.reset(seed=0)
    assert _bounds(env2)[0] == _bounds(env2)[2] == 10


def test_an_lp_over_the_arc_limit_is_not_built() -> None:
    """``max_arcs``: an LP with exactly that many arcs is solved; one arc fewer allowed and there
    is no bound (None, NaN), with the reason, instead of a solve."""
    env = CoverageParallelEnv(_two_corners(10, 3))
    env.reset(seed=0)
    inst = build_instance(env)
    full = lp_relaxation(inst)
    assert full.bound is not None and full.reason == "" and full.arcs > 1
    at = lp_relaxation(inst, max_arcs=full.arcs)
    assert (at.bound, at.value, at.arcs, at.reason) == (full.bound, full.value, full.arcs, "")
    over = lp_relaxation(inst, max_arcs=full.arcs - 1)
    assert over.bound is None and math.isnan(over.value) and over.groups == 0
    assert full.arcs - 1 < over.arcs <= full.arcs
    assert over.reason == f"the LP has over {full.arcs - 1} arcs"


def test_a_failed_solve_gives_no_bound(monkeypatch: pytest.MonkeyPatch) -> None:
    """HiGHS not solving the LP (its status not 0): no bound (None, NaN), HiGHS's message as the
    reason, the LP's size kept."""
    import scipy.optimize

    env = CoverageParallelEnv(_two_corners(10, 3))
    env.reset(seed=0)
    inst = build_instance(env)
    full = lp_relaxation(inst)
    failed = SimpleNamespace(status=4, fun=None, message="numerical difficulties")
    monkeypatch.setattr(scipy.optimize, "linprog", lambda *a, **k: failed)
    lp = lp_relaxation(inst)
    assert lp.bound is None and math.isnan(lp.value)
    assert (lp.arcs, lp.groups) == (full.arcs, full.groups)
    assert lp.reason == "HiGHS: numerical difficulties"


def test_nobody_reachable_gives_zero() -> None:
    env = CoverageParallelEnv(_two_corners(6, 2))  # 3 moves needed, 2 slots
    env.reset(seed=0)
    assert brute_force(env)[0] == 0
    assert _bounds(env) == (0, 0.0, 0)


@pytest.mark.parametrize("capacity", [None, 2])
@pytest.mark.parametrize("los", ["mean", "random"])
def test_levels_capacity_and_random_line_of_sight(capacity: int | None, los: str) -> None:
    """With altitude levels (climb and descend), a capacity (the bound of what is covered bounds
    what is served) and per-slot coverage: still never below the best of every sequence."""
    env = CoverageParallelEnv(radio(k=1, slots=3, capacity=capacity, los=los, users=7))
    for seed in range(3):
        env.reset(seed=seed)
        _, users, _ = radio_brute_force(env)
        lp, _, lag = _bounds(env)
        assert min(lp, lag) >= int(users.max()), seed


@pytest.mark.slow
@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    n_uavs=st.integers(1, 2),
    slots=st.integers(1, 3),
    n_users=st.integers(1, 9),
    mobile=st.booleans(),
    seed=st.integers(0, 10_000),
)
def test_random_tiny_worlds(n_uavs: int, slots: int, n_users: int, mobile: bool, seed: int) -> None:
    env = CoverageParallelEnv(
        tiny(n_users=n_users, slots=slots, n_uavs=n_uavs, mobile=mobile, start="random")
    )
    env.reset(seed=seed)
    best = brute_force(env)[0]
    env.reset(seed=seed)
    lp, _, lag = _bounds(env)
    assert lp >= best and lag >= best
    if not mobile:  # column generation: the LP's own bound (static coverage)
        assert colgen_bound(build_instance(env), iters=10_000).bound == lp
    env.reset(seed=seed)
    sol = solve_episode(env, delay_time_limit=0)
    assert sol.distinct_users <= best <= sol.upper_bound <= trivial_bound(build_instance(env))


def test_solver_reports_the_lp_bound_where_it_is_the_tighter() -> None:
    """With the searches' bounds loose (reachability counts both corners), the solver's bound is
    the LP's, and its plan reaches it: optimal, proved by the LP."""
    env = CoverageParallelEnv(_two_corners(10, 3))
    env.reset(seed=0)
    best = brute_force(env)[0]
    env.reset(seed=0)
    sol = solve_episode(env)
    assert sol.distinct_users == sol.upper_bound == best and sol.optimal


def test_the_dual_function_stops_at_a_plan_it_proves_optimal() -> None:
    """Given the optimum as ``lower``, the subgradient steps stop once the bound reaches it."""
    env = CoverageParallelEnv(_two_corners(10, 3))
    env.reset(seed=0)
    best = brute_force(env)[0]
    inst = build_instance(env)
    got = lagrangian_bound(inst, iters=10_000, lower=best)
    assert got.bound == best


def test_plan_value_of_the_seed_is_kept_at_scale(monkeypatch: pytest.MonkeyPatch) -> None:
    """At scale the solver starts from the seed plans: its plan is never worse than the best
    seed, replayed through the env it covers what it claims, and its bound is never below the
    plan nor the brute-force optimum."""
    import uavmulti.oracle.solve as solve_mod

    monkeypatch.setattr(solve_mod, "AT_SCALE", 1)
    env = CoverageParallelEnv(tiny(n_users=10, slots=3, n_uavs=2, start="random"))
    for seed in range(3):
        env.reset(seed=seed)
        best = brute_force(env)[0]
        env.reset(seed=seed)
        inst = build_instance(env)
        stay = [[0, 0]] * 3
        sol = solve_episode(env, seeds=[stay])
        assert sol.method.startswith("seed")
        assert plan_value(inst, sol.actions)[0] == sol.distinct_users
        assert replay(env, seed, sol.actions)[0] == sol.distinct_users
        assert plan_value(inst, stay)[0] <= sol.distinct_users <= best <= sol.upper_bound


@pytest.mark.parametrize("bad", [[[0, 0]] * 2, [[0]] * 3, [[0, 9]] * 3, [[0, -1]] * 3])
def test_a_malformed_seed_is_refused(bad: list[list[int]]) -> None:
    env = CoverageParallelEnv(tiny(n_users=5, slots=3, n_uavs=2, start="random"))
    env.reset(seed=0)
    with pytest.raises(ValueError, match="oracle seeds: expected 3 lists of 2 actions in 0..8"):
        solve_episode(env, seeds=[bad])


def test_wider_neighbourhood_rows_stay_sound(monkeypatch: pytest.MonkeyPatch) -> None:
    """Entries into wider neighbourhoods of a group's covering states are valid rows too: with
    radii 0, 1 and 2 the LP and its dual still bound the optimum, and the dual the LP."""
    import uavmulti.oracle.lp_bound as lp_mod

    monkeypatch.setattr(lp_mod, "RADII", (0, 1, 2))
    env = CoverageParallelEnv(tiny(n_users=10, slots=3, n_uavs=2, start="random"))
    for seed in range(3):
        env.reset(seed=seed)
        best = brute_force(env)[0]
        env.reset(seed=seed)
        lp, _, lag = _bounds(env)
        assert lp >= best and lag >= best


def test_gap_fields_and_the_oracle_policy_at_scale(monkeypatch: pytest.MonkeyPatch) -> None:
    """At scale the oracle policy starts from the coordinated rollout (never below it); --gap
    writes the proven bound's gap and which bound proved it, and nothing of it without --gap."""
    import uavmulti.oracle.solve as solve_mod
    from uavmulti.analysis.evaluation import evaluate

    monkeypatch.setattr(solve_mod, "AT_SCALE", 1)
    scn = tiny(n_users=10, slots=3, n_uavs=2)
    coord = evaluate(scn, "coordinated", episodes=2, seed=0)
    per = evaluate(scn, "coordinated", episodes=2, seed=0, gap=True)["per_episode"]
    for k, v in coord["per_episode"].items():
        assert per[k] == v
    assert "bound_gap" not in coord["per_episode"]
    ub, users = per["oracle_upper_bound"], per["distinct_users"]
    assert per["bound_gap"] == [b - u for b, u in zip(ub, users, strict=True)]
    assert all(m in ("trivial", "lp") for m in per["bound_method"])
    assert all(o >= u for o, u in zip(per["oracle_distinct_users"], users, strict=True))
    orc = evaluate(scn, "oracle", episodes=2, seed=0)["per_episode"]
    assert orc["distinct_users"] == per["oracle_distinct_users"]
    assert all(m.startswith("seed") for m in orc["method"])
