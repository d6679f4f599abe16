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
from collections.abc import Iterator
from typing import Any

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


class _Program:
    """A MILP being written: variables (integrality, upper bound; lower bound 0) and sparse rows
    ``low ≤ Σ coef · var ≤ high``, in the order they are added."""

    def __init__(self) -> None:
        self.rows: list[int] = []
        self.cols: list[int] = []
        self.vals: list[float] = []
        self.lo: list[float] = []
        self.hi: list[float] = []
        self.integ: list[int] = []
        self.ub_var: list[float] = []

    @property
    def nvar(self) -> int:
        return len(self.integ)

    def new_var(self, is_int: bool, upper: float) -> int:
        self.integ.append(1 if is_int else 0)
        self.ub_var.append(upper)
        return self.nvar - 1

    def add_row(self, entries: list[tuple[int, float]], low: float, high: float) -> None:
        r = len(self.lo)
        for c, v in entries:
            self.rows.append(r)
            self.cols.append(c)
            self.vals.append(v)
        self.lo.append(low)
        self.hi.append(high)


def _node_model(inst: Instance, m: _Program) -> list[dict[int, int]]:
    """One UAV: a binary position per slot, each reachable from a position of the slot before;
    ``x[t][p]`` (t = 0: the start, no variables)."""
    dmin = inst.reach_distance()
    succ = inst.succ
    x: list[dict[int, int]] = [{}]
    for t in range(1, inst.slots + 1):
        x.append({int(p): m.new_var(True, 1) for p in np.flatnonzero(dmin <= t)})
        m.add_row([(v, 1.0) for v in x[t].values()], 1, 1)
        for p, v in x[t].items():
            if t == 1:
                ok = any(int(q) == inst.start[0] for q in succ[p])
                if not ok:
                    m.add_row([(v, 1.0)], 0, 0)
                continue
            preds = [x[t - 1][q] for q in {int(q) for q in succ[p]} if q in x[t - 1]]
            m.add_row([(v, 1.0)] + [(u, -1.0) for u in preds], -np.inf, 0)
    return x


def _flow_model(
    inst: Instance, m: _Program
) -> tuple[list[dict[int, int]], list[list[tuple[int, int, int]]]]:
    """Several UAVs: an integer flow on the move arcs from the starts; ``x[t][q]`` the UAVs at
    q in slot t and ``arcs[t]`` its (from p, to q, var) arcs (t = 0: none)."""
    K, P = inst.n_uavs, inst.n_points
    succ = inst.succ
    # distinct moves per point (an out-of-area action duplicates stay)
    moves = [
        sorted({int(q): a for a, q in reversed(list(enumerate(succ[p])))}.items()) for p in range(P)
    ]
    x: list[dict[int, int]] = [{}]
    arcs: list[list[tuple[int, int, int]]] = [[]]
    counts = np.bincount(inst.start, minlength=P)
    prev = {int(p): None for p in np.flatnonzero(counts)}
    for t in range(1, inst.slots + 1):
        arcs_t = []
        inflow: dict[int, list[int]] = {}
        for p in prev:
            out = []
            for q, _a in moves[p]:
                v = m.new_var(True, K)
                arcs_t.append((p, q, v))
                out.append(v)
                inflow.setdefault(q, []).append(v)
            if t == 1:
                m.add_row([(v, 1.0) for v in out], counts[p], counts[p])
            else:
                m.add_row([(v, 1.0) for v in out] + [(prev[p], -1.0)], 0, 0)  # type: ignore[list-item]
        arcs.append(arcs_t)
        xt = {}
        for q, ins in inflow.items():
            v = m.new_var(False, K)
            m.add_row([(v, 1.0)] + [(u, -1.0) for u in ins], 0, 0)
            xt[q] = v
        x.append(xt)
        prev = xt  # type: ignore[assignment]
    return x, arcs


def _users_of(bits: int) -> Iterator[int]:
    """The user indices of a coverage bit mask, lowest first."""
    while bits:
        low = bits & -bits
        yield low.bit_length() - 1
        bits ^= low


def _coverage(inst: Instance, m: _Program, x: list[dict[int, int]]) -> list[int]:
    """``y_n ≤ Σ`` (the positions that cover user n; fixed users: the points ever visited);
    the ``y`` variables, by user."""
    cover_terms: dict[int, list[int]] = {}
    if inst.moving:
        for t in range(1, inst.slots + 1):
            rowc = inst.cov_int[t]
            for p, v in x[t].items():
                for n in _users_of(rowc[p]):
                    cover_terms.setdefault(n, []).append(v)
    else:
        rowc = inst.cov_int[0]
        visits: dict[int, list[int]] = {}
        for t in range(1, inst.slots + 1):
            for p, v in x[t].items():
                if rowc[p]:
                    visits.setdefault(p, []).append(v)
        for p, vs in visits.items():
            vp = m.new_var(False, 1)
            m.add_row([(vp, 1.0)] + [(u, -1.0) for u in vs], -np.inf, 0)
            for n in _users_of(rowc[p]):
                cover_terms.setdefault(n, []).append(vp)
    ys = []
    for _n, vs in sorted(cover_terms.items()):
        y = m.new_var(False, 1)
        ys.append(y)
        m.add_row([(y, 1.0)] + [(u, -1.0) for u in vs], -np.inf, 0)
    return ys


def _highs(m: _Program, ys: list[int], node_limit: int, time_limit: float | None) -> Any:
    """HiGHS on ``max Σ y`` (scipy's ``milp`` result)."""
    from scipy.optimize import Bounds, LinearConstraint, milp
    from scipy.sparse import coo_matrix

    c = np.zeros(m.nvar)
    c[ys] = -1.0
    a_mat = coo_matrix((m.vals, (m.rows, m.cols)), shape=(len(m.lo), m.nvar)).tocsr()
    options: dict[str, float | int | bool] = {
        "node_limit": int(node_limit),
        "disp": False,
        "mip_rel_gap": 1e-6,
    }
    if time_limit is not None:
        options["time_limit"] = max(0.1, float(time_limit))
    return milp(
        c,
        constraints=LinearConstraint(a_mat, np.array(m.lo), np.array(m.hi)),
        integrality=np.array(m.integ),
        bounds=Bounds(0, np.array(m.ub_var)),
        options=options,
    )


def milp_solve(
    inst: Instance, node_limit: int = MILP_NODES, time_limit: float | None = None
) -> tuple[int, list[list[int]] | None, bool, int]:
    """Time-expanded MILP (primary objective). Returns (upper bound, plan or None, proved, nodes).

    HiGHS stops after ``node_limit`` branch-and-bound nodes, which is deterministic;
    ``time_limit`` (seconds, optional) caps it by the clock too, which is not.
    """
    if inst.capacity is not None:
        raise ValueError("milp_solve: an instance without a capacity only")
    m = _Program()
    if inst.n_uavs == 1:
        x, arcs = _node_model(inst, m), [[]]
    else:
        x, arcs = _flow_model(inst, m)
    ys = _coverage(inst, m, x)
    res = _highs(m, ys, node_limit, time_limit)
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
