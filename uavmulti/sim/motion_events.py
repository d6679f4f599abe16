"""Coverage of users moving in straight lines: per grid node, the runs of slots it covers each user.

Users that drift with their cluster and have no random walk are at ``xy0 + t·v`` in slot t
(:func:`uavmulti.sim.users.users_at`). The squared distance from a grid node to such a user is
convex in t, so the node covers the user in one run of slots (or none):
:func:`moving_coverage_events` finds every run with :func:`uavmulti.sim.coverage.coverage`'s
float comparison, and :func:`node_timeline` turns a node's runs into its coverage bitset per
slot. :class:`uavmulti.sim.coverage.EpisodeCoverage` uses them (the module re-exports both).
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from itertools import accumulate
from operator import xor

import numpy as np

from ..lattice import Lattice, node_id

__all__ = ["moving_coverage_events", "node_timeline"]


@functools.lru_cache(maxsize=16)
def _span_offsets(span: int) -> tuple[np.ndarray, np.ndarray]:
    off = np.arange(span)
    ox, oy = np.meshgrid(off, off, indexing="ij")
    return ox.ravel(), oy.ravel()


def moving_coverage_events(
    lattice: Lattice, xy0: np.ndarray, velocity: np.ndarray, slots: int, radius: float
) -> dict[int, list[tuple[int, int, int]]] | None:
    """Coverage of every grid node over slots 0..T for users moving in straight lines.

    User n is at ``xy0[n] + t·velocity[n]`` in slot t (no jitter). Returns, per grid node, a list of
    ``(first, last, 1 << n)``: the node covers user n exactly in the slots first..last. The
    comparison is :func:`coverage`'s, evaluated in float64 on the same ``xy0 + t·v`` for every slot
    of every (user, node) pair that can come within the radius (closest approach of the segment
    with a margin). The squared distance is convex in t, so each pair covers one run of slots;
    should rounding ever break a run, the function returns ``None`` and callers fall back to
    :func:`coverage` slot by slot.
    """
    half, n = lattice.half, lattice.n
    T = slots
    if xy0.shape[0] == 0:
        return {}
    # x and y are kept as separate contiguous arrays: numpy is several times slower on a trailing
    # axis of 2 or on strided column views
    x0, y0 = np.ascontiguousarray(xy0[:, 0]), np.ascontiguousarray(xy0[:, 1])
    vx, vy = np.ascontiguousarray(velocity[:, 0]), np.ascontiguousarray(velocity[:, 1])
    xT, yT = x0 + T * vx, y0 + T * vy
    # candidate nodes: the bounding box of each user's segment, widened by the radius
    fx = np.clip(np.floor((np.minimum(x0, xT) - radius) / half).astype(np.int64), 0, n)
    fy = np.clip(np.floor((np.minimum(y0, yT) - radius) / half).astype(np.int64), 0, n)
    lx = np.clip(np.ceil((np.maximum(x0, xT) + radius) / half).astype(np.int64), 0, n)
    ly = np.clip(np.ceil((np.maximum(y0, yT) + radius) / half).astype(np.int64), 0, n)
    span = int(max((lx - fx).max(), (ly - fy).max())) + 1
    ox, oy = _span_offsets(span)  # (C,), (C,)
    cx = fx[:, None] + ox  # (N, C)
    cy = fy[:, None] + oy
    ok = (cx <= lx[:, None]) & (cy <= ly[:, None])
    # closest approach of user n's segment (t in [0, T]) to each candidate node
    ex = x0[:, None] - cx * half
    ey = y0[:, None] - cy * half
    vv = vx * vx + vy * vy  # (N,)
    ev = ex * vx[:, None] + ey * vy[:, None]
    with np.errstate(divide="ignore", invalid="ignore"):
        ts = np.where(vv[:, None] > 0, np.clip(-ev / vv[:, None], 0.0, T), 0.0)
    dx = ex + ts * vx[:, None]
    dy = ey + ts * vy[:, None]
    near = ok & (dx * dx + dy * dy <= (radius + 1.0) ** 2)  # 1 m of slack for rounding
    users, c = np.nonzero(near)
    if users.size == 0:
        return {}
    hx, hy = cx[users, c], cy[users, c]  # (P,) half-cell coordinates of each pair's node
    t = np.arange(T + 1, dtype=np.float64)
    # exactly users_at()'s xy0 + t·v, then coverage()'s (uav − user)² sum and comparison, where
    # the UAV position is h · half as coverage() sees it
    px = np.multiply(t, vx[users][:, None])  # (P, T+1); in place from here (fewer big temporaries)
    px += x0[users][:, None]
    np.subtract((hx * half)[:, None], px, out=px)
    py = np.multiply(t, vy[users][:, None])
    py += y0[users][:, None]
    np.subtract((hy * half)[:, None], py, out=py)
    px *= px
    py *= py
    px += py
    hit = px <= radius * radius  # (P, T+1)
    count = hit.sum(axis=1)
    keep = count > 0
    first = np.argmax(hit, axis=1)
    last = T - np.argmax(hit[:, ::-1], axis=1)
    if np.any(count[keep] != (last - first + 1)[keep]):
        return None
    out: dict[int, list[tuple[int, int, int]]] = {}
    sel = np.flatnonzero(keep)
    node_ids = node_id(hx[sel], hy[sel], n).tolist()
    for u, node, a, b in zip(
        users[sel].tolist(), node_ids, first[sel].tolist(), last[sel].tolist(), strict=True
    ):
        lst = out.get(node)
        if lst is None:
            lst = out[node] = []
        lst.append((a, b, 1 << u))
    return out


def node_timeline(events: Sequence[tuple[int, int, int]], slots: int) -> list[int]:
    """A node's coverage bitset in every slot 0..T from its ``(first, last, bit)`` intervals
    (one entry of :func:`moving_coverage_events`): XOR marks each interval's ends, a running XOR
    fills them in."""
    toggles = [0] * (slots + 1)
    for first, last, bit in events:  # one interval per user and node
        toggles[first] ^= bit
        if last < slots:
            toggles[last + 1] ^= bit
    return list(accumulate(toggles, xor))
