"""The oracle (uavmulti.oracle) against brute force on tiny worlds, and against the baselines."""

from __future__ import annotations

import dataclasses
import json
import math

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from test_sequences import two_corners

from uavmulti.analysis.evaluation import evaluate, run_episode
from uavmulti.envs.coverage import CoverageParallelEnv
from uavmulti.lattice import N_ACTIONS
from uavmulti.oracle import (
    OracleSolution,
    build_instance,
    plan_value,
    solve_episode,
    trivial_bound,
)
from uavmulti.oracle.beam import beam_search
from uavmulti.oracle.branch_and_bound import BB_NODES, sequence_search
from uavmulti.oracle.milp import milp_solve
from uavmulti.oracle.sequences import sequence_plan
from uavmulti.policies import make_policy
from uavmulti.scenario import Scenario
from uavmulti.sim.metrics import avg_delay, first_cover_counts


def tiny(
    n_users: int = 7, slots: int = 5, n_uavs: int = 1, mobile: bool = False, start: str = "center"
) -> Scenario:
    """3×3 cells of 100 m (25 hover points), users in three loose clusters."""
    data: dict = {
        "name": "tiny",
        "area": {"side": 300, "cells_per_side": 3},
        "uavs": {"count": n_uavs, "slots": slots, "start": start},
        "users": {
            "count": n_users,
            "clusters": [
                {"weight": 0.4, "mean": [60, 250], "std": 40},
                {"weight": 0.3, "mean": [260, 60], "std": 40},
                {"weight": 0.3, "mean": [150, 150], "std": 80},
            ],
        },
    }
    if mobile:
        data["users"]["mobility"] = {"speed": 25.0, "direction": 2.0, "jitter_std": 10.0}
    return Scenario.model_validate(data)


def brute_force(env: CoverageParallelEnv) -> tuple[int, int]:
    """Best (users, −Σ delay) over all 9^(K·T) action sequences, identical states merged."""
    inst = build_instance(env)
    states = {(tuple(inst.start), 0): 0}  # (positions, covered) -> smallest Σ delay
    for t in range(1, inst.slots + 1):
        row = inst.cov_int[inst.row(t)]
        nxt: dict[tuple[tuple[int, ...], int], int] = {}
        for (pos, covered), total in states.items():
            joint = [()]
            for p in pos:
                joint = [j + (int(inst.succ[p, a]),) for j in joint for a in range(N_ACTIONS)]
            for q in set(joint):
                now = 0
                for p in q:
                    now |= row[p]
                c2 = covered | now
                s2 = total + t * (c2.bit_count() - covered.bit_count())
                key = (q, c2)
                if s2 < nxt.get(key, 1 << 60):
                    nxt[key] = s2
        states = nxt
    return max((c.bit_count(), -s) for (_, c), s in states.items())


def replay(env: CoverageParallelEnv, seed: int, actions: list[list[int]]) -> tuple[int, float]:
    env.reset(seed=seed)
    for acts in actions:
        env.step({a: acts[i] for i, a in enumerate(env.possible_agents)})
    assert not env.agents
    st = env.world
    return st.distinct_users, avg_delay(first_cover_counts(st.newly))


CASES = [(1, False, 6), (1, True, 5), (2, False, 2), (2, False, 3), (2, True, 3)]


@pytest.mark.parametrize(("n_uavs", "mobile", "slots"), CASES)
def test_equals_brute_force(n_uavs: int, mobile: bool, slots: int) -> None:
    env = CoverageParallelEnv(
        tiny(n_users=10, slots=slots, n_uavs=n_uavs, mobile=mobile, start="random")
    )
    for seed in range(4):
        env.reset(seed=seed)
        best_users, neg_total = brute_force(env)
        env.reset(seed=seed)
        sol = solve_episode(env)
        assert sol.distinct_users == best_users, (seed, sol)
        assert sol.upper_bound >= best_users
        assert sol.optimal and sol.upper_bound == best_users
        if sol.delay_optimal:
            assert sol.avg_delay == pytest.approx(-neg_total / best_users)
        else:  # best effort: never better than the true optimum
            assert sol.avg_delay >= -neg_total / best_users - 1e-9
        users, delay = replay(env, seed, sol.actions)
        assert users == sol.distinct_users
        assert delay == pytest.approx(sol.avg_delay, nan_ok=True)


def test_milp_matches_brute_force_and_bounds() -> None:
    """The MILP alone (both formulations) proves the brute-force optimum on tiny worlds."""
    for n_uavs, mobile in [(1, False), (1, True), (2, False)]:
        env = CoverageParallelEnv(tiny(slots=4, n_uavs=n_uavs, mobile=mobile, start="random"))
        env.reset(seed=11)
        best_users, _ = brute_force(env)
        env.reset(seed=11)
        inst = build_instance(env)
        ub, plan, proved, _nodes = milp_solve(inst, node_limit=100_000)
        assert proved and ub == best_users
        assert plan is not None and plan_value(inst, plan)[0] == best_users


def test_not_all_users_coverable() -> None:
    """Far users and a short battery: the optimum is below N and proved."""
    env = CoverageParallelEnv(tiny(n_users=9, slots=2))
    env.reset(seed=3)
    best_users, _ = brute_force(env)
    env.reset(seed=3)
    sol = solve_episode(env)
    assert sol.distinct_users == best_users < env.n_users
    assert sol.optimal


@pytest.mark.slow
@pytest.mark.parametrize(
    ("scenario", "n_uavs", "slots"),
    [("paper/large_var_k4", 1, 15), ("paper_wide/mobile_k4", 1, 15), ("multi/k4_two_uavs", 2, 10)],
)
def test_oracle_beats_baselines(scenario: str, n_uavs: int, slots: int) -> None:
    env = CoverageParallelEnv(scenario, n_uavs=n_uavs, slots=slots)
    policies = [make_policy(p) for p in ("random", "greedy", "greedy-seq")]
    for seed in range(3):
        env.reset(seed=seed)
        sol = solve_episode(env, effort=0.3)
        # the bound is never looser than reachability, and optimal means it is met
        assert sol.distinct_users <= sol.upper_bound <= trivial_bound(build_instance(env))
        assert sol.optimal == (sol.distinct_users == sol.upper_bound)
        assert replay(env, seed, sol.actions)[0] == sol.distinct_users
        for pol in policies:
            res = run_episode(env, pol, seed)
            assert sol.distinct_users >= res.distinct_users, (pol.name, seed)
            assert sol.upper_bound >= res.distinct_users


def test_beam_plan_is_valid_for_every_uav() -> None:
    env = CoverageParallelEnv(tiny(slots=5, n_uavs=3, start="random"))
    env.reset(seed=5)
    inst = build_instance(env)
    plan = beam_search(inst, width=50, per_pos=2)
    assert len(plan) == 5 and all(len(a) == 3 for a in plan)
    assert replay(env, 5, plan)[0] == plan_value(inst, plan)[0]


def test_evaluate_gap_and_oracle_policy() -> None:
    scn = tiny(slots=5, n_uavs=1)
    res = evaluate(scn, "greedy", episodes=3, seed=0, gap=True)
    per = res["per_episode"]
    # a gap is ≥ 0 where the oracle proved its plan optimal (all of them on this tiny world);
    # elsewhere a policy may beat the plan and the gap be negative
    assert all(per["oracle_optimal"])
    assert all(g >= 0 for g in per["gap"])
    assert all(
        b >= d for b, d in zip(per["oracle_upper_bound"], per["distinct_users"], strict=True)
    )
    assert all(r <= 1.0 for r in per["gap_ratio"])
    assert res["summary"]["gap_ratio_mean"] <= 1.0
    orc = evaluate(scn, "oracle", episodes=3, seed=0)
    op = orc["per_episode"]
    assert op["distinct_users"] == per["oracle_distinct_users"]
    assert all(op["optimal"]) and all(
        u >= d for u, d in zip(op["upper_bound"], op["distinct_users"], strict=True)
    )
    assert all(d >= g for d, g in zip(op["distinct_users"], per["distinct_users"], strict=True))
    assert "solve_seconds" not in op  # wall-clock: would break bit-for-bit results
    assert all(isinstance(n, int) for n in op["nodes"]) and all(
        isinstance(m, str) for m in op["method"]
    )


def _fields(sol: OracleSolution) -> dict:
    d = dataclasses.asdict(sol)
    d.pop("solve_seconds")
    return d


def test_solve_is_deterministic_under_exhausted_budgets() -> None:
    """A hard episode where every work budget runs out: two solves give the same solution."""
    env = CoverageParallelEnv("paper_wide/large_var_k8", slots=30)
    env.reset(seed=1)
    a = solve_episode(env, effort=0.05)
    b = solve_episode(env, effort=0.05)
    assert a.nodes == int(BB_NODES * 0.05) and a.evals > 0  # the node budget was used up
    assert not a.optimal
    assert _fields(a) == _fields(b)
    env2 = CoverageParallelEnv(tiny(n_users=12, slots=5, n_uavs=2, mobile=True, start="random"))
    env2.reset(seed=2)
    c = solve_episode(env2, effort=0.01)
    env2.reset(seed=2)
    assert _fields(c) == _fields(solve_episode(env2, effort=0.01))


def test_evaluate_oracle_is_reproducible() -> None:
    """evaluate(..., policy="oracle") and --gap give identical results dicts on repeated runs."""
    kw = {"episodes": 2, "seed": 3, "overrides": {"slots": 12}}
    r1 = evaluate("paper/large_var_k8", "oracle", **kw)
    r2 = evaluate("paper/large_var_k8", "oracle", **kw)
    assert json.dumps(r1, sort_keys=True) == json.dumps(r2, sort_keys=True)
    g1 = evaluate("paper/large_var_k8", "greedy", gap=True, **kw)
    g2 = evaluate("paper/large_var_k8", "greedy", gap=True, **kw)
    assert json.dumps(g1, sort_keys=True) == json.dumps(g2, sort_keys=True)
    per = g1["per_episode"]
    assert all(
        o >= d for o, d in zip(per["oracle_distinct_users"], per["distinct_users"], strict=True)
    )


def test_time_limit_is_an_optional_cap() -> None:
    """A tiny wall-clock cap still gives a valid plan and a valid bound."""
    env = CoverageParallelEnv("paper_wide/large_var_k8", slots=30)
    env.reset(seed=1)
    sol = solve_episode(env, time_limit=0.01, delay_time_limit=0.0)
    assert len(sol.actions) == 30 and sol.upper_bound >= sol.distinct_users > 0
    assert replay(env, 1, sol.actions)[0] == sol.distinct_users


@pytest.mark.parametrize(
    "kwargs",
    [
        {"time_limit": -1},
        {"time_limit": 0},
        {"delay_time_limit": -1.0},
        {"effort": 0},
        {"effort": math.inf},
    ],
)
def test_bad_limits(kwargs: dict) -> None:
    name = next(iter(kwargs))
    with pytest.raises(ValueError, match=name):
        make_policy("oracle", **kwargs)
    env = CoverageParallelEnv(tiny())
    env.reset(seed=0)
    with pytest.raises(ValueError, match=name):
        solve_episode(env, **kwargs)


def test_avg_delay_nan_when_nobody_coverable() -> None:
    scn = tiny(n_users=3).replace(coverage_radius=1.0)
    env = CoverageParallelEnv(scn)
    env.reset(seed=0)
    sol = solve_episode(env)
    if sol.distinct_users == 0:
        assert math.isnan(sol.avg_delay) and sol.optimal
    assert len(sol.actions) == env.slots


def test_sequence_search_alone_is_exact() -> None:
    """The visit-sequence branch and bound from an empty incumbent finds both optima."""
    env = CoverageParallelEnv(tiny(n_users=10, slots=6, start="random"))
    for seed in range(3):
        env.reset(seed=seed)
        best_users, neg_total = brute_force(env)
        inst = build_instance(env)
        (users, total), seq, finished, nodes = sequence_search(inst, (0, 0), node_limit=10**7)
        assert finished and seq is not None and 0 < nodes < 10**7
        assert (users, -total) == (best_users, neg_total)
        assert plan_value(inst, sequence_plan(inst, seq)) == (users, total)


def _two_uav_env() -> CoverageParallelEnv:
    env = CoverageParallelEnv(tiny(n_users=10, slots=3, n_uavs=2, start="random"))
    env.reset(seed=0)
    return env


@pytest.mark.parametrize("source", ["trivial", "milp"])
def test_a_bound_below_the_plan_is_an_error_not_repaired(monkeypatch, source: str) -> None:
    """A bound that falls below the plan's own value is a bug: raised, never lifted to the plan
    (lifting it would also make ``optimal`` look true)."""
    import uavmulti.oracle.solve as solve_mod

    env = _two_uav_env()
    if source == "trivial":
        monkeypatch.setattr(solve_mod, "trivial_bound", lambda inst: 0)
    else:  # a loose trivial bound so that every search, the MILP included, runs
        calls = []
        monkeypatch.setattr(solve_mod, "trivial_bound", lambda inst: inst.n_users + 5)
        monkeypatch.setattr(
            solve_mod, "milp_solve", lambda inst, *a: calls.append(1) or (0, None, True, 0)
        )
    with pytest.raises(AssertionError, match="above the .* upper bound 0"):
        solve_episode(env)
    if source == "milp":
        assert calls == [1]


def test_a_loose_bound_is_reported_not_optimal(monkeypatch) -> None:
    """With a (valid) bound the plan does not reach, the solution says so: not optimal, and the
    plan's users stay below the reported bound."""
    import uavmulti.oracle.solve as solve_mod

    env = _two_uav_env()
    monkeypatch.setattr(solve_mod, "trivial_bound", lambda inst: inst.n_users + 5)
    monkeypatch.setattr(
        solve_mod, "milp_solve", lambda inst, *a: (inst.n_users + 5, None, False, 0)
    )
    monkeypatch.setattr(solve_mod, "_tighten", lambda inst, users, ub, by: (ub, by))  # no LP
    sol = solve_episode(env)
    assert sol.upper_bound == env.n_users + 5 > sol.distinct_users
    assert not sol.optimal


def test_the_bound_check_at_its_edge() -> None:
    """users == bound is allowed (that is an optimal plan); one user above it raises."""
    from uavmulti.oracle.solve import _check_bound

    _check_bound(7, 7, "trivial")
    _check_bound(0, 0, "trivial")
    _check_bound(6, 7, "milp")
    with pytest.raises(AssertionError, match="covers 8 users, above the milp upper bound 7"):
        _check_bound(8, 7, "milp")
    with pytest.raises(AssertionError, match="covers 1 users, above the trivial upper bound 0"):
        _check_bound(1, 0, "trivial")


def test_a_bound_one_below_the_plan_raises(monkeypatch) -> None:
    """A MILP bound exactly one below the plan the searches find: raised, naming both."""
    import uavmulti.oracle.solve as solve_mod

    env = _two_uav_env()
    monkeypatch.setattr(solve_mod, "trivial_bound", lambda inst: inst.n_users + 5)
    monkeypatch.setattr(
        solve_mod, "milp_solve", lambda inst, *a: (inst.n_users + 5, None, False, 0)
    )
    found = solve_episode(env).distinct_users
    assert found >= 1
    monkeypatch.setattr(solve_mod, "milp_solve", lambda inst, *a: (found - 1, None, True, 0))
    msg = f"covers {found} users, above the milp upper bound {found - 1}"
    with pytest.raises(AssertionError, match=msg):
        solve_episode(env)
    # and a bound equal to the plan is an optimal plan, no error
    monkeypatch.setattr(solve_mod, "milp_solve", lambda inst, *a: (found, None, True, 0))
    sol = solve_episode(env)
    assert sol.upper_bound == sol.distinct_users == found and sol.optimal


def test_coordinate_descent_makes_another_pass_after_an_improvement(monkeypatch) -> None:
    """ "While that improves the plan": a pass that improved is followed by another (K beams
    each), up to ``rounds``; a pass that did not ends the descent."""
    import uavmulti.oracle.beam as beam_mod

    env = _two_uav_env()
    inst = build_instance(env)
    calls: list[int] = []

    def counting(*a, **kw):
        calls.append(1)
        return beam_search(*a, **kw)

    monkeypatch.setattr(beam_mod, "beam_search", counting)
    still = [[0] * inst.n_uavs for _ in range(inst.slots)]  # every UAV stays where it starts
    plan = beam_mod.coordinate_descent(inst, still, rounds=2)
    assert plan_value(inst, plan)[0] > plan_value(inst, still)[0]
    assert len(calls) == 2 * inst.n_uavs  # improved in the first pass, so a second one
    calls.clear()
    again = beam_mod.coordinate_descent(inst, plan, rounds=1)
    assert len(calls) == inst.n_uavs and plan_value(inst, again) >= plan_value(inst, plan)


def test_sequence_evaluation_with_moving_users_is_the_plan_the_env_plays() -> None:
    """The slot-by-slot evaluation of a visit sequence (moving users) keeps every point it
    reaches in time, skips repeats, and scores what the sequence's plan scores."""
    from uavmulti.oracle.sequences import _SeqEval

    env = CoverageParallelEnv(tiny(n_users=8, slots=6, mobile=True, start="random"))
    checked = 0
    for seed in range(3):
        env.reset(seed=seed)
        inst = build_instance(env)
        ev = _SeqEval(inst)
        assert ev.exact_slots
        pts = [p for p in range(inst.n_points) if p != inst.start[0]][:: max(1, inst.n_points // 5)]
        for seq in ([pts[0]], pts[:2], [pts[0], pts[0], pts[1]]):
            users, total, _end, kept, _cov = ev(seq)
            assert kept == list(dict.fromkeys(seq))[: len(kept)] and kept  # in order, no repeat
            assert (users, total) == plan_value(inst, sequence_plan(inst, kept))
            checked += 1
    assert checked == 9


def test_a_plan_the_local_search_found_is_named_and_the_search_gets_the_clock(monkeypatch) -> None:
    """With the beams stubbed to let every UAV stay, the local search improves the plan: the
    method says "beam+local", and the local search was given the solve's clock."""
    import uavmulti.oracle.solve as solve_mod
    from uavmulti.oracle.clock import Clock

    clocks = []
    real = solve_mod.improve_plan

    def local(inst, plan, evals, **kw):
        clocks.append(kw.get("clock"))
        return real(inst, plan, evals, **kw)

    monkeypatch.setattr(solve_mod, "improve_plan", local)
    monkeypatch.setattr(
        solve_mod, "beam_search", lambda inst, **kw: [[0] * inst.n_uavs] * inst.slots
    )
    monkeypatch.setattr(solve_mod, "coordinate_descent", lambda inst, plan, **kw: plan)
    monkeypatch.setattr(solve_mod, "trivial_bound", lambda inst: inst.n_users + 5)
    monkeypatch.setattr(
        solve_mod, "milp_solve", lambda inst, *a: (inst.n_users + 5, None, False, 0)
    )
    env = _two_uav_env()
    sol = solve_episode(env, time_limit=1000.0)
    # the loose stubbed bounds leave the arrival LP to prove the bound
    assert sol.method == "beam+local/lp" and sol.distinct_users > 0
    assert clocks and all(isinstance(c, Clock) and c.left() is not None for c in clocks)


@pytest.mark.parametrize(
    ("kw", "message"),
    [
        (
            {"time_limit": 0},
            "oracle time_limit: expected a positive number of seconds or None, got 0",
        ),
        ({"time_limit": math.nan}, "oracle time_limit: expected a positive number of seconds"),
        (
            {"delay_time_limit": -1.0},
            "oracle delay_time_limit: expected a number of seconds ≥ 0 or None, got -1.0",
        ),
    ],
)
def test_bad_time_limits_are_refused_by_name(kw, message) -> None:
    with pytest.raises(ValueError, match="^" + message.replace("(", r"\(")):
        solve_episode(_two_uav_env(), **kw)
    solve_episode(_two_uav_env(), delay_time_limit=0.0)  # 0 is allowed for the delay


def test_the_local_search_never_returns_a_worse_plan() -> None:
    """improve_plan keeps a candidate only if it covers more users, or as many sooner: its plan
    is never worse than the one it was given, for users and then for the delay."""
    from uavmulti.oracle.sequences import improve_plan

    for k, mobile in ((2, False), (2, True), (1, True)):
        env = CoverageParallelEnv(
            tiny(n_users=10, slots=6, n_uavs=k, mobile=mobile, start="random")
        )
        for seed in range(3):
            env.reset(seed=seed)
            inst = build_instance(env)
            for width in (1, 8):
                start = beam_search(inst, width=width, per_pos=2)
                u0, t0 = plan_value(inst, start)
                plan, _ = improve_plan(inst, start, 400)
                u1, t1 = plan_value(inst, plan)
                assert (u1, -t1) >= (u0, -t0)


def test_an_unbounded_beam_is_the_brute_force_optimum() -> None:
    """With a width no layer reaches, the beam keeps every distinct (position, covered) state:
    its plan is the best of all action sequences, for users and then for the delay."""
    env = CoverageParallelEnv(tiny(n_users=7, slots=4, start="random"))
    for seed in range(3):
        env.reset(seed=seed)
        inst = build_instance(env)
        users, total = plan_value(inst, beam_search(inst, width=10**6, per_pos=10**6))
        assert (users, -total) == brute_force(env)


def test_the_milp_plan_is_taken_for_more_users_only(monkeypatch) -> None:
    """The MILP decides the number of users only: its plan replaces the searches' plan when it
    covers more users, never on a tie, so the delay reported comes from the deterministic
    searches, not from whichever of several optima HiGHS returns. The searches are pinned to
    one plan (the wide beam, coordinate descent and local search give it back unchanged) and
    the trivial bound is loosened so that the MILP runs."""
    import uavmulti.oracle.solve as solve_mod

    env = CoverageParallelEnv(two_corners())
    env.reset(seed=0)
    early = [[2, 6], [0, 5], [0, 0]]  # every user (8), Σ delay 3·1 + 5·2 = 13
    late = [[0, 0], [2, 6], [0, 5]]  # the same users one slot later: Σ delay 3·2 + 5·3 = 21
    uav0_only = [[2, 0], [0, 0], [0, 0]]  # UAV 0's three users in slot 1
    inst = build_instance(env)
    assert plan_value(inst, early) == (8, 13) and plan_value(inst, late) == (8, 21)
    assert plan_value(inst, uav0_only) == (3, 3)
    monkeypatch.setattr(solve_mod, "trivial_bound", lambda inst: inst.n_users + 1)
    monkeypatch.setattr(solve_mod, "coordinate_descent", lambda inst, plan, clock: plan)
    monkeypatch.setattr(solve_mod, "improve_plan", lambda inst, plan, n, clock: (plan, 0))
    monkeypatch.setattr(solve_mod, "milp_solve", lambda inst, *a: (8, early, True, 1))
    for searched, method, delay in ((late, "beam", 21 / 8), (uav0_only, "milp", 13 / 8)):
        monkeypatch.setattr(solve_mod, "beam_search", lambda inst, width, per_pos, s=searched: s)
        sol = solve_episode(env)
        assert (sol.distinct_users, sol.upper_bound, sol.optimal) == (8, 8, True)
        assert sol.method == f"{method}/milp", sol.method  # the plan's search / the bound's
        assert sol.avg_delay == pytest.approx(delay)


def test_at_scale_a_beam_pass_between_the_local_search_rounds(monkeypatch) -> None:
    """At scale, the second round of local search starts with one pass of coordinate descent
    (a beam of :data:`SCALE_BEAM` per UAV against the other's plan). Hand-worked on the
    two-corners world: from every UAV staying, a stubbed first round of local search brings UAV
    0's three users (slot 1) and nothing after; the beam pass then adds UAV 1's five in slot 2,
    the best plan of all (8 users, Σ delay 3·1 + 5·2 = 13), which the bound proves."""
    import uavmulti.oracle.solve as solve_mod

    monkeypatch.setattr(solve_mod, "AT_SCALE", 1)
    env = CoverageParallelEnv(two_corners())
    env.reset(seed=0)
    inst = build_instance(env)
    stay = [[0, 0]] * 3
    uav0_only = [[2, 0], [0, 0], [0, 0]]
    assert plan_value(inst, uav0_only) == (3, 3)
    firsts: list[list[list[int]]] = []

    def local(inst, plan, evals, rounds, clock):  # type: ignore[no-untyped-def]
        firsts.append(plan)
        return (uav0_only if len(firsts) == 1 else plan), 1

    passes: list[dict] = []
    real_cd = solve_mod.coordinate_descent

    def cd(inst, plan, **kw):  # type: ignore[no-untyped-def]
        passes.append(kw)
        return real_cd(inst, plan, **kw)

    monkeypatch.setattr(solve_mod, "improve_plan", local)
    monkeypatch.setattr(solve_mod, "coordinate_descent", cd)
    sol = solve_episode(env, seeds=[stay])
    assert (sol.distinct_users, sol.avg_delay) == (8, 13 / 8)
    assert sol.upper_bound == 8 and sol.optimal
    assert sol.method.startswith("seed+local+cd/")
    assert len(passes) == 1 and len(firsts) == 2  # local search, the beam pass, local search
    w, per = solve_mod.SCALE_BEAM
    assert (passes[0]["width"], passes[0]["per_pos"], passes[0]["rounds"]) == (w, per, 1)
    assert plan_value(inst, firsts[1]) == (8, 13)  # the second round starts from the beam's plan
    assert replay(env, 0, sol.actions) == (8, pytest.approx(13 / 8))


@pytest.mark.slow
@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    seed=st.integers(0, 10_000),
    acts=st.lists(
        st.lists(st.integers(0, N_ACTIONS - 1), min_size=2, max_size=2), min_size=3, max_size=3
    ),
)
def test_at_scale_the_plan_covers_what_it_claims(seed: int, acts: list[list[int]]) -> None:
    """Random tiny worlds solved at scale from a random seed plan (two rounds of local search
    with the beam pass between them): the plan is never below the seed, replayed through the
    env it covers the users it claims, at most the brute-force optimum, which the bound never
    goes below."""
    import uavmulti.oracle.solve as solve_mod

    env = CoverageParallelEnv(tiny(n_users=10, slots=3, n_uavs=2, start="random"))
    env.reset(seed=seed)
    best = brute_force(env)[0]
    env.reset(seed=seed)
    inst = build_instance(env)
    assert min(solve_mod.SCALE_ROUNDS, solve_mod.SCALE_ROUND_WORK // 60) == 2
    old, solve_mod.AT_SCALE = solve_mod.AT_SCALE, 1
    try:
        sol = solve_episode(env, seeds=[acts])
    finally:
        solve_mod.AT_SCALE = old
    assert sol.method.startswith("seed")
    assert plan_value(inst, acts)[0] <= sol.distinct_users <= best <= sol.upper_bound
    users, delay = replay(env, seed, sol.actions)
    assert users == sol.distinct_users
    assert delay == pytest.approx(sol.avg_delay, nan_ok=True)
