"""Visit-sequence branch and bound: the exact search for one UAV and static coverage.

Depth-first over sequences of useful states (hover point and level, :mod:`.instance`: states that
cover someone and are reachable), travel between them by shortest paths (planar moves plus level
changes). It is exact: the useful first visits of any trajectory form such a sequence, and the
sequence reaches each of them no later. Without a capacity only (a state's gain is the set of
users it covers); on the uncapacitated instance its optimum bounds the capacitated one. Bounds: the
users of the points reachable in the remaining slots, and the sum of the r largest point gains
for r remaining slots; for the delay, the earliest possible arrival of each user still needed.
(point, covered) states dominated in (arrival slot, Σ delay) are cut.

The solver runs it first for more users only (a finished run proves the number of users), then
lexicographically for the delay (a finished run proves the delay minimal too). Work is bounded
by counted nodes.
"""

from __future__ import annotations

from .clock import NO_CLOCK, Clock
from .instance import Instance

__all__ = ["BB_NODES", "DELAY_BB_NODES", "sequence_search"]

#: Nodes of the visit-sequence branch and bound for the number of users (first phase).
BB_NODES = 50_000
#: Nodes of the lexicographic branch and bound for the delay (second phase).
DELAY_BB_NODES = 40_000


class _OutOfWork(Exception):
    """The node budget (or the optional clock) of the branch and bound ran out."""


def sequence_search(
    inst: Instance,
    incumbent: tuple[int, int],
    node_limit: int = BB_NODES,
    primary_only: bool = False,
    max_memo: int = 2_000_000,
    clock: Clock = NO_CLOCK,
) -> tuple[tuple[int, int], list[int] | None, bool, int]:
    """Exact lexicographic (users, −Σ delay) search for one UAV and stationary users.

    ``incumbent`` = (users, Σ delay) of a known plan. Returns the best value, its visit
    sequence (None if nothing beat the incumbent), whether the search finished within
    ``node_limit`` nodes (then the value is optimal for both objectives) and the nodes expanded.
    ``primary_only``: look only for more users than the incumbent (a finished search then proves
    the incumbent's number of users optimal). ``clock``: an optional extra wall-clock cap.
    """
    if inst.n_uavs != 1 or inst.moving or inst.capacity is not None:
        raise ValueError("sequence_search: one UAV, static coverage and no capacity only")
    T = inst.slots
    s = inst.start[0]
    row = inst.cov_int[0]
    d0 = inst.dist_from(s)
    useful = [p for p in range(inst.n_points) if row[p] and d0[p] <= T]
    m = len(useful)
    cov = [row[p] for p in useful]
    dmat = inst.distances(useful)
    dstart = [max(1, int(d0[p])) for p in useful]
    best_v = [incumbent[0], incumbent[1]]
    best_seq: list[int] | None = None
    memo: dict[tuple[int, int], list[tuple[int, int]]] = {}
    nodes = [0]

    def dfs(cur: int, t: int, covered: int, cnt: int, tot: int, seq: list[int]) -> None:
        nodes[0] += 1
        if nodes[0] > node_limit or (nodes[0] & 1023 == 0 and clock.expired()):
            raise _OutOfWork
        nonlocal best_seq
        if cnt > best_v[0] or (cnt == best_v[0] and tot < best_v[1] and not primary_only):
            best_v[0], best_v[1] = cnt, tot
            best_seq = list(seq)
        r = T - t
        if r <= 0:
            return
        dist = dstart if cur < 0 else dmat[cur]
        cand = []
        reach = 0
        for j in range(m):
            d = dist[j]
            if d <= r:
                g = cov[j] & ~covered
                if g:
                    cand.append((j, d, g, g.bit_count()))
                    reach |= g
        if not cand:
            return
        ub = cnt + min(reach.bit_count(), sum(sorted((c[3] for c in cand), reverse=True)[:r]))
        if ub < best_v[0] or (primary_only and ub == best_v[0]):
            return
        if ub == best_v[0]:  # can only tie on users: must beat the delay
            need = best_v[0] - cnt
            lb = tot
            acc = 0
            for _, d, g, _ in sorted(cand, key=lambda c: c[1]):
                k = (g & ~acc).bit_count()
                if k:
                    take = min(k, need)
                    lb += take * (t + d)
                    need -= take
                    acc |= g
                    if need == 0:
                        break
            if lb >= best_v[1]:
                return
        cand.sort(key=lambda c: (-c[3] / c[1], c[1]))
        for j, d, g, k in cand:
            t2 = t + d
            c2 = covered | g
            s2 = tot + t2 * k
            key = (j, c2)
            lst = memo.get(key)
            if lst is not None:
                if any(ot <= t2 and os <= s2 for ot, os in lst):
                    continue
                lst[:] = [(ot, os) for ot, os in lst if not (t2 <= ot and s2 <= os)]
                lst.append((t2, s2))
            elif len(memo) < max_memo:
                memo[key] = [(t2, s2)]
            seq.append(useful[j])
            dfs(j, t2, c2, cnt + k, s2, seq)
            seq.pop()

    finished = True
    try:
        dfs(-1, 0, 0, 0, 0, [])
    except _OutOfWork:
        finished = False
    return (best_v[0], best_v[1]), best_seq, finished, min(nodes[0], node_limit)
