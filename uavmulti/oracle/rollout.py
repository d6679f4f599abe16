"""A receding-horizon rollout on the instance: a cheap primal for capacitated episodes.

In every slot each UAV in turn (index order, as the env serves) enumerates the A^h action
sequences of the next h slots from its state, scores each by the users it would serve for the
first time (users it covers that nobody has served or will serve by an earlier UAV's chosen
sequence; with a capacity, the ``capacity`` nearest when it covers more:
:func:`~uavmulti.oracle.instance.serve_words`), and takes the first action of the best: most
users, then more of them earlier, then ending nearer the closest user left unserved, then the
lowest sequence index. The slot is then played by the env's serving rule and the next slot plans
again. It is the ``lookahead`` policy's search on the oracle's states; the solver uses its plans
as candidates beside the beams (it proves nothing).
"""

from __future__ import annotations

import numpy as np

from .instance import Instance, serve_words

__all__ = ["ROLLOUT_HORIZONS", "rollout"]

#: Horizons of the rollouts the solver tries with a capacity.
ROLLOUT_HORIZONS = (1, 2, 3)


def _serve(inst: Instance, new: np.ndarray, states: np.ndarray, t: int) -> np.ndarray:
    if inst.capacity is None:
        return new
    assert inst.xy_states is not None and inst.users_xy is not None
    return serve_words(new, inst.xy_states[states], inst.users_xy[t], inst.capacity)


def _search(
    inst: Instance, state: int, t: int, h: int, taken: np.ndarray
) -> tuple[int, np.ndarray]:
    """(first action, users served) of the best sequence of a UAV in ``state`` after slot t."""
    n_act, nw = inst.n_actions, inst.cov_words.shape[2]
    free = ~taken
    nodes = np.array([state], dtype=np.int64)
    seen = np.zeros((1, nw), dtype=np.uint64)
    counts: list[np.ndarray] = []
    for j in range(h):
        nodes = inst.succ[nodes].reshape(-1)
        seen = np.repeat(seen, n_act, axis=0)
        counts = [np.repeat(c, n_act) for c in counts]
        new = inst.cov_words[inst.row(t + 1 + j)][nodes] & free & ~seen
        new = _serve(inst, new, nodes, t + 1 + j)
        seen |= new
        counts.append(np.bitwise_count(new).sum(axis=1, dtype=np.int64))
    total = np.sum(counts, axis=0)
    cand = np.flatnonzero(total == total.max())
    for c in counts[:-1]:
        if cand.size == 1:
            break
        sub = c[cand]
        cand = cand[sub == sub.max()]
    best = int(cand[0])
    if cand.size > 1 and inst.users_xy is not None and inst.xy_states is not None:
        rem = seen[cand] ^ free
        raw = np.ascontiguousarray(rem, dtype="<u8").view(np.uint8)
        left = np.unpackbits(raw, axis=-1, count=inst.n_users, bitorder="little").astype(bool)
        if left.any():
            users = inst.users_xy[min(t + h, inst.slots)]
            ends = inst.xy_states[nodes[cand]]
            dx = ends[:, 0:1] - users[:, 0]
            dy = ends[:, 1:2] - users[:, 1]
            d2 = np.where(left, dx * dx + dy * dy, np.inf).min(axis=1)
            best = int(cand[int(np.argmin(d2))])
    return best // n_act ** (h - 1), seen[best]


def rollout(inst: Instance, horizon: int) -> list[list[int]]:
    """The rollout's plan (T lists of K actions) with look-ahead ``horizon`` slots."""
    K, T = inst.n_uavs, inst.slots
    nw = inst.cov_words.shape[2]
    covered = np.zeros(nw, dtype=np.uint64)
    pos = list(inst.start)
    plan = []
    for t in range(T):
        h = min(horizon, T - t)
        taken = covered.copy()
        acts = []
        for k in range(K):
            a, served = _search(inst, pos[k], t, h, taken)
            acts.append(a)
            taken |= served
        cw = inst.cov_words[inst.row(t + 1)]
        for k, a in enumerate(acts):  # the slot as the env plays it
            pos[k] = s = int(inst.succ[pos[k], a])
            new = _serve(inst, (cw[s] & ~covered)[None, :], np.array([s]), t + 1)
            covered |= new[0]
        plan.append(acts)
    return plan
