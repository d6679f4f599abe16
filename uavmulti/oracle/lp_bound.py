"""The arrival LP: a proven upper bound on the users of K UAVs that scales to city episodes.

The LP relaxation of a time-expanded flow of the K UAVs over their states (hover point and level,
:mod:`.instance`, with the env's moves). Its optimum bounds the distinct users of every
trajectory of the K UAVs; unlike the reachability bound it charges the travel: a UAV that goes
far has fewer slots left to cover anyone there.

**Static coverage** (stationary users, no random line of sight): a user is covered iff some UAV
is, in some slot ``t ≥ 1``, at a state covering it; when does not matter. So a trajectory can be
read as its walk of *moves* (stays dropped: staying covers nobody new) followed by an early end,
and the model is

* layer 0: the starts, with their UAV counts; arcs from layer ``t − 1`` to ``t`` are the moves
  that change the state (and, into layer 1 only, staying at the start: the start covers its
  users from slot 1 on); a node's outflow is at most its inflow (a UAV may stop);
* for each group ``g`` of users with the same covering states ``R_g`` (weighted by its size):
  ``y_g ≤ 1`` and ``y_g ≤`` the flow on the arcs that *enter* ``R_g``, from a state outside it
  (every layer-1 arc enters: the start covers nobody in slot 0); maximise ``Σ |g| · y_g``.

Every trajectory is a feasible integer point (a walk that covers g enters ``R_g`` at least
once), so the LP optimum is an upper bound. Counting entries rather than presence is what keeps
it meaningful: a sliver of a UAV dwelling on a state, or moving between states that all cover g,
enters ``R_g`` once, so it covers that sliver of g, not all of it. (Entries into the
neighbourhoods of ``R_g`` within r moves, :data:`RADII`, are valid rows too; measured, they
hardly tighten it.) What the LP cannot see is that a UAV is indivisible and covers a user once:
a twentieth of a UAV oscillating between two states enters the same groups twenty times.

**Coverage that changes per slot** (moving users, tracks, random line of sight): the same flow
with stay arcs and one node per (state, slot), and ``y_g ≤ Σ x[s, t]`` over the (state, slot)
pairs covering the group (presence: sound, but weaker).

**Capacity**: the users a UAV serves are a subset of those it covers, so the LP of the coverage
bounds the capacitated users too (the solver also caps by ``K·T·C``: the reachability bound).

**Solvers.** :func:`lp_relaxation` writes the LP and solves it with HiGHS
(:func:`scipy.optimize.linprog`), dropping nodes a UAV cannot reach by their slot or from which
no covering state can be reached in the slots left; at city scale it takes minutes (no optimum
in 100 s on 570,000 arcs). :func:`lagrangian_bound` minimises the LP's dual function, in which
each UAV's best walk is a dynamic programme over the slots, by subgradient steps; every value of
it is a bound (weak duality) and its minimum is the LP optimum. At scale the oracle solves the
LP by column generation over those walks instead (:mod:`.colgen`). A bound is the floor of the
value plus 1e-6 (a tolerance against rounding downwards).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from .instance import Instance

if TYPE_CHECKING:
    from scipy.sparse import csr_matrix

__all__ = ["LAGRANGE_ITERS", "LP_MAX_ARCS", "LPBound", "lagrangian_bound", "lp_relaxation"]

#: The largest LP (flow arcs) :func:`lp_relaxation` builds; larger instances get no LP bound.
LP_MAX_ARCS = 8_000_000
#: Subgradient steps of :func:`lagrangian_bound`.
LAGRANGE_ITERS = 300
#: Radii (moves) of the neighbourhoods of each group's covering states whose entries the static
#: model counts (one row per radius: each is a valid relaxation; together the tightest of them).
RADII = (0,)
#: Steps after which :func:`lagrangian_bound` gives up if it has not beaten a known bound.
_GIVE_UP = 60
#: Steps without a better bound after which the step factor halves.
_STALL = 10
#: Tolerance of the floor of a bound (against rounding downwards).
_EPS = 1e-6


@dataclass
class LPBound:
    """The arrival LP's result: ``bound`` (None: no bound, see ``reason``) and its cost."""

    bound: int | None
    value: float  # the LP optimum (NaN when not solved)
    seconds: float  # building and solving
    arcs: int  # flow variables
    groups: int  # coverage rows (user groups)
    reason: str  # "" when solved; else why there is no bound


def _moves(inst: Instance, keep_stay: bool) -> np.ndarray:
    """(S, A') distinct targets of each state's actions, -1 padded; the stay excluded unless
    ``keep_stay`` (an out-of-area action duplicates the stay and is dropped with it)."""
    succ = inst.succ
    s = np.arange(succ.shape[0])[:, None]
    tg = np.sort(succ, axis=1)
    dup = np.zeros_like(tg, dtype=bool)
    dup[:, 1:] = tg[:, 1:] == tg[:, :-1]
    if not keep_stay:
        dup |= tg == s
    return np.where(dup, -1, tg)


def _bits_matrix(bits: list[int], n_users: int) -> np.ndarray:
    """(len(bits), n_users) bool of a list of coverage bitsets."""
    nb = max(1, -(-n_users // 8))
    raw = np.frombuffer(b"".join(b.to_bytes(nb, "little") for b in bits), dtype=np.uint8)
    return np.unpackbits(raw.reshape(len(bits), nb), axis=1, count=n_users, bitorder="little")


def _groups(cols: np.ndarray, users: np.ndarray) -> tuple[list[np.ndarray], np.ndarray]:
    """Users grouped by identical covering sets: ``(cover, weight)`` where ``cover[g]`` are the
    columns covering group g. ``cols``/``users`` list the (column, user) covering pairs."""
    order = np.lexsort((cols, users))
    cols, users = cols[order], users[order]
    cut = np.flatnonzero(np.diff(users)) + 1
    per_user = np.split(cols, cut)
    index: dict[bytes, int] = {}
    cover: list[np.ndarray] = []
    weight: list[int] = []
    for c in per_user:
        g = index.setdefault(c.tobytes(), len(cover))
        if g == len(cover):
            cover.append(c)
            weight.append(0)
        weight[g] += 1
    return cover, np.array(weight, dtype=np.float64)


def _dist_to(inst: Instance, targets: np.ndarray) -> np.ndarray:
    """(S,) fewest actions from each state to the nearest of ``targets`` (inf if none)."""
    out = np.full(inst.n_points, np.inf)
    for lo in range(0, targets.size, 256):
        blk = targets[lo : lo + 256]
        d = np.abs(inst.points[:, None, :] - inst.points[blk][None, :, :]).sum(axis=2) // 2
        if inst.levels is not None:
            d = d + np.abs(inst.levels[:, None] - inst.levels[blk][None, :])
        out = np.minimum(out, d.min(axis=1))
    return out


@dataclass
class _Cover:
    """Who the LP's coverage columns cover: static coverage, a column per reachable covering
    state (``slot`` None); else one per reachable covering (state, slot) pair."""

    state: np.ndarray  # (C,) state of each column
    slot: np.ndarray | None  # (C,) slot of each column (per-slot coverage only)
    groups: csr_matrix  # (G, C) 1 where the column covers the group
    weight: np.ndarray  # (G,) users per group


def _cover(inst: Instance) -> _Cover:
    """The coverage columns and the user groups (users with identical covering columns)."""
    from scipy.sparse import csr_matrix

    T = inst.slots
    dstart = inst.reach_distance()
    if not inst.moving:
        cov = _bits_matrix(inst.cov_int[0], inst.n_users)
        cov[dstart > T] = 0
        state = np.flatnonzero(cov.any(axis=1))
        slot = None
        cu = [np.nonzero(cov[state])]
    else:
        states, slots, cu = [], [], []
        n = 0
        for t in range(1, T + 1):
            cov = _bits_matrix(inst.cov_int[t], inst.n_users)
            cov[dstart > t] = 0
            st = np.flatnonzero(cov.any(axis=1))
            c, u = np.nonzero(cov[st])
            cu.append((c + n, u))
            states.append(st)
            slots.append(np.full(st.size, t, dtype=np.int64))
            n += st.size
        state = np.concatenate(states)
        slot = np.concatenate(slots)
    cols = np.concatenate([c for c, _ in cu])
    users = np.concatenate([u for _, u in cu])
    if cols.size == 0:
        return _Cover(state, slot, csr_matrix((0, state.size)), np.zeros(0))
    cover, weight = _groups(cols, users)
    lens = np.array([c.size for c in cover])
    mat = csr_matrix(
        (np.ones(int(lens.sum())), (np.repeat(np.arange(len(cover)), lens), np.concatenate(cover))),
        shape=(len(cover), state.size),
    )
    return _Cover(state, slot, mat, weight)


def lp_relaxation(inst: Instance, max_arcs: int = LP_MAX_ARCS) -> LPBound:
    """The LP solved exactly by HiGHS (small instances: at city scale it takes minutes)."""
    from scipy.sparse import csr_matrix

    t0 = time.perf_counter()
    T, S = inst.slots, inst.n_points
    static = not inst.moving
    dstart = inst.reach_distance()
    cv = _cover(inst)
    if cv.weight.size == 0:
        return LPBound(0, 0.0, time.perf_counter() - t0, 0, 0, "")
    # alive[t]: states kept in layer t (reachable by t, and a covering state is reachable after)
    alive = np.zeros((T + 1, S), dtype=bool)
    last = np.full(S, -np.inf)  # the latest slot from which a covering column is reachable
    for t in range(T, 0, -1):
        if static and t == T:
            last = T - _dist_to(inst, cv.state)
        elif not static:
            here = cv.state[cv.slot == t]
            if here.size:
                last = np.maximum(last, t - _dist_to(inst, here))
        alive[t] = (dstart <= t) & (last >= t)
    moves = _moves(inst, keep_stay=not static)
    counts = np.bincount(inst.start, minlength=S)
    ids = np.full((T + 1, S), -1, dtype=np.int64)
    starts = np.flatnonzero(counts)
    ids[0, starts] = np.arange(starts.size)
    n_nodes = starts.size
    for t in range(1, T + 1):
        k = np.flatnonzero(alive[t])
        ids[t, k] = n_nodes + np.arange(k.size)
        n_nodes += k.size
    col_id = np.full((T + 1, S) if not static else (1, S), -1, dtype=np.int64)
    if static:
        col_id[0, cv.state] = np.arange(cv.state.size)
    else:
        col_id[cv.slot, cv.state] = np.arange(cv.state.size)
    tails, heads, arc_cols, tail_states, head_states = [], [], [], [], []
    n_arcs = 0
    for t in range(1, T + 1):
        src = starts if t == 1 else np.flatnonzero(alive[t - 1])
        tgt = moves[src]
        if t == 1 and static:  # staying at the start covers it from slot 1
            tgt = np.concatenate([tgt, src[:, None]], axis=1)
        p = np.repeat(src, tgt.shape[1])
        q = tgt.reshape(-1)
        ok = q >= 0
        p, q = p[ok], q[ok]
        ok = alive[t, q]
        p, q = p[ok], q[ok]
        tails.append(ids[t - 1, p])
        heads.append(ids[t, q])
        arc_cols.append(col_id[0 if static else t, q])
        tail_states.append(np.full(p.size, S) if t == 1 else p)  # S: the start, fresh
        head_states.append(q)
        n_arcs += q.size
        if n_arcs > max_arcs:
            why = f"the LP has over {max_arcs} arcs"
            return LPBound(None, math.nan, time.perf_counter() - t0, n_arcs, 0, why)
    tail, head = np.concatenate(tails), np.concatenate(heads)
    if static:  # a group is hit by the arcs that enter its covering states from outside them
        hs, ts = np.concatenate(head_states), np.concatenate(tail_states)
        hits = [_entries(ball, hs, ts).T.tocsr() for ball in _balls(inst, cv)]
    else:  # a group is hit by the nodes (state, slot) that cover it
        arc_col = np.concatenate(arc_cols)
        ok = np.flatnonzero(arc_col >= 0)
        link = csr_matrix((np.ones(ok.size), (arc_col[ok], ok)), shape=(cv.state.size, tail.size))
        hits = [(cv.groups @ link).tocsr()]
    return _solve(inst, n_nodes, tail, head, counts[starts], hits, cv.weight, t0)


def _balls(inst: Instance, cv: _Cover, radii: tuple[int, ...] = RADII) -> list[csr_matrix]:
    """Static coverage, per radius r of ``radii``: (S + 1, G) 1 where a state is within r
    moves of a state covering the group (row S, the start's "nowhere": none)."""
    from scipy.sparse import csr_matrix

    S = inst.n_points
    coo = cv.groups.T.tocoo()
    ball = csr_matrix((np.ones(coo.nnz), (cv.state[coo.row], coo.col)), shape=(S, cv.weight.size))
    rows = np.repeat(np.arange(S), inst.n_actions)
    adj = csr_matrix((np.ones(rows.size), (rows, inst.succ.reshape(-1))), shape=(S, S))
    out, r = [], 0
    for radius in radii:
        while r < radius:
            ball = (adj @ ball).astype(bool).astype(np.float64).tocsr()
            r += 1
        padded = (ball.data, ball.indices, np.r_[ball.indptr, ball.nnz])  # row S: empty
        out.append(csr_matrix(padded, shape=(S + 1, cv.weight.size)))
    return out


def _entries(ball: csr_matrix, heads: np.ndarray, tails: np.ndarray) -> csr_matrix:
    """(arcs, G) 1 where the arc tail → head enters the group's neighbourhood ``ball``."""
    into = ball[heads]
    return (into - into.multiply(ball[tails])).tocsr()


def _solve(
    inst: Instance,
    n_nodes: int,
    tail: np.ndarray,
    head: np.ndarray,
    supply: np.ndarray,
    hits: list[csr_matrix],
    weight: np.ndarray,
    t0: float,
) -> LPBound:
    """Write the LP (variables: arcs, then groups) and solve it with HiGHS; each of ``hits``
    (G, arcs) says which arcs count towards covering which group (a row per group each)."""
    from scipy.optimize import linprog
    from scipy.sparse import coo_matrix, hstack, vstack

    E, G = tail.size, weight.size
    ar = np.arange(E)
    # flow rows: out(v) − in(v) ≤ 0, and out(start) ≤ its UAVs
    flow = coo_matrix(
        (np.r_[np.ones(E), -np.ones(E)], (np.r_[tail, head], np.r_[ar, ar])), shape=(n_nodes, E)
    )
    b_flow = np.zeros(n_nodes)
    b_flow[: supply.size] = supply
    # group rows: y_g − Σ (arcs hitting g) ≤ 0
    grp_y = coo_matrix((np.ones(G), (np.arange(G), np.arange(G))))
    a_ub = vstack(
        [hstack([flow, coo_matrix((n_nodes, G))])] + [hstack([-h, grp_y]) for h in hits],
        format="csc",
    )
    b_ub = np.r_[b_flow, np.zeros(G * len(hits))]
    c = np.r_[np.zeros(E), -weight]
    bounds = np.zeros((E + G, 2))
    bounds[:, 1] = np.inf
    bounds[E:, 1] = 1.0
    res = linprog(c, A_ub=a_ub, b_ub=b_ub, bounds=bounds, method="highs")
    secs = time.perf_counter() - t0
    if res.status != 0 or res.fun is None:
        return LPBound(None, math.nan, secs, E, G, f"HiGHS: {res.message}")
    value = float(-res.fun)
    return LPBound(_floor(value, inst), value, secs, E, G, "")


def _floor(value: float, inst: Instance) -> int:
    """The integer bound of an LP or dual value (a tolerance against rounding downwards)."""
    return min(int(math.floor(value + _EPS)), inst.n_users)


class _Walks:
    """The flow part of the dual function: the K UAVs' best walks for group values ``mu``.

    Static coverage: a walk (moves only, stopping when it likes) collects ``mu_g`` on every move
    that enters a covering state of g from a state that does not cover g (the first position,
    in slot 1, enters from nowhere). Per-slot coverage: it collects, in every slot, the groups
    its (state, slot) covers (stays included). Repeats count each time; the best walk of each UAV
    is a dynamic programme over the slots, backwards.
    """

    def __init__(self, inst: Instance, cv: _Cover) -> None:
        self.inst, self.cv = inst, cv
        self.static = not inst.moving
        S = inst.n_points
        moves = _moves(inst, keep_stay=not self.static)
        self.pad = np.where(moves < 0, S, moves)  # S: stop here (value 0)
        self.first = {s0: np.unique(inst.succ[s0]) for s0 in set(inst.start)}
        if self.static:
            self.balls = _balls(inst, cv)  # per radius (S + 1, G)
            # per radius and move, (S, G): the groups whose ball holds both ends (not entered)
            self.both = [
                [b[:S].multiply(b[self.pad[:, j]]).tocsr() for j in range(self.pad.shape[1])]
                for b in self.balls
            ]
        else:
            self.flat = cv.slot * S + cv.state

    @property
    def rows(self) -> int:
        """Rows per group: one per radius (static), one (per-slot)."""
        return len(self.balls) if self.static else 1

    def __call__(self, mu: np.ndarray) -> tuple[float, np.ndarray]:
        """(total value of the K best walks, (rows, G) how often they hit each group's rows)
        for multipliers ``mu`` (rows, G)."""
        return self._static(mu) if self.static else self._per_slot(mu)

    def _static(self, mu: np.ndarray) -> tuple[float, np.ndarray]:
        walks = self.best_walks(mu)
        total = 0.0
        for s0 in self.inst.start:
            total += walks[s0][0]
        hs = np.concatenate([walks[s0][1] for s0 in self.inst.start])
        ts = np.concatenate([walks[s0][2] for s0 in self.inst.start])
        return total, (self.hits(hs, ts) if hs.size else np.zeros(mu.shape))

    def best_walks(self, mu: np.ndarray) -> dict[int, tuple[float, np.ndarray, np.ndarray]]:
        """Static coverage: per start, (the value of its best walk, the walk's moves as arrays
        of heads and tails; value 0 and no moves where no walk is worth anything)."""
        inst, pad = self.inst, self.pad
        T, S = inst.slots, inst.n_points
        pi = sum(b @ m for b, m in zip(self.balls, mu, strict=True))  # (S + 1,)
        pi[S] = 0.0
        gain = pi[pad] - np.stack(
            [
                sum(both[j] @ m for both, m in zip(self.both, mu, strict=True))
                for j in range(pad.shape[1])
            ],
            axis=1,
        )  # (S, A') per move
        gain[pad == S] = 0.0
        ar = np.arange(S)
        nxt = np.full((T + 1, S), -1, dtype=np.int64)
        w = np.zeros(S + 1)  # value of the moves after layer t, from each state
        for t in range(T - 1, 0, -1):
            cand = gain + w[pad]
            j = np.argmax(cand, axis=1)
            best = cand[ar, j]
            nxt[t] = np.where(best > 0, pad[ar, j], -1)
            w[:S] = np.maximum(best, 0.0)
        out: dict[int, tuple[float, np.ndarray, np.ndarray]] = {}
        for s0, opts in self.first.items():
            v = pi[opts] + w[opts]
            i = int(np.argmax(v))
            walk: list[int] = [S]  # S: nowhere, then the positions in slots 1, 2, ...
            q = int(opts[i]) if v[i] > 0 else -1
            for t in range(1, T + 1):
                if q < 0:
                    break
                walk.append(q)
                q = int(nxt[t, q]) if t < T else -1
            path = np.array(walk, dtype=np.int64)
            out[s0] = (float(v[i]) if v[i] > 0 else 0.0, path[1:], path[:-1])
        return out

    def hits(self, heads: np.ndarray, tails: np.ndarray) -> np.ndarray:
        """(rows, G) how often the moves ``tails → heads`` enter each group's rows (static)."""
        return np.stack(
            [np.asarray(_entries(b, heads, tails).sum(axis=0)).ravel() for b in self.balls]
        )

    def _per_slot(self, mu: np.ndarray) -> tuple[float, np.ndarray]:
        inst, cv = self.inst, self.cv
        T, S = inst.slots, inst.n_points
        pi = cv.groups.T @ mu[0]  # (C,) per (state, slot) column
        vals = np.bincount(self.flat, weights=pi, minlength=(T + 1) * S).reshape(T + 1, S)
        ar = np.arange(S)
        nxt = np.full((T + 1, S), -1, dtype=np.int64)
        v = vals[T].copy()
        ext = np.zeros(S + 1)
        for t in range(T - 1, 0, -1):
            ext[:S] = v
            cand = ext[self.pad]
            j = np.argmax(cand, axis=1)
            best = cand[ar, j]
            nxt[t] = np.where(best > 0, self.pad[ar, j], -1)
            v = vals[t] + np.maximum(best, 0.0)
        total = 0.0
        visits = np.zeros((T + 1) * S, dtype=np.int64)
        for s0 in inst.start:
            opts = self.first[s0]
            q = int(opts[int(np.argmax(v[opts]))])
            if not v[q] > 0:
                continue
            total += float(v[q])
            for t in range(1, T + 1):
                visits[t * S + q] += 1
                q = int(nxt[t, q]) if t < T else -1
                if q < 0:
                    break
        return total, (cv.groups @ visits[self.flat].astype(np.float64))[None, :]


def lagrangian_bound(
    inst: Instance, iters: int = LAGRANGE_ITERS, lower: int = 0, upper: int | None = None
) -> LPBound:
    """The LP's dual function minimised by projected subgradient steps (Polyak's step towards
    ``lower``, a known plan's users, with a halving factor): every iterate is a proven bound.

    With multipliers ``0 ≤ μ_g ≤ |g|`` on the rows ``y_g ≤ Σ cols``, the dual function
    ``Σ_g (|g| − μ_g) + Σ_k (best walk of UAV k for column values π = Gᵀμ)`` is at least the LP
    optimum (weak duality), hence at least the users of every trajectory; its minimum equals the
    LP optimum. The bound is the floor of the smallest value met in ``iters`` steps (counted
    work: the same bound on every run of one machine). ``upper``: a bound already known; the
    steps stop early when :data:`_GIVE_UP` of them have not gone below it.
    """
    t0 = time.perf_counter()
    cv = _cover(inst)
    G = cv.weight.size
    if G == 0:
        return LPBound(0, 0.0, time.perf_counter() - t0, 0, 0, "")
    walks = _Walks(inst, cv)
    w = cv.weight
    mu = np.zeros((walks.rows, G))
    best = math.inf
    lam, stall = 1.0, 0
    for step_no in range(max(1, iters)):
        if upper is not None and step_no == _GIVE_UP and _floor(best, inst) >= upper:
            break
        flow, hits = walks(mu)
        left = w - mu.sum(axis=0)
        f = float(np.maximum(left, 0.0).sum()) + flow
        if f < best - 1e-9:
            best, stall = f, 0
        else:
            stall += 1
            if stall >= _STALL:
                lam, stall = lam / 2, 0
        d = hits - (left > 0)  # a subgradient of f at mu
        d[(mu <= 0) & (d > 0)] = 0.0  # projected on mu ≥ 0
        nd = float((d * d).sum())
        if nd == 0 or best <= lower:
            break
        step = lam * max(f - lower, 1e-3) / nd
        mu = np.maximum(mu - step * d, 0.0)
    return LPBound(_floor(best, inst), best, time.perf_counter() - t0, 0, G, "")
