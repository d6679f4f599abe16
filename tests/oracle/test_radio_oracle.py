"""The oracle on radio worlds (altitude levels, capacity, users on tracks, random line of sight):
its instance follows the env's move and coverage rules, its plan is the best of every action
sequence (a brute-force enumeration that scores them as the env does), its bound is never below
any plan, and with one level everything is exactly the disk oracle's."""

from __future__ import annotations

import copy
import itertools
from collections import deque
from typing import Any

import numpy as np
import pytest

from uavmulti.envs.coverage import CoverageParallelEnv
from uavmulti.oracle import beam, build_instance, plan_value, solve_episode, trivial_bound
from uavmulti.oracle.beam import beam_search, exact_search
from uavmulti.oracle.branch_and_bound import sequence_search
from uavmulti.oracle.milp import milp_solve
from uavmulti.oracle.sequences import improve_plan, sequence_plan
from uavmulti.scenario import Scenario
from uavmulti.scenario.schema import build_scenario
from uavmulti.sim.capacity import serve

WAYPOINT = {"model": "random_waypoint", "speed": [30.0, 90.0], "pause": [0, 1]}


def radio(
    k: int = 1,
    slots: int = 3,
    capacity: int | None = None,
    mobility: dict | None = None,
    los: str = "mean",
    users: int = 7,
    levels: tuple[float, ...] = (30.0, 60.0, 120.0),
) -> Scenario:
    """A 400 m area of 4 × 4 cells (41 hover points), dense urban at 85 dB: ground radii of about
    43, 64 and 79 m at 30, 60 and 120 m; ``users`` users around the centre (std 120 m)."""
    uavs: dict = {"count": k, "slots": slots, "start": "random"}
    if len(levels) == 1:
        uavs["altitude"] = levels[0]
    else:
        uavs["altitudes"] = list(levels)
    if capacity is not None:
        uavs["capacity"] = capacity
    ucfg: dict = {"count": users, "clusters": [{"weight": 1.0, "mean": [200, 200], "std": 120}]}
    if mobility is not None:
        ucfg["mobility"] = mobility
    data = {
        "name": "test/radio_oracle",
        "area": {"side": 400, "cells_per_side": 4},
        "coverage": {
            "model": "a2g",
            "environment": "dense_urban",
            "max_path_loss_db": 85,
            "los": los,
        },
        "uavs": uavs,
        "users": ucfg,
    }
    return build_scenario(data, "test/radio_oracle")


# ----------------------------------------------------------------------------- brute force
def _paths(env: CoverageParallelEnv, k: int, seqs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(states (Q, T), coverage (Q, T) as ints) of UAV k for every action sequence: the env's own
    move rule (``rules.move``) and coverage tables (``world.coverages``)."""
    rules, world = env.rules, env.world
    g = env.lattice.n_nodes
    q_n, T = seqs.shape
    states = np.zeros((q_n, T), dtype=np.int64)
    cov = np.zeros((q_n, T), dtype=np.int64)
    memo: dict[tuple[int, int, int], int] = {}
    for i, seq in enumerate(seqs.tolist()):
        node, lv = world.nodes[k], world.level[k]
        for t, a in enumerate(seq, start=1):
            node, lv, _ = rules.move(node, lv, a)
            states[i, t - 1] = lv * g + node
            key = (node, lv, t)
            if key not in memo:
                memo[key] = world.coverages[lv].nodes([node], t)[0]
            cov[i, t - 1] = memo[key]
    return states, cov


def _served_new(env: CoverageParallelEnv, state: int, t: int, fresh: int) -> int:
    """The users the env's capacity rule lets a UAV at ``state`` serve out of ``fresh`` (users it
    covers that nobody has served): :func:`uavmulti.sim.capacity.serve` itself."""
    g, n1 = env.lattice.n_nodes, env.lattice.n + 1
    node = state % g
    xy = np.array([divmod(node, n1)], dtype=np.float64) * env.lattice.half
    return serve([fresh], 0, env.rules.capacity, env.world.users_at(t), xy)[0]


def brute_force(env: CoverageParallelEnv) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every joint action sequence of the episode (K = 1 or 2) scored as the env scores it:
    (joint sequences (Q, T, K), distinct users (Q,), Σ first-coverage slot (Q,))."""
    K, T, A = env.n_uavs, env.slots, env.rules.n_actions
    assert env.n_users <= 16 and K in (1, 2)
    seqs = np.array(list(itertools.product(range(A), repeat=T)), dtype=np.int64)
    paths = [_paths(env, k, seqs) for k in range(K)]
    q_n = len(seqs)
    if K == 1:
        idx = [np.arange(q_n)]
    else:
        idx = [np.repeat(np.arange(q_n), q_n), np.tile(np.arange(q_n), q_n)]
    cap = env.rules.capacity
    lut: dict[tuple[int, int, int], int] = {}
    served = np.zeros(len(idx[0]), dtype=np.int64)
    total = np.zeros(len(idx[0]), dtype=np.int64)
    for t in range(1, T + 1):
        before = served.copy()
        for k in range(K):
            states, cov = paths[k]
            st, new = states[idx[k], t - 1], cov[idx[k], t - 1] & ~served
            if cap is not None:
                over = np.flatnonzero(np.bitwise_count(new) > cap)
                if over.size:
                    keys = np.stack([st[over], new[over]], axis=1)
                    uniq, inv = np.unique(keys, axis=0, return_inverse=True)
                    vals = []
                    for s_, f_ in uniq.tolist():
                        if (s_, t, f_) not in lut:
                            lut[(s_, t, f_)] = _served_new(env, s_, t, f_)
                        vals.append(lut[(s_, t, f_)])
                    new = new.copy()
                    new[over] = np.array(vals, dtype=np.int64)[inv.ravel()]
            served |= new
        total += t * np.bitwise_count(served & ~before).astype(np.int64)
    joint = np.stack([seqs[i] for i in idx], axis=2)  # (Q, T, K)
    return joint, np.bitwise_count(served).astype(np.int64), total


def replay(env: CoverageParallelEnv, plan: list[list[int]]) -> tuple[int, int]:
    """(users, Σ first-coverage slot) of a plan by ``env.rules.step`` on a copy of the episode."""
    world = copy.deepcopy(env.world)
    total = 0
    for t, acts in enumerate(plan, start=1):
        env.rules.step(world, list(acts))
        total += t * world.newly[-1].bit_count()
    return world.distinct_users, total


def best_of(users: np.ndarray, total: np.ndarray) -> tuple[int, int]:
    m = int(users.max())
    return m, int(total[users == m].min())


def check_brute_force_is_the_env(env: CoverageParallelEnv, joint, users, total, n=12) -> None:
    rng = np.random.default_rng(0)
    for i in rng.integers(0, len(users), size=n).tolist():
        assert replay(env, joint[i].tolist()) == (int(users[i]), int(total[i]))


def check_the_plan_is_the_best(env: CoverageParallelEnv) -> tuple[tuple[int, int], Any]:
    """The oracle's plan on the env's episode against the brute force: the most users (and,
    where it proves it, the least delay), a bound never below them; (best, the solution)."""
    joint, users, total = brute_force(env)
    check_brute_force_is_the_env(env, joint, users, total)
    best = best_of(users, total)
    sol = solve_episode(env)
    u, tot = replay(env, sol.actions)
    assert u == sol.distinct_users == best[0]
    assert sol.upper_bound >= best[0]
    assert sol.optimal == (sol.distinct_users == sol.upper_bound)
    if sol.delay_optimal:
        assert tot == best[1]
    return best, sol


CASES_1 = [
    # (capacity, mobility, los)
    (None, None, "mean"),
    (None, WAYPOINT, "random"),
    (1, None, "mean"),
    (2, None, "random"),
    (1, WAYPOINT, "mean"),
    (2, WAYPOINT, "random"),
]


@pytest.mark.parametrize("capacity, mobility, los", CASES_1)
def test_one_uav_plan_is_the_best_of_every_sequence(capacity, mobility, los) -> None:
    """1 UAV, T = 4, three levels (11 actions: 14,641 sequences)."""
    env = CoverageParallelEnv(radio(1, 4, capacity, mobility, los, users=9))
    free = CoverageParallelEnv(radio(1, 4, None, mobility, los, users=9))  # same draws, no capacity
    binding = 0
    for seed in range(3):
        env.reset(seed=seed)
        best, sol = check_the_plan_is_the_best(env)
        if capacity is not None:
            assert sol.method == "exact/exact" and sol.optimal and sol.delay_optimal
            free.reset(seed=seed)
            binding += solve_episode(free).distinct_users > best[0]
    assert capacity is None or binding > 0  # the capacity changes the answer somewhere


CASES_2 = [
    (3, None, None, "mean"),
    (3, 1, None, "mean"),
    (3, 2, WAYPOINT, "random"),
    (2, None, WAYPOINT, "random"),
    (2, 1, WAYPOINT, "mean"),
]


@pytest.mark.parametrize("slots, capacity, mobility, los", CASES_2)
def test_two_uav_plan_is_the_best_of_every_sequence(slots, capacity, mobility, los) -> None:
    """2 UAVs, T ≤ 3, three levels (11^6 = 1.77 million joint sequences for T = 3)."""
    env = CoverageParallelEnv(radio(2, slots, capacity, mobility, los, users=6))
    for seed in range(2):
        env.reset(seed=seed)
        joint, users, total = brute_force(env)
        check_brute_force_is_the_env(env, joint, users, total, n=6)
        best = best_of(users, total)
        sol = solve_episode(env)
        u, tot = replay(env, sol.actions)
        assert u == sol.distinct_users == best[0]
        assert sol.upper_bound >= best[0]
        if sol.delay_optimal:
            assert tot == best[1]


def test_capacity_without_the_exhaustive_search_is_a_sound_bound(monkeypatch) -> None:
    """With the exhaustive search out of reach the oracle plans without the capacity for its bound
    and with it for its plan: plan ≤ best ≤ bound, and ``optimal`` only where plan == bound."""
    monkeypatch.setattr("uavmulti.oracle.solve.EXACT_STATES", 1)
    seen_gap = False
    for cap, mob in ((1, None), (2, WAYPOINT), (1, WAYPOINT)):
        env = CoverageParallelEnv(radio(1, 4, cap, mob, "mean"))
        for seed in range(4):
            env.reset(seed=seed)
            _, users, total = brute_force(env)
            sol = solve_episode(env)
            assert "exact" not in sol.method
            assert replay(env, sol.actions)[0] == sol.distinct_users <= users.max()
            assert sol.upper_bound >= users.max()
            assert sol.optimal == (sol.distinct_users == sol.upper_bound)
            seen_gap |= sol.upper_bound > users.max()
    assert seen_gap  # the bound without the capacity is loose somewhere: the check above can fail


# ----------------------------------------------------------------------------- the instance
def _bfs(succ: np.ndarray, s: int) -> np.ndarray:
    dist = np.full(succ.shape[0], -1, dtype=np.int64)
    dist[s] = 0
    queue = deque([s])
    while queue:
        p = queue.popleft()
        for q in succ[p].tolist():
            if dist[q] < 0:
                dist[q] = dist[p] + 1
                queue.append(q)
    return dist


def test_states_moves_and_coverage_follow_the_env() -> None:
    env = CoverageParallelEnv(radio(2, 3, 2, WAYPOINT, "random"))
    env.reset(seed=4)
    inst = build_instance(env)
    P, L, g = env.lattice.n_points, 3, env.lattice.n_nodes
    assert inst.n_points == P * L and inst.n_actions == 11 and inst.n_levels == L
    assert inst.moving and len(inst.cov_int) == env.slots + 1 and inst.capacity == 2
    pts = [tuple(map(int, p)) for p in inst.points]
    node_of = [env.lattice.node(x, y) for x, y in pts]
    assert inst.levels is not None
    for s in range(inst.n_points):
        lv = int(inst.levels[s])
        for a in range(11):
            q = int(inst.succ[s, a])
            assert (node_of[q], int(inst.levels[q])) == env.rules.move(node_of[s], lv, a)[:2]
        for t in range(1, env.slots + 1):
            assert inst.cov_int[t][s] == env.world.coverages[lv].nodes([node_of[s]], t)[0]
    for k, s in enumerate(inst.start):
        assert (node_of[s], int(inst.levels[s])) == (env.world.nodes[k], env.world.level[k])
    for s in (0, inst.start[0], inst.n_points - 1):  # the distance is the fewest actions
        assert np.array_equal(inst.dist_from(s), _bfs(inst.succ, s))
    assert inst.distances([0, 5, 90]) == [
        [int(inst.dist_from(i)[j]) for j in (0, 5, 90)] for i in (0, 5, 90)
    ]
    assert g == (env.lattice.n + 1) ** 2


def test_one_level_is_the_disk_instance() -> None:
    """An a2g scenario with one altitude is the disk instance with that radius: same arrays."""
    one = radio(1, 4, levels=(60.0,))
    disk = Scenario.model_validate(
        {
            "name": "disk",
            "area": {"side": 400, "cells_per_side": 4},
            "uavs": {"count": 1, "slots": 4, "start": "random", "coverage_radius": one.radii[0]},
            "users": one.users.model_dump(),
        }
    )
    a, b = CoverageParallelEnv(one), CoverageParallelEnv(disk)
    for seed in range(3):
        a.reset(seed=seed)
        b.reset(seed=seed)
        ia, ib = build_instance(a), build_instance(b)
        assert ia.levels is None and ia.succ.shape == (a.lattice.n_points, 9)
        assert np.array_equal(ia.succ, ib.succ) and ia.start == ib.start
        assert ia.cov_int == ib.cov_int and np.array_equal(ia.cov_words, ib.cov_words)
        sa, sb = solve_episode(a), solve_episode(b)
        assert (sa.actions, sa.distinct_users, sa.upper_bound, sa.method) == (
            sb.actions,
            sb.distinct_users,
            sb.upper_bound,
            sb.method,
        )


@pytest.mark.parametrize("capacity, mobility, los", CASES_1)
def test_plan_value_is_the_env_score(capacity, mobility, los) -> None:
    env = CoverageParallelEnv(radio(2, 6, capacity, mobility, los, users=14))
    rng = np.random.default_rng(3)
    for seed in range(3):
        env.reset(seed=seed)
        inst = build_instance(env)
        for _ in range(5):
            plan = rng.integers(0, 11, size=(env.slots, 2)).tolist()
            assert plan_value(inst, plan) == replay(env, plan)
        assert trivial_bound(inst) <= env.n_users
        if capacity is not None:
            assert trivial_bound(inst) <= 2 * env.slots * capacity


def test_searches_without_capacity_are_exact_with_levels() -> None:
    """The visit-sequence branch and bound, the MILP and the exhaustive recursion on 3 levels,
    1 UAV, stationary users: each gives the brute-force best (the first two users only)."""
    env = CoverageParallelEnv(radio(1, 4))
    for seed in range(4):
        env.reset(seed=seed)
        _, users, total = brute_force(env)
        best = best_of(users, total)
        inst = build_instance(env)
        (u, tot), seq, finished, _ = sequence_search(inst, (0, 0), 10**6)
        assert finished and (u, tot) == best and seq is not None
        assert plan_value(inst, sequence_plan(inst, seq)) == best
        ub, mplan, proved, _ = milp_solve(inst)
        assert proved and ub == best[0] and mplan is not None
        assert plan_value(inst, mplan)[0] == best[0]
        ex = exact_search(inst)
        assert ex is not None and plan_value(inst, ex) == best
        lp, _ = improve_plan(inst, beam_search(inst, 50, 2))
        assert plan_value(inst, lp)[0] <= best[0]


def test_searches_that_cannot_count_capacity_refuse_it() -> None:
    env = CoverageParallelEnv(radio(1, 3, capacity=1))
    env.reset(seed=0)
    inst = build_instance(env)
    with pytest.raises(ValueError, match="capacity"):
        sequence_search(inst, (0, 0))
    with pytest.raises(ValueError, match="capacity"):
        milp_solve(inst)
    with pytest.raises(ValueError, match="capacity"):
        improve_plan(inst, [[0]] * 3)
    u = inst.uncapacitated()
    assert u.capacity is None and u.cov_int is inst.cov_int


def test_exhaustive_search_gives_up_past_its_state_limit() -> None:
    env = CoverageParallelEnv(radio(2, 3, capacity=1, users=12))
    env.reset(seed=1)
    inst = build_instance(env)
    assert exact_search(inst, max_states=20) is None
    assert exact_search(inst, max_states=beam.EXACT_STATES * 100) is not None


def test_a_replay_that_disagrees_with_the_oracle_is_an_error(monkeypatch) -> None:
    """The capacitated plan is replayed through the env's own rules; if the oracle's serving rule
    ever disagreed, the solve raises rather than report a wrong number."""
    env = CoverageParallelEnv(radio(1, 3, capacity=1))
    env.reset(seed=2)
    monkeypatch.setattr("uavmulti.oracle.solve.replay", lambda env, plan: (-1, 0))
    with pytest.raises(AssertionError, match="env's"):
        solve_episode(env)


@pytest.mark.parametrize(
    "k, capacity, mobility, los", [(1, 1, None, "mean"), (2, 2, WAYPOINT, "random")]
)
def test_rollout_is_the_lookahead_policy_on_the_instance(k, capacity, mobility, los) -> None:
    """The oracle's capacitated rollout is the lookahead policy's search on the oracle's states:
    the same actions in every slot, and its value as the env scores it."""
    from uavmulti.oracle.rollout import rollout
    from uavmulti.policies import make_policy

    env = CoverageParallelEnv(radio(k, 8, capacity, mobility, los, users=14))
    for seed in range(2):
        for h in (1, 2):
            env.reset(seed=seed)
            plan = rollout(build_instance(env), h)
            assert plan_value(build_instance(env), plan) == replay(env, plan)
            pol = make_policy("lookahead", horizon=h)
            pol.reset(env, seed)
            played = []
            while env.agents:
                acts = pol.act(env, {})
                played.append([acts[a] for a in env.agents])
                env.step(acts)
            assert played == plan


def test_capacity_methods_name_the_plan_that_won_and_the_bound(monkeypatch) -> None:
    """``method`` is "plan/bound": the uncapacitated search's plan where nothing beat it, else
    the beam, rollout or descent that did; the bound "capacity" is the reachability bound,
    itself at most K·T·C."""
    import uavmulti.oracle.solve as solve_mod

    monkeypatch.setattr(solve_mod, "EXACT_STATES", 1)
    plans = {"uncapacitated", "beam", "beam+cd"} | {
        f"rollout{h}{cd}" for h in solve_mod.ROLLOUT_HORIZONS for cd in ("", "+cd")
    }
    env = CoverageParallelEnv(radio(1, 4, 1, None, "mean"))
    seen = set()
    for seed in range(4):
        env.reset(seed=seed)
        sol = solve_episode(env)
        plan, bound = sol.method.split("/")
        assert plan in plans, sol.method
        assert bound in ("capacity", "uncapacitated-sequence-bb", "uncapacitated-milp")
        if bound == "capacity":
            assert sol.upper_bound == trivial_bound(build_instance(env)) <= 1 * 4 * 1
        seen.add(plan)
    assert "uncapacitated" in seen and "beam" in seen
