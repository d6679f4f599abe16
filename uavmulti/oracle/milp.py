"""The time-expanded MILP (HiGHS through :func:`scipy.optimize.milp`): the number of users only.

Binary positions (UAV states: hover point and level) per slot; one UAV: a node model (one position per slot, each reachable from a
position of the slot before); several UAVs: an integer flow on the move arcs, which decomposes
into K walks. ``y_n ≤ Σ`` (the positions that cover user n), maximise ``Σ y``. Any number of UAVs,
moving users and levels too; no capacity (on the uncapacitated instance its optimum bounds the
capacitated one).

Its LP relaxation is weak (the flow can split into many paths that each hover long): on the
paper-size instances HiGHS did not improve on the trivial bound within 60 s. The solver therefore
runs it by default only on tiny instances (:data:`MILP_MAX_TINY`), with a node limit, where it
proves the optimum in well under a second; under a caller's time limit also up to
:data:`MILP_MAX_VARS` position variables. HiGHS with a node limit and no time limit is
deterministic.
"""

from __future__ import annotations

import math

import numpy as np

from .instance import Instance

__all__ = ["MILP_MAX_TINY", "MILP_MAX_VARS", "MILP_NODES", "milp_size", "milp_solve"]

#: Without a time limit the MILP runs only when (position variables × users) is at most this:
#: HiGHS's root processing is not bounded by a node limit, and measured it took 0.05–18 s on
#: instances of 400–850 position variables and 56–100 users (20 s and unsolved at 1700).
MILP_MAX_TINY = 20_000
#: With a time limit, larger MILPs are skipped: measured, HiGHS did not improve the trivial bound
#: on them in 60 s.
MILP_MAX_VARS = 6000
#: HiGHS branch-and-bound nodes for the MILP (with no time limit HiGHS is deterministic).
MILP_NODES = 2000


def milp_size(inst: Instance) -> int:
    """Position variables of the time-expanded MILP (×5 for the arc model of several UAVs)."""
    dmin = inst.reach_distance()
    n = int(sum(int((dmin <= t).sum()) for t in range(1, inst.slots + 1)))
    return n if inst.n_uavs == 1 else 5 * n


def milp_solve(
    inst: Instance, node_limit: int = MILP_NODES, time_limit: float | None = None
) -> tuple[int, list[list[int]] | None, bool, int]:
    """Time-expanded MILP (primary objective). Returns (upper bound, plan or None, proved, nodes).

    HiGHS stops after ``node_limit`` branch-and-bound nodes, which is deterministic;
    ``time_limit`` (seconds, optional) caps it by the clock too, which is not.
    """
    from scipy.optimize import Bounds, LinearConstraint, milp
    from scipy.sparse import coo_matrix

    if inst.capacity is not None:
        raise ValueError("milp_solve: an instance without a capacity only")

    K, T, P = inst.n_uavs, inst.slots, inst.n_points
    dmin = inst.reach_distance()
    succ = inst.succ
    # distinct moves per point (an out-of-area action duplicates stay)
    moves = [
        sorted({int(q): a for a, q in reversed(list(enumerate(succ[p])))}.items()) for p in range(P)
    ]
    rows: list[int] = []
    cols: list[int] = []
    vals: list[float] = []
    lo: list[float] = []
    hi: list[float] = []
    nvar = 0
    integ: list[int] = []
    ub_var: list[float] = []

    def new_var(is_int: bool, upper: float) -> int:
        nonlocal nvar
        integ.append(1 if is_int else 0)
        ub_var.append(upper)
        nvar += 1
        return nvar - 1

    def add_row(entries: list[tuple[int, float]], low: float, high: float) -> None:
        r = len(lo)
        for c, v in entries:
            rows.append(r)
            cols.append(c)
            vals.append(v)
        lo.append(low)
        hi.append(high)

    # x[t][p]: UAVs at p in slot t (t = 0: the starts, constants)
    x: list[dict[int, int]] = [{}]
    arcs: list[list[tuple[int, int, int]]] = [[]]  # per t: (from p, to q, var)
    if K == 1:
        for t in range(1, T + 1):
            x.append({int(p): new_var(True, 1) for p in np.flatnonzero(dmin <= t)})
            add_row([(v, 1.0) for v in x[t].values()], 1, 1)
            for p, v in x[t].items():
                if t == 1:
                    ok = any(int(q) == inst.start[0] for q in succ[p])
                    if not ok:
                        add_row([(v, 1.0)], 0, 0)
                    continue
                preds = [x[t - 1][q] for q in {int(q) for q in succ[p]} if q in x[t - 1]]
                add_row([(v, 1.0)] + [(u, -1.0) for u in preds], -np.inf, 0)
    else:
        counts = np.bincount(inst.start, minlength=P)
        prev = {int(p): None for p in np.flatnonzero(counts)}
        for t in range(1, T + 1):
            arcs_t = []
            inflow: dict[int, list[int]] = {}
            for p in prev:
                out = []
                for q, _a in moves[p]:
                    v = new_var(True, K)
                    arcs_t.append((p, q, v))
                    out.append(v)
                    inflow.setdefault(q, []).append(v)
                if t == 1:
                    add_row([(v, 1.0) for v in out], counts[p], counts[p])
                else:
                    add_row([(v, 1.0) for v in out] + [(prev[p], -1.0)], 0, 0)  # type: ignore[list-item]
            arcs.append(arcs_t)
            xt = {}
            for q, ins in inflow.items():
                v = new_var(False, K)
                add_row([(v, 1.0)] + [(u, -1.0) for u in ins], 0, 0)
                xt[q] = v
            x.append(xt)
            prev = xt  # type: ignore[assignment]
    # coverage
    cover_terms: dict[int, list[int]] = {}
    if inst.moving:
        for t in range(1, T + 1):
            rowc = inst.cov_int[t]
            for p, v in x[t].items():
                b = rowc[p]
                while b:
                    low = b & -b
                    cover_terms.setdefault(low.bit_length() - 1, []).append(v)
                    b ^= low
    else:
        rowc = inst.cov_int[0]
        visits: dict[int, list[int]] = {}
        for t in range(1, T + 1):
            for p, v in x[t].items():
                if rowc[p]:
                    visits.setdefault(p, []).append(v)
        for p, vs in visits.items():
            vp = new_var(False, 1)
            add_row([(vp, 1.0)] + [(u, -1.0) for u in vs], -np.inf, 0)
            b = rowc[p]
            while b:
                low = b & -b
                cover_terms.setdefault(low.bit_length() - 1, []).append(vp)
                b ^= low
    ys = []
    for _n, vs in sorted(cover_terms.items()):
        y = new_var(False, 1)
        ys.append(y)
        add_row([(y, 1.0)] + [(u, -1.0) for u in vs], -np.inf, 0)
    c = np.zeros(nvar)
    c[ys] = -1.0
    a_mat = coo_matrix((vals, (rows, cols)), shape=(len(lo), nvar)).tocsr()
    options: dict[str, float | int | bool] = {
        "node_limit": int(node_limit),
        "disp": False,
        "mip_rel_gap": 1e-6,
    }
    if time_limit is not None:
        options["time_limit"] = max(0.1, float(time_limit))
    res = milp(
        c,
        constraints=LinearConstraint(a_mat, np.array(lo), np.array(hi)),
        integrality=np.array(integ),
        bounds=Bounds(0, np.array(ub_var)),
        options=options,
    )
    n_nodes = int(getattr(res, "mip_node_count", 0) or 0)
    dual = getattr(res, "mip_dual_bound", None)
    if res.status == 0 and res.x is not None:
        ub = int(round(-res.fun))
        proved = True
    else:
        proved = False
        ub = int(math.floor(-dual + 1e-6)) if dual is not None and np.isfinite(dual) else len(ys)
    plan = None
    if res.x is not None:
        xv = np.rint(res.x).astype(np.int64)
        try:
            plan = _flow_plan(inst, x, arcs, xv)
        except (KeyError, StopIteration):  # a solution off by the solver's tolerances: no plan
            plan = None
    return min(ub, len(ys)), plan, proved, n_nodes


def _flow_plan(
    inst: Instance, x: list[dict[int, int]], arcs: list[list[tuple[int, int, int]]], xv: np.ndarray
) -> list[list[int]]:
    """Actions of the K walks in a MILP solution."""
    K, T = inst.n_uavs, inst.slots
    lut = [
        {int(q): a for a, q in reversed(list(enumerate(inst.succ[p])))}
        for p in range(inst.n_points)
    ]
    plan = [[0] * K for _ in range(T)]
    if K == 1:
        cur = inst.start[0]
        for t in range(1, T + 1):
            nxt = next(p for p, v in x[t].items() if xv[v] == 1)
            plan[t - 1][0] = lut[cur][nxt]
            cur = nxt
        return plan
    pos = list(inst.start)
    for t in range(1, T + 1):
        flow: dict[int, list[list[int]]] = {}
        for p, q, v in arcs[t]:
            if xv[v] > 0:
                flow.setdefault(p, []).append([q, int(xv[v])])
        for k in range(K):
            f = flow[pos[k]]
            q = next(e for e in f if e[1] > 0)
            q[1] -= 1
            plan[t - 1][k] = lut[pos[k]][q[0]]
            pos[k] = q[0]
    return plan
