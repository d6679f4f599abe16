"""Beam search over joint states, its exhaustive form (an exact dynamic programme), and block
coordinate descent for several UAVs.

The beam is the oracle's fast primal for any number of UAVs, for moving users, levels and
capacity: a time-expanded search in which every sub-step moves one UAV. States with the same
(UAV states, covered users) are merged, keeping the smallest Σ delay; at most ``per_pos`` states
per joint position survive (so that UAVs in transit are not crowded out by hovering ones), then
the best ``width`` by (users, −Σ delay). All of it is integer arithmetic, float64 distances
computed as the env computes them, and stable sorts, so a beam gives the same plan on every run.

**Capacity** (``inst.capacity``): the sub-steps run in UAV index order, as the env serves, and
the UAV of a sub-step adds the users it covers that nobody has served yet: all of them when they
are at most ``capacity``, else the ``capacity`` nearest (the env's rule,
:func:`~uavmulti.oracle.instance.nearest_new`). Users it would serve again change neither the
number of users nor the delay, so (UAV states, served users) is all that a plan's future depends
on, and the merge stays sound.

**Exhaustive** (:func:`exact_search`): the same recursion without the two cuts. The merge keeps,
for each (joint state, served users), the smallest delay, and nothing after a sub-step depends on
more than that pair, so the result is the best plan of all, users first and then delay: exact for
both objectives, capacity and levels included. It gives up (returns None) as soon as a sub-step
holds more than ``max_states`` states, so it costs little where it cannot finish.

Coordinate descent re-plans one UAV at a time by beam against the others' fixed plan.
"""

from __future__ import annotations

import numpy as np

from .clock import NO_CLOCK, Clock
from .instance import Instance, plan_value, serve_words

__all__ = [
    "EXACT_STATES",
    "SMALL_BEAM",
    "WIDE_BEAM",
    "beam_search",
    "coordinate_descent",
    "exact_search",
]

#: (width, states per joint position) of the first, fast beam and of the wide one (the solver
#: divides the wide width by the number of UAVs).
SMALL_BEAM = (300, 3)
WIDE_BEAM = (2000, 6)
#: The exhaustive search gives up when a sub-step holds more states than this.
EXACT_STATES = 5000


def _popcount(words: np.ndarray) -> np.ndarray:
    return np.bitwise_count(words).sum(axis=-1).astype(np.int64)


def _key_order(*cols: np.ndarray) -> np.ndarray:
    """Stable lexicographic order, first column most significant."""
    return np.lexsort(tuple(reversed(cols)))


def _select(
    inst: Instance, new: np.ndarray, states: np.ndarray, t: int
) -> tuple[np.ndarray, np.ndarray]:
    """The users served out of ``new`` ((m, W): covered, not served yet) by UAVs in ``states``
    in slot t, and their counts: all of them, or the ``capacity`` nearest."""
    cap = inst.capacity
    if cap is not None:
        assert inst.xy_states is not None and inst.users_xy is not None
        new = serve_words(new, inst.xy_states[states], inst.users_xy[t], cap)
    return new, _popcount(new)


def beam_search(
    inst: Instance,
    width: int = 2000,
    per_pos: int = 6,
    movers: list[int] | None = None,
    fixed: list[list[int]] | None = None,
) -> list[list[int]]:
    """A good plan by beam search over (states, covered users); returns T lists of K actions.

    ``movers`` are the UAVs planned here (default all); the others follow ``fixed`` (a full plan
    whose entries for the movers are ignored) and contribute their coverage as background.
    """
    if inst.capacity is not None:
        plan = _ordered_beam(inst, width, per_pos, movers, fixed, None)
        assert plan is not None
        return plan
    K, T = inst.n_uavs, inst.slots
    n_act = inst.n_actions
    movers = list(range(K)) if movers is None else movers
    others = [k for k in range(K) if k not in movers]
    nw = inst.cov_words.shape[2]
    P = inst.n_points
    bg = np.zeros((T + 1, nw), dtype=np.uint64)
    if others:
        assert fixed is not None
        opos = [inst.start[k] for k in others]
        for t in range(1, T + 1):
            cw = inst.cov_words[inst.row(t)]
            for i, k in enumerate(others):
                opos[i] = int(inst.succ[opos[i], fixed[t - 1][k]])
                bg[t] |= cw[opos[i]]
    pos = np.array([inst.start], dtype=np.int64)
    cov = np.zeros((1, nw), dtype=np.uint64)
    cnt = np.zeros(1, dtype=np.int64)
    tot = np.zeros(1, dtype=np.int64)
    hist: list[tuple[np.ndarray, np.ndarray]] = []
    mult = P ** np.arange(K, dtype=np.int64)
    for t in range(1, T + 1):
        cw = inst.cov_words[inst.row(t)]
        if others:
            cov = cov | bg[t]
            c = _popcount(cov)
            tot, cnt = tot + t * (c - cnt), c
        for k in movers:
            w = len(pos)
            par = np.repeat(np.arange(w), n_act)
            act = np.tile(np.arange(n_act), w)
            p2 = pos[par]
            p2[:, k] = inst.succ[pos[:, k]].ravel()
            c2 = cov[par] | cw[p2[:, k]]
            n2 = _popcount(c2)
            s2 = tot[par] + t * (n2 - cnt[par])
            sel = _merge(p2, c2, s2)
            sel = _cut(sel, p2, n2, s2, mult, width, per_pos)
            hist.append((par[sel], act[sel]))
            pos, cov, cnt, tot = p2[sel], c2[sel], n2[sel], s2[sel]
    best = int(_key_order(-cnt, tot)[0])
    plan = [[0] * K for _ in range(T)]
    if others:
        for t in range(T):
            for k in others:
                plan[t][k] = fixed[t][k]  # type: ignore[index]
    i = best
    step = len(hist) - 1
    for t in range(T, 0, -1):
        for k in reversed(movers):
            par, act = hist[step]
            plan[t - 1][k] = int(act[i])
            i = int(par[i])
            step -= 1
    return plan


def _merge(p2: np.ndarray, c2: np.ndarray, s2: np.ndarray) -> np.ndarray:
    """Rows to keep: one per (states, covered users), the smallest delay (the counts are equal)."""
    order = np.argsort(s2, kind="stable")
    keys = np.concatenate([p2, c2.view(np.int64)], axis=1)[order]
    _, first = np.unique(keys, axis=0, return_index=True)
    return order[np.sort(first)]


def _cut(
    sel: np.ndarray,
    p2: np.ndarray,
    n2: np.ndarray,
    s2: np.ndarray,
    mult: np.ndarray,
    width: int,
    per_pos: int,
) -> np.ndarray:
    """At most ``per_pos`` rows per joint state, then the best ``width`` by (users, −delay)."""
    pk = p2[sel] @ mult
    o = _key_order(pk, -n2[sel], s2[sel])
    pk_o = pk[o]
    start_idx = np.r_[0, np.flatnonzero(pk_o[1:] != pk_o[:-1]) + 1]
    rank = np.arange(len(o)) - np.repeat(start_idx, np.diff(np.r_[start_idx, len(o)]))
    sel = sel[o[rank < per_pos]]
    o = _key_order(-n2[sel], s2[sel])[:width]
    return sel[o]


def _ordered_beam(
    inst: Instance,
    width: int,
    per_pos: int,
    movers: list[int] | None,
    fixed: list[list[int]] | None,
    max_states: int | None,
) -> list[list[int]] | None:
    """The beam with every UAV's sub-step in index order (the fixed ones take their planned
    action), served users by :func:`_select`; ``max_states`` set: exhaustive, no cuts, None when
    a sub-step holds more states than that."""
    K, T = inst.n_uavs, inst.slots
    n_act = inst.n_actions
    movers = list(range(K)) if movers is None else movers
    if len(movers) < K:
        assert fixed is not None
    nw = inst.cov_words.shape[2]
    pos = np.array([inst.start], dtype=np.int64)
    cov = np.zeros((1, nw), dtype=np.uint64)
    cnt = np.zeros(1, dtype=np.int64)
    tot = np.zeros(1, dtype=np.int64)
    hist: list[tuple[np.ndarray, np.ndarray]] = []
    mult = inst.n_points ** np.arange(K, dtype=np.int64)
    for t in range(1, T + 1):
        cw = inst.cov_words[inst.row(t)]
        for k in range(K):
            w = len(pos)
            if k in movers:
                par = np.repeat(np.arange(w), n_act)
                act = np.tile(np.arange(n_act), w)
                p2 = pos[par]
                p2[:, k] = inst.succ[pos[:, k]].ravel()
            else:
                a = fixed[t - 1][k]  # type: ignore[index]
                par = np.arange(w)
                act = np.full(w, a, dtype=np.int64)
                p2 = pos.copy()
                p2[:, k] = inst.succ[pos[:, k], a]
            new, n_new = _select(inst, cw[p2[:, k]] & ~cov[par], p2[:, k], t)
            c2 = cov[par] | new
            n2 = cnt[par] + n_new
            s2 = tot[par] + t * n_new
            sel = _merge(p2, c2, s2)
            if max_states is not None:
                if len(sel) > max_states:
                    return None
            elif k in movers:
                sel = _cut(sel, p2, n2, s2, mult, width, per_pos)
            hist.append((par[sel], act[sel]))
            pos, cov, cnt, tot = p2[sel], c2[sel], n2[sel], s2[sel]
    i = int(_key_order(-cnt, tot)[0])
    plan = [[0] * K for _ in range(T)]
    step = len(hist) - 1
    for t in range(T, 0, -1):
        for k in reversed(range(K)):
            par, act = hist[step]
            plan[t - 1][k] = int(act[i])
            i = int(par[i])
            step -= 1
    return plan


def exact_search(inst: Instance, max_states: int = EXACT_STATES) -> list[list[int]] | None:
    """The best plan of all (users, then −Σ delay; capacity and levels included), or None when
    a sub-step of the exhaustive recursion would hold more than ``max_states`` states."""
    return _ordered_beam(inst, 0, 0, None, None, max_states)


def coordinate_descent(
    inst: Instance,
    plan: list[list[int]],
    rounds: int = 2,
    clock: Clock = NO_CLOCK,
    **beam_kw: int,
) -> list[list[int]]:
    """Re-plan one UAV at a time against the others' plan while that improves the plan.

    At most ``rounds`` passes over the UAVs (one beam each); ``clock`` an optional extra cap.
    """
    best = plan_value(inst, plan)
    for _ in range(rounds):
        improved = False
        for k in range(inst.n_uavs):
            if clock.expired():
                return plan
            cand = beam_search(inst, movers=[k], fixed=plan, **beam_kw)
            v = plan_value(inst, cand)
            if (v[0], -v[1]) > (best[0], -best[1]):
                plan, best, improved = cand, v, True
        if not improved:
            break
    return plan
