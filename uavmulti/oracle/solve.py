"""The offline oracle: the best trajectory of K UAVs for one episode, and a proven upper bound.

The oracle knows every user's position in every slot (``env.users_at(t)``) and plans the K UAVs'
T actions before slot 1. The primary objective is the number of *distinct* users covered; the
secondary one, among trajectories with that number, the smallest mean first-coverage delay D
(see ``docs/model.md``). :func:`solve_episode` returns an :class:`OracleSolution`.

What the solution proves:

* ``upper_bound`` is proven: no trajectory of the K UAVs, hence no policy, covers more users in
  this episode. The solver checks that its plan never exceeds it (a plan above the bound would
  mean a wrong bound, and raises ``AssertionError`` rather than being papered over).
* ``optimal`` means the plan's number of users equals that bound. Only then is the plan's
  number of users an upper bound for every policy. Where ``optimal`` is False the plan is the
  best found, not proven best: a policy can cover more users than the plan in that episode, so
  a gap ``oracle − policy`` can be negative there.
* ``delay_optimal`` means the delay is proved minimal too; only the one-UAV, stationary-users
  search can prove that (elsewhere the delay is best effort).

The searches, cheapest first (each in its own module):

* the reachability bound U0 (:func:`~uavmulti.oracle.instance.trivial_bound`): a plan that
  reaches it is optimal;
* beam search over joint positions, and coordinate descent for several UAVs
  (:mod:`uavmulti.oracle.beam`);
* local search on each UAV's sequence of useful visits (:mod:`uavmulti.oracle.sequences`);
* the exact visit-sequence branch and bound for one UAV and stationary users
  (:mod:`uavmulti.oracle.branch_and_bound`), which proves the number of users and then the delay;
* the time-expanded MILP, on tiny instances (:mod:`uavmulti.oracle.milp`);
* last, where the plan is below the bound: the arrival LP bound (:mod:`uavmulti.oracle.lp_bound`),
  which charges the travel (it changes the bound, never the plan); at scale, with static
  coverage, that LP is solved by column generation (:mod:`uavmulti.oracle.colgen`).

**At scale** (K × T × states ≥ :data:`AT_SCALE`, the city worlds) the searches above take
minutes; :func:`solve_episode` then starts from the ``seeds`` plans it is given (the ``oracle``
policy gives it the ``coordinated`` policy's rollout) or, without any, the small beam, runs up to
two rounds of local search with a budget scaled to the episode's size, with one pass of
coordinate descent (each UAV re-planned by a small beam against the others) between them, and
proves the bounds.

Altitude levels change none of this: a UAV's state is (hover point, level), climb and descend are
two more moves, and every search above runs on states (:mod:`uavmulti.oracle.instance`). Coverage
that changes from slot to slot (moving users, users on tracks, random line of sight) is a row per
slot; every search reads it as it reads moving users.

**Capacity** (at most C users served by one UAV in a slot; :func:`_solve_capacity`). Served users
are a subset of covered ones, so the best plan *without* the capacity covers at least as many
users as any plan with it: the whole search above, run on the uncapacitated instance, gives a
sound upper bound (tightened to ``K·T·C``, the most that K UAVs can serve in T slots). The plan
itself is the best by the capacitated value among the uncapacitated plan, beams that apply the
env's serving rule (:mod:`uavmulti.oracle.beam`) and receding-horizon rollouts
(:mod:`uavmulti.oracle.rollout`), improved by coordinate descent for several UAVs. On instances small enough, the exhaustive
recursion (:func:`~uavmulti.oracle.beam.exact_search`) runs first and proves the plan best for
both objectives. The chosen plan is replayed through the env's own rules (``env.rules.step`` on
a copy of the episode), and those are the numbers reported; a replay that disagrees with the
oracle's own scoring raises ``AssertionError``. ``optimal`` is True only where the replayed users
equal the bound.

**SINR coverage, batteries and no-fly zones** (``coverage.model: sinr``, ``uavs.energy``,
``area.no_fly``): the searches above run on a relaxation of the episode (the interference-free
disks, the episode cut to the last slot a battery can last, the zones open), whose bound is
sound for the true one, and the plan reported is the relaxed plan (or one searched with the
zones closed) replayed by the env's rules (:mod:`uavmulti.oracle.relaxed`).

Timings and proved fractions: ``benchmarks/oracle_speed.py``.

Determinism: every search is bounded by counted work, not by time: beam widths, local-search
evaluations, branch-and-bound nodes and MILP nodes (HiGHS without a time limit), all scaled by
``effort``. With the defaults (``time_limit=None``) the same episode gives the same plan, bound
and flags on every run (and on every machine: apart from the tiny MILPs, all of it is integer
arithmetic and stable sorts). A ``time_limit`` (or a positive ``delay_time_limit``) adds a
wall-clock cap on top; results under such a cap depend on the machine and its load and are
**not reproducible**.
"""

from __future__ import annotations

import functools
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

from .beam import EXACT_STATES, SMALL_BEAM, WIDE_BEAM, beam_search, coordinate_descent, exact_search
from .branch_and_bound import BB_NODES, DELAY_BB_NODES, sequence_search
from .clock import Clock
from .colgen import CG_ITERS, colgen_bound
from .instance import Instance, build_instance, plan_value, trivial_bound
from .lp_bound import LAGRANGE_ITERS, lagrangian_bound
from .milp import MILP_MAX_TINY, MILP_MAX_VARS, MILP_NODES, milp_size, milp_solve
from .relaxed import relaxations, replay, solve_relaxed
from .rollout import ROLLOUT_HORIZONS, rollout
from .sequences import LOCAL_EVALS, improve_plan, sequence_plan

if TYPE_CHECKING:
    from ..envs.coverage import CoverageParallelEnv

__all__ = ["AT_SCALE", "OracleSolution", "at_scale", "solve_episode"]

#: Instances with (UAVs × slots × states) at least this are solved "at scale" (city episodes):
#: the seed plans (or the small beam), then up to two rounds of local search (:data:`SCALE_WORK`)
#: with a pass of coordinate descent by a small beam between them (:data:`SCALE_BEAM`); the
#: wide beam and the exact searches are skipped.
AT_SCALE = 1_000_000
#: Local-search work at scale: evaluations per UAV = SCALE_WORK / (UAVs × slots × users), within
#: :data:`SCALE_EVALS`. Measured (CPU, one episode, on a shared box): three times the work of
#: before (800,000,000, within 100–2,000) took `city/corners_4km_k8` from 973 to 1,000 users for
#: 25 → 32 s and `city/spread_5km_k16_short` from 1,981 to 1,984 for 39 → 37 s; six times gave
#: 1,007 on the first for 45 s.
SCALE_WORK = 2_400_000_000
SCALE_EVALS = (100, 6000)
#: Rounds of that local search at scale: SCALE_ROUND_WORK / (UAVs × slots × users), 1 to
#: :data:`SCALE_ROUNDS` (more rounds where the episode is smaller; a round that improves nothing
#: ends it). Every round after the first starts with one pass of coordinate descent by the beam
#: :data:`SCALE_BEAM` (each UAV re-planned against the others' plan).
SCALE_ROUND_WORK = 1_500_000
SCALE_ROUNDS = 2
#: (width, states per position) of that beam. Measured (CPU, on a shared box), on
#: `city/corners_4km_k8` seeds 0 and 1: local search, beam pass, local search gave 1,014 and
#: 1,020 users in 21–29 s, where three rounds of local search gave 1,000 and 1,006 in 32 s.
SCALE_BEAM = (300, 3)


@dataclass
class OracleSolution:
    """The oracle's plan for one episode and what it proved about it (see the module docstring).

    ``upper_bound`` is always a proven bound on the users of every trajectory of the K UAVs.
    ``distinct_users`` is an upper bound for every policy only where ``optimal`` is True;
    elsewhere a policy may beat the plan (a negative gap).
    """

    actions: list[list[int]]  # T lists of K action ints (the lattice's action order)
    distinct_users: int  # covered by ``actions``
    upper_bound: int  # proven: ≥ the distinct users of every trajectory of the K UAVs
    optimal: bool  # distinct_users == upper_bound (the plan is proved best)
    avg_delay: float  # D of ``actions`` (NaN when nobody is covered)
    solve_seconds: float  # wall-clock time (for benchmarks; not reproducible)
    method: str  # which method found the plan, and which proved the bound
    delay_optimal: bool = False  # the secondary objective is proved minimal too
    nodes: int = 0  # branch-and-bound nodes expanded (visit-sequence search and MILP)
    evals: int = 0  # visit sequences evaluated by the local search


def _delay(users: int, total: int) -> float:
    return total / users if users else math.nan


def _check_limit(name: str, value: float | None, allow_zero: bool = False) -> float | None:
    if value is None:
        return None
    v = float(value)
    if not (v > 0 or (allow_zero and v == 0)) or math.isnan(v):
        what = "a number of seconds ≥ 0" if allow_zero else "a positive number of seconds"
        raise ValueError(f"oracle {name}: expected {what} or None, got {value!r}")
    return v


def _check_bound(users: int, ub: int, bound_by: str) -> None:
    """The invariant ``users ≤ ub``: a plan above a proven bound means the bound is wrong.

    Raised, not repaired: raising the bound to the plan's value would hide the bug and make
    ``optimal`` look true.
    """
    if users > ub:
        raise AssertionError(
            f"oracle: a plan covers {users} users, above the {bound_by} upper bound {ub}; "
            "that bound is wrong (a bug in the oracle)"
        )


def _solution(
    plan: list[list[int]],
    users: int,
    total: int,
    ub: int,
    bound_by: str,
    method: str,
    delay_opt: bool,
    nodes: int,
    evals: int,
) -> OracleSolution:
    """The solution of a finished search, after checking the plan against its bound
    (:func:`_check_bound`); ``solve_seconds`` is filled in by the caller."""
    _check_bound(users, ub, bound_by)
    return OracleSolution(
        actions=plan,
        distinct_users=users,
        upper_bound=ub,
        optimal=users == ub,
        avg_delay=_delay(users, total),
        solve_seconds=0.0,
        method=f"{method}/{bound_by}",
        delay_optimal=delay_opt,
        nodes=nodes,
        evals=evals,
    )


def solve_episode(
    env: CoverageParallelEnv,
    time_limit: float | None = None,
    delay_time_limit: float | None = None,
    effort: float = 1.0,
    seeds: Sequence[list[list[int]]] = (),
) -> OracleSolution:
    """The oracle's plan for the episode ``env`` was just reset to (see the module docstring).

    ``seeds``: plans (T lists of K actions) to start from, e.g. a planner's rollout; the best
    of them is the first incumbent (at scale they replace the small beam).

    Phase 1 (the number of users): small beam; if it does not reach the trivial bound, a wide
    beam, coordinate descent (K > 1), local search, the visit-sequence branch and bound (K = 1,
    stationary users) and, for small instances, the MILP.
    Phase 2 (the delay at that number of users): a wide beam (if not run yet), local search, and
    the lexicographic branch and bound (K = 1, stationary users), which proves the delay minimal
    when it finishes. ``delay_time_limit=0`` skips phase 2.

    Every search is bounded by counted work (:data:`LOCAL_EVALS`, :data:`BB_NODES`,
    :data:`DELAY_BB_NODES`, :data:`MILP_NODES`, times ``effort``), so with ``time_limit`` and
    ``delay_time_limit`` None the result is deterministic. ``time_limit`` (seconds, whole solve)
    and a positive ``delay_time_limit`` (seconds, phase 2) are optional wall-clock caps on top;
    results under them are not reproducible. The env is not stepped.
    """
    t0 = time.perf_counter()
    limit = _check_limit("time_limit", time_limit)
    dlimit = _check_limit("delay_time_limit", delay_time_limit, allow_zero=True)
    if not effort > 0 or math.isinf(effort):
        raise ValueError(f"oracle effort: expected a positive finite number, got {effort!r}")
    clock = Clock(limit)
    inst = build_instance(env)
    plans = [_checked_seed(inst, p) for p in seeds]
    if relaxations(env):  # SINR, batteries, no-fly zones: bound by a relaxation (.relaxed)
        search = functools.partial(_search, clock=clock, dlimit=dlimit, effort=effort, env=None)
        sol = solve_relaxed(env, inst, search, plans, clock, effort, _at_scale(inst))
    else:
        sol = _search(inst, plans, clock, dlimit, effort, env)
    sol.solve_seconds = time.perf_counter() - t0
    return sol


def _search(
    inst: Instance,
    plans: list[list[list[int]]],
    clock: Clock,
    dlimit: float | None,
    effort: float,
    env: CoverageParallelEnv | None,
) -> OracleSolution:
    """The searches on ``inst`` (at scale, without or with a capacity); ``env``: the episode
    whose rules a capacitated plan is checked against (None: no check, on a relaxed instance)."""
    if inst.capacity is None and _at_scale(inst):
        return _solve_at_scale(inst, plans, clock, effort)
    if inst.capacity is None:
        return _solve(inst, clock, dlimit, effort, plans)
    return _solve_capacity(env, inst, clock, dlimit, effort, plans)


def _large(n_uavs: int, slots: int, states: int) -> bool:
    return n_uavs * slots * states >= AT_SCALE


def _at_scale(inst: Instance) -> bool:
    return _large(inst.n_uavs, inst.slots, inst.n_points)


def at_scale(env: CoverageParallelEnv) -> bool:
    """Whether :func:`solve_episode` solves ``env``'s episodes at scale (:data:`AT_SCALE`)."""
    return _large(env.n_uavs, env.slots, env.lattice.n_points * env.rules.n_levels)


def _checked_seed(inst: Instance, plan: list[list[int]]) -> list[list[int]]:
    """A seed plan as T lists of K valid action ints (else ValueError)."""
    ok = len(plan) == inst.slots and all(
        len(a) == inst.n_uavs and all(0 <= int(x) < inst.n_actions for x in a) for a in plan
    )
    if not ok:
        raise ValueError(
            f"oracle seeds: expected {inst.slots} lists of {inst.n_uavs} actions "
            f"in 0..{inst.n_actions - 1}"
        )
    return [[int(x) for x in a] for a in plan]


def _best_of(inst: Instance, plans: list[list[list[int]]]) -> list[list[int]] | None:
    """The best plan of ``plans`` (users, then smaller Σ delay, then the first); None if none."""
    best, best_v = None, (-1, 0)
    for p in plans:
        v = plan_value(inst, p)
        if (v[0], -v[1]) > (best_v[0], -best_v[1]):
            best, best_v = p, v
    return best


def _tighten(inst: Instance, users: int, ub: int, bound_by: str) -> tuple[int, str]:
    """The arrival LP's bound (:mod:`.lp_bound`) where the plan does not reach ``ub``: solved
    by column generation at scale with static coverage (:mod:`.colgen`), else its dual
    function's subgradient steps."""
    if users >= ub:
        return ub, bound_by
    if _at_scale(inst) and not inst.moving:
        lp = colgen_bound(inst, CG_ITERS, lower=users, upper=ub)
    else:
        lp = lagrangian_bound(inst, LAGRANGE_ITERS, lower=users, upper=ub)
    if lp.bound is not None and lp.bound < ub:
        return lp.bound, "lp"
    return ub, bound_by


def _solve_at_scale(
    inst: Instance, seeds: list[list[list[int]]], clock: Clock, effort: float
) -> OracleSolution:
    """City-size episodes (see :data:`AT_SCALE`): the seeds (or, without any, the small beam),
    up to :data:`SCALE_ROUNDS` rounds of local search (a beam pass of coordinate descent
    before each after the first), and the bounds; the delay is best effort."""
    plan = _best_of(inst, seeds)
    method = "seed"
    if plan is None:
        plan, method = beam_search(inst, width=SMALL_BEAM[0], per_pos=SMALL_BEAM[1]), "beam"
    users, total = plan_value(inst, plan)
    ub, bound_by = trivial_bound(inst), "trivial"
    evals = 0
    size = inst.n_uavs * inst.slots * max(1, inst.n_users)
    per_uav = max(1, int(min(SCALE_EVALS[1], max(SCALE_EVALS[0], SCALE_WORK / size)) * effort))
    rounds = min(SCALE_ROUNDS, max(1, SCALE_ROUND_WORK // size))
    for r in range(rounds):
        if users >= ub or clock.expired():
            break
        cand, by = plan, method
        if r:  # between two rounds: each UAV re-planned by a beam against the others
            w, per = SCALE_BEAM
            cand = coordinate_descent(inst, plan, rounds=1, clock=clock, width=w, per_pos=per)
            if plan_value(inst, cand) != (users, total) and "+cd" not in by:
                by += "+cd"
        cand, n = improve_plan(inst, cand, per_uav, rounds=1, clock=clock)
        evals += n
        v = plan_value(inst, cand)
        if (v[0], -v[1]) <= (users, -total):
            break
        plan, (users, total) = cand, v
        method = by if "+local" in by else by + "+local"
    ub, bound_by = _tighten(inst, users, ub, bound_by)
    return _solution(plan, users, total, ub, bound_by, method, False, 0, evals)


def _solve(
    inst: Instance,
    clock: Clock,
    dlimit: float | None,
    effort: float,
    seeds: list[list[list[int]]] | None = None,
) -> OracleSolution:
    """The searches on an instance without a capacity (see :func:`solve_episode`)."""
    local_evals = max(1, int(LOCAL_EVALS * effort))
    ub = trivial_bound(inst)
    k1_static = inst.n_uavs == 1 and not inst.moving
    plan = beam_search(inst, width=SMALL_BEAM[0], per_pos=SMALL_BEAM[1])
    users, total = plan_value(inst, plan)
    method, bound_by = "beam", "trivial"
    seed = _best_of(inst, seeds or [])
    if seed is not None and plan_value(inst, seed)[0] > users:
        plan, (users, total), method = seed, plan_value(inst, seed), "seed"
    delay_opt = False
    nodes = evals = 0

    def take(cand: list[list[int]] | None, name: str) -> None:
        nonlocal plan, users, total, method
        if cand is None:
            return
        v = plan_value(inst, cand)
        if (v[0], -v[1]) > (users, -total):
            plan, (users, total), method = cand, v, name

    def local(clk: Clock) -> None:
        nonlocal evals
        cand, n = improve_plan(inst, plan, local_evals, clock=clk)
        evals += n
        take(cand, "beam+local")

    wide = (max(SMALL_BEAM[0], WIDE_BEAM[0] // inst.n_uavs), WIDE_BEAM[1])
    wide_done = False
    # ---- phase 1: the number of users
    if users < ub and not clock.expired():
        take(beam_search(inst, width=wide[0], per_pos=wide[1]), "beam")
        wide_done = True
        if inst.n_uavs > 1 and users < ub:
            take(coordinate_descent(inst, plan, clock=clock), "beam+cd")
    if users < ub and not clock.expired():
        local(clock)
    if k1_static and users < ub and not clock.expired():
        _, seq, finished, n = sequence_search(
            inst, (users, total), max(1, int(BB_NODES * effort)), primary_only=True, clock=clock
        )
        nodes += n
        if seq is not None:
            take(sequence_plan(inst, seq), "sequence-bb")
        if finished:
            ub, bound_by = users, "sequence-bb"
    left = clock.left()
    size = milp_size(inst)
    milp_ok = (
        size * inst.n_users <= MILP_MAX_TINY
        if left is None
        else left > 0.5 and size <= MILP_MAX_VARS
    )
    if users < ub and milp_ok:
        mub, mplan, _proved, n = milp_solve(inst, max(1, int(MILP_NODES * effort)), left)
        nodes += n
        if mub < ub:
            ub, bound_by = mub, "milp"
        if mplan is not None and plan_value(inst, mplan)[0] > users:
            take(mplan, "milp")
    # ---- phase 2: the delay among plans with that many users
    if dlimit != 0:
        dclock = Clock(dlimit, parent=clock)
        # K = 1, stationary users: local search, then the exact search (the wide beam, measured,
        # did not help it); the wide beam only if that search does not finish.
        if not wide_done and not k1_static and not dclock.expired():
            take(beam_search(inst, width=wide[0], per_pos=wide[1]), "beam")
            wide_done = True
        if not dclock.expired():
            local(dclock)
        if k1_static and users == ub and not dclock.expired():
            _, seq, finished, n = sequence_search(
                inst, (users, total), max(1, int(DELAY_BB_NODES * effort)), clock=dclock
            )
            nodes += n
            if seq is not None:
                take(sequence_plan(inst, seq), "sequence-bb")
            delay_opt = finished
        if not delay_opt and not wide_done and not dclock.expired():
            take(beam_search(inst, width=wide[0], per_pos=wide[1]), "beam")
    ub, bound_by = _tighten(inst, users, ub, bound_by)
    return _solution(plan, users, total, ub, bound_by, method, delay_opt, nodes, evals)


def _solve_capacity(
    env: CoverageParallelEnv | None,
    inst: Instance,
    clock: Clock,
    dlimit: float | None,
    effort: float,
    seeds: list[list[list[int]]],
) -> OracleSolution:
    """The searches with a capacity (see the module docstring)."""
    plan = exact_search(inst, EXACT_STATES)
    nodes = evals = 0
    delay_opt = False
    if plan is not None:  # exhaustive: the plan is the best of all, for both objectives
        users, total = plan_value(inst, plan)
        ub, method, bound_by, delay_opt = users, "exact", "exact", True
    else:
        # the bound: the best plan without a capacity covers at least as many users
        sol_u = _solve(inst.uncapacitated(), clock, 0, effort)
        nodes, evals = sol_u.nodes, sol_u.evals
        ub_cap = trivial_bound(inst)
        ub, bound_by = sol_u.upper_bound, "uncapacitated-" + sol_u.method.split("/")[-1]
        if ub_cap < ub:
            ub, bound_by = ub_cap, "capacity"
        plan = sol_u.actions
        users, total = plan_value(inst, plan)
        method = "uncapacitated"

        def take(cand: list[list[int]], name: str) -> None:
            nonlocal plan, users, total, method
            v = plan_value(inst, cand)
            if (v[0], -v[1]) > (users, -total):
                plan, (users, total), method = cand, v, name

        take(beam_search(inst, width=SMALL_BEAM[0], per_pos=SMALL_BEAM[1]), "beam")
        for p in seeds:
            take(p, "seed")
        wide = (max(SMALL_BEAM[0], WIDE_BEAM[0] // inst.n_uavs), WIDE_BEAM[1])
        if (users < ub or dlimit != 0) and not clock.expired():
            take(beam_search(inst, width=wide[0], per_pos=wide[1]), "beam")
            if inst.n_uavs > 1 and not clock.expired():
                take(coordinate_descent(inst, plan, clock=clock), "beam+cd")
        before = method
        for h in ROLLOUT_HORIZONS:
            if users < ub and not clock.expired():
                take(rollout(inst, h), f"rollout{h}")
        if method != before and inst.n_uavs > 1 and not clock.expired():
            take(coordinate_descent(inst, plan, clock=clock), method + "+cd")
    replayed = (users, total) if env is None else replay(env, plan)
    if replayed != (users, total):
        raise AssertionError(
            f"oracle: the plan scores {users} users (Σ delay {total}) by the oracle's serving rule "
            f"but {replayed[0]} (Σ delay {replayed[1]}) by the env's (a bug in the oracle)"
        )
    return _solution(plan, users, total, ub, bound_by, method, delay_opt, nodes, evals)
