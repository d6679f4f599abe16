"""The arrival LP solved by column generation: the oracle's bound at city scale.

The arrival LP of :mod:`.lp_bound` (static coverage) is, by Dantzig–Wolfe, an LP over the UAVs'
walks: choose weights ``λ_c ≥ 0`` of walks ``c``, at most as much weight per start as it has
UAVs, and ``0 ≤ y_g ≤ 1`` with ``y_g ≤ Σ_c λ_c · (entries of walk c into R_g)``; maximise
``Σ |g| · y_g``. Its optimum is the arrival LP's (a flow decomposes into walks, and every walk
is a flow).

**Column generation.** The restricted master LP over the walks found so far is solved by HiGHS;
its duals ``μ`` on the coverage rows price new walks, each start's best walk by the dual
function's dynamic programme (:class:`~uavmulti.oracle.lp_bound._Walks`), one programme for all
starts. Every priced ``μ`` gives a proven bound by weak duality, the Lagrangian value
``Σ_g max(|g| − Σ_r μ_rg, 0) + Σ_k (UAV k's best walk value)`` (the same dual function as
:func:`~uavmulti.oracle.lp_bound.lagrangian_bound`); the bound is the floor of the smallest one
met (plus 1e-6). The priced duals are smoothed towards the best ``μ`` so far (Wentges: half
each), which keeps them from jumping between extreme points; after a step that did not raise
the master, the master's own duals are priced (so the steps cannot stall). It stops when the master's value
(at most the LP optimum) and the best bound have the same floor (the LP optimum is then proved
to the integer), when the bound reaches a known plan's users, or after :data:`CG_ITERS` steps:
counted work, so the same bound on every run of one machine.

Measured (``city/corners_4km_k8``, seed 0): the LP optimum is 1,101.9–1,102.0 (10–14 s CPU
on a loaded box), where 300 subgradient steps stopped at 1,124.9 and 2,000 at 1,117.3. The LP's
walks at its optimum oscillate between two neighbouring states (up to 22 entries into one
group): with each walk's coverage capped at once per group, the same walks give 749. Counting
only arrivals whose two previous positions are both outside ``R_g`` (valid: a first arrival
has that) gave 1,099 at four times the cost, so it is not used.
"""

from __future__ import annotations

import math
import time

import numpy as np

from .instance import Instance
from .lp_bound import LPBound, _cover, _floor, _Walks

__all__ = ["CG_ITERS", "colgen_bound"]

#: Column-generation steps at most (each: one restricted master LP and one pricing programme).
CG_ITERS = 400
#: Steps after which :func:`colgen_bound` gives up if it has not gone below a known bound.
_GIVE_UP = 100
#: Weight of the best multipliers so far in the smoothed duals that are priced.
_SMOOTH = 0.5


def colgen_bound(
    inst: Instance, iters: int = CG_ITERS, lower: int = 0, upper: int | None = None
) -> LPBound:
    """The arrival LP's bound by column generation (see the module docstring).

    Static coverage only (otherwise no bound, with the reason). ``lower``: a known plan's users;
    the steps stop once the bound reaches it. ``upper``: a bound already known; the steps stop
    once the master's value shows the LP cannot prove more than one user below it, or when
    :data:`_GIVE_UP` of them have not gone below it.
    """
    t0 = time.perf_counter()
    if inst.moving:
        return LPBound(None, math.nan, 0.0, 0, 0, "coverage changes per slot")
    cv = _cover(inst)
    G = cv.weight.size
    if G == 0:
        return LPBound(0, 0.0, time.perf_counter() - t0, 0, 0, "")
    walks = _Walks(inst, cv)
    rows, w = walks.rows, cv.weight
    starts = sorted(set(inst.start))
    supply = np.array([inst.start.count(s) for s in starts], dtype=np.float64)
    cols: list[np.ndarray] = []  # (rows, G) entries of each walk found
    owner: list[int] = []  # the start (index into ``starts``) of each walk
    mu = mu_best = np.zeros((rows, G))
    best, master = math.inf, 0.0
    for step in range(max(1, iters)):
        if upper is not None and (master > upper - 1 or step == _GIVE_UP and best >= upper):
            break
        found = walks.best_walks(mu)
        f = float(np.maximum(w - mu.sum(axis=0), 0.0).sum())
        f += float(sum(n * found[s][0] for s, n in zip(starts, supply, strict=True)))
        if f < best:
            best, mu_best = f, mu
        if _floor(best, inst) <= max(lower, _floor(master, inst)):
            break
        for i, s in enumerate(starts):
            _, heads, tails = found[s]
            if heads.size:
                cols.append(walks.hits(heads, tails))
                owner.append(i)
        before = master
        if cols:
            solved = _master(w, cols, owner, supply)
            if solved is None:
                break
            master, dual = solved
        else:  # no walk yet: the master covers nobody, and its duals are the weights
            dual = np.tile(w / rows, (rows, 1))
        # a step that did not raise the master priced the smoothed duals in vain: price the
        # master's own duals next (its best walks then raise it, or prove it the LP optimum)
        smooth = _SMOOTH if master > before + 1e-9 or not cols else 0.0
        mu = smooth * mu_best + (1.0 - smooth) * dual
    return LPBound(_floor(best, inst), best, time.perf_counter() - t0, 0, G, "")


def _master(
    w: np.ndarray, cols: list[np.ndarray], owner: list[int], supply: np.ndarray
) -> tuple[float, np.ndarray] | None:
    """The restricted master LP over the walks ``cols`` (HiGHS): its value and the duals
    ``μ`` (rows, G) of its coverage rows; None if HiGHS fails."""
    from scipy.optimize import linprog
    from scipy.sparse import csc_matrix, hstack, identity, vstack

    rows, G = cols[0].shape
    C, n_s = len(cols), supply.size
    ent = np.stack(cols, axis=2)  # (rows, G, C)
    # y_g − Σ_c entries_rgc λ_c ≤ 0 per row r; Σ_{c of start s} λ_c ≤ its UAVs
    cover = [hstack([identity(G), csc_matrix(-ent[r])]) for r in range(rows)]
    budget = csc_matrix((np.ones(C), (owner, np.arange(C))), shape=(n_s, C))
    a_ub = vstack([*cover, hstack([csc_matrix((n_s, G)), budget])], format="csc")
    b_ub = np.r_[np.zeros(rows * G), supply]
    bounds = np.zeros((G + C, 2))
    bounds[:G, 1] = 1.0
    bounds[G:, 1] = np.inf
    res = linprog(np.r_[-w, np.zeros(C)], A_ub=a_ub, b_ub=b_ub, bounds=bounds, method="highs")
    if res.status != 0 or res.fun is None:
        return None
    dual = np.maximum(-np.asarray(res.ineqlin.marginals[: rows * G]), 0.0).reshape(rows, G)
    return float(-res.fun), dual
