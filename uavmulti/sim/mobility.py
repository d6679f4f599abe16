"""Per-user mobility models: random waypoint and Gauss–Markov, drawn as a whole track at reset.

:func:`draw_track` returns the users' positions for the whole episode, ``track`` of shape
(T + 1, N, 2) with ``track[0] = xy0`` (the positions before slot 1) and ``track[t]`` the
positions in slot t. Every random draw comes from the generator passed in, in the order
documented below (that order is part of the seeding contract: the same generator state gives
the same track, bit for bit). Users move independently of each other and of the UAVs. The
scenario layer checks the parameters; :func:`draw_track` only refuses what it cannot draw.

**Random waypoint** (``model: random_waypoint``; ``speed: [v_min, v_max]`` m/slot,
``pause: [p_min, p_max]`` slots). A user alternates legs and pauses. A leg: the user draws a
waypoint W uniform in [0, L]², a speed v uniform in [v_min, v_max] and a pause P, an integer
uniform in [p_min, p_max] (both included). From its position Q it moves straight toward W at
v metres per slot: k slots into the leg it is at Q + min(k·v / D, 1)·(W − Q), D = |W − Q|, and
the leg ends in its slot ℓ = max(1, ⌈D / v⌉), exactly on W (the last step is what remains).
The user then stays on W for the next P slots and starts its next leg in the slot after those
(P = 0: in the very next slot). Every user starts its first leg in slot 1 (no initial pause)
from ``xy0``. Waypoints lie in the area, so a user that starts inside never leaves it (one
that starts outside, which ``out_of_area: keep`` allows, walks in on its first leg).

Draw order: in rounds j = 1, 2, ...: round j draws the j-th leg of every user whose j-th leg
starts in a slot ≤ T, in increasing user index, as three blocks: ``rng.uniform(0, L, size=(m,
2))`` (row i: the waypoint (x, y) of the i-th such user), ``rng.uniform(v_min, v_max,
size=m)`` (their speeds), ``rng.integers(p_min, p_max, size=m, endpoint=True)`` (their
pauses, drawn even where the episode ends before the pause). The rounds end with the first
round that has no such user (it draws nothing).

**Gauss–Markov** (``model: gauss_markov``; ``alpha`` = α ∈ [0, 1], ``speed`` = s̄ m/slot,
``direction`` = d̄ radians counter-clockwise from +x, ``speed_std`` = σ_s, ``direction_std`` =
σ_d), after Liang & Haas (1999), in the form of the Camp, Boleng & Davies (2002) survey. Each
user carries a speed s and a heading d, both starting at their means (s_0 = s̄, d_0 = d̄).
In slot t = 1..T:

    s_t = α·s_{t−1} + (1 − α)·s̄ + √(1 − α²)·σ_s·w_t
    d_t = α·d_{t−1} + (1 − α)·d̄ + √(1 − α²)·σ_d·w'_t
    the user moves by max(0, s_t)·(cos d_t, sin d_t), then reflects (below)

with w, w' standard normal. The speed moved is clipped at 0 (a negative s_t is a standstill);
the process itself is not clipped, so s_t keeps its Gaussian law (mean s̄, std σ_s in every
slot, having started at the mean) and the mean distance moved per slot is E[max(0, s_t)]
(s̄ when σ_s ≪ s̄). α = 1 keeps the initial velocity (until a reflection turns it); α = 0
draws a fresh speed and heading every slot. Headings are not wrapped to an interval. The noise
is drawn once, before the first slot: ``w = rng.standard_normal((T, 2, N))``; ``w[t − 1, 0,
n]`` is user n's speed noise in slot t and ``w[t − 1, 1, n]`` its heading noise (drawn even
where α = 1 or σ = 0).

**Reflection at the border** (Gauss–Markov). The area's walls are mirrors: a user's track is
its free path (the recursion above in the plane, without walls) folded into [0, L]². A
coordinate p becomes q = |p| mod 2L if that is ≤ L, else 2L − q; a coordinate inside [0, L]
(the border included) is unchanged, and a step longer than L bounces as often as it must.
Seen from inside the area: when a user crosses the wall x = 0 or x = L its heading d and its
own mean heading are both mirrored (d ← π − d); at y = 0 or y = L, d ← −d; the heading noise
then enters with the opposite sign (the same law). Mirroring the mean heading too is what
keeps users from piling up on the wall their mean heading points at (the survey's concern
about edges); with α = 1 it makes no difference. Every position from slot 1 on lies in the
area (a user that starts outside is folded in on its first step).

**Arithmetic.** Both models are vectorised over users and computed in closed form over the
slots (the recursions by a log-depth scan, the free path by a cumulative sum, a leg's
positions from its start and its slot count k), not by stepping slot after slot; the float
rounding is that of this computation, the same on every run. Both compute x and y as rows per
slot, (T + 1, 2, N), and return that buffer's (T + 1, N, 2) view (no transposing copy; each
slot's x and y are contiguous rows for the coverage tests).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

__all__ = ["MODELS", "ar_scan", "draw_track", "fold", "gauss_markov_track", "random_waypoint_track"]

#: The mobility models that move users along a track drawn at reset.
MODELS = ("random_waypoint", "gauss_markov")


def draw_track(
    rng: np.random.Generator, xy0: np.ndarray, mobility: Any, slots: int, side: float
) -> np.ndarray:
    """The users' track (slots + 1, N, 2) for ``mobility.model`` (random_waypoint / gauss_markov).

    ``mobility`` is any object with the model's fields (the scenario's ``users.mobility``):
    random_waypoint: ``speed`` (min, max) m/slot, ``pause`` (min, max) slots; gauss_markov:
    ``alpha``, ``speed``, ``direction``, ``speed_std``, ``direction_std``.
    """
    model = getattr(mobility, "model", None)
    if model == "random_waypoint":
        v_lo, v_hi = mobility.speed
        p_lo, p_hi = mobility.pause
        return random_waypoint_track(rng, xy0, slots, side, (v_lo, v_hi), (p_lo, p_hi))
    if model == "gauss_markov":
        return gauss_markov_track(
            rng,
            xy0,
            slots,
            side,
            alpha=mobility.alpha,
            speed=mobility.speed,
            direction=mobility.direction,
            speed_std=mobility.speed_std,
            direction_std=mobility.direction_std,
        )
    raise ValueError(f"draw_track: unknown mobility model {model!r} (expected one of {MODELS})")


def _start(xy0: np.ndarray, slots: int) -> tuple[np.ndarray, np.ndarray]:
    xy = np.array(xy0, dtype=np.float64, copy=True)
    if xy.ndim != 2 or xy.shape[1] != 2:
        raise ValueError(f"draw_track: xy0 must have shape (N, 2), got {xy.shape}")
    if slots < 0:
        raise ValueError(f"draw_track: slots must be >= 0, got {slots}")
    out = np.empty((slots + 1, xy.shape[0], 2), dtype=np.float64)
    out[0] = xy
    return xy, out


def random_waypoint_track(
    rng: np.random.Generator,
    xy0: np.ndarray,
    slots: int,
    side: float,
    speed: tuple[float, float],
    pause: tuple[int, int],
) -> np.ndarray:
    """Random-waypoint track (slots + 1, N, 2); the model and draw order: module docstring."""
    v_lo, v_hi = float(speed[0]), float(speed[1])
    p_lo, p_hi = int(pause[0]), int(pause[1])
    if not (0.0 < v_lo <= v_hi) or not (0 <= p_lo <= p_hi):
        raise ValueError(
            "random_waypoint: need 0 < speed min <= max and 0 <= pause min <= max, "
            f"got speed {list(speed)}, pause {list(pause)}"
        )
    here, track = _start(xy0, slots)
    n, side = here.shape[0], float(side)
    # kept as (T+1, 2, N), x and y rows per slot, and returned as its (T+1, N, 2) view ``out``
    buf = np.empty((slots + 1, 2, n), dtype=np.float64)
    buf[0] = track[0].T
    out = buf.transpose(0, 2, 1)
    t0 = np.ones(n, dtype=np.int64)  # the slot in which each user's next leg starts
    first = True
    while True:
        users = np.flatnonzero(t0 <= slots)
        m = users.size
        if m == 0:
            return out
        way = rng.uniform(0.0, side, size=(m, 2))
        vel = rng.uniform(v_lo, v_hi, size=m)
        rest = rng.integers(p_lo, p_hi, size=m, endpoint=True)
        start, q = t0[users], here[users]
        delta = way - q
        dist = np.hypot(delta[:, 0], delta[:, 1])
        # slots of the leg; capped past the episode's end so that the integers stay small
        legs = np.maximum(1, np.ceil(np.minimum(dist / vel, slots + 1.0))).astype(np.int64)
        rate = np.divide(vel, dist, out=np.zeros(m), where=dist > 0.0)  # of the leg per slot
        if first:
            # every user from slot 1 to T: k slots into its first leg (past its end the user
            # stays on the waypoint until its next leg, drawn in a later round, overwrites)
            k = np.arange(1, slots + 1)[:, None]  # (T, 1)
            frac = np.minimum(k * rate, 1.0)  # (T, N)
            home = k >= legs  # exactly on the waypoint
            for c in (0, 1):  # x, then y: q + frac·delta
                plane = buf[1:, c]
                np.multiply(frac, delta[:, c], out=plane)
                plane += q[:, c]
                np.copyto(plane, way[:, c], where=home)
        else:
            # only the slots of this leg and pause inside the episode, user after user
            span = np.minimum(legs + rest, slots + 1 - start)
            who = np.repeat(np.arange(m), span)
            k = np.arange(who.size) - np.repeat(np.cumsum(span) - span, span) + 1
            pos = q[who] + np.minimum(k * rate[who], 1.0)[:, None] * delta[who]
            home = k >= legs[who]
            pos[home] = way[who[home]]
            out[start[who] - 1 + k, users[who]] = pos
        first = False
        t0[users] = start + legs + rest
        here[users] = way


def fold(p: np.ndarray, side: float) -> np.ndarray:
    """Coordinates folded into [0, side] by the mirror walls: p mod 2·side, mirrored above side.

    Inside [0, side], the border included, a coordinate is returned unchanged (bit for bit:
    ``fmod`` is exact there).
    """
    p = np.asarray(p, dtype=np.float64)
    q = np.fmod(np.abs(p), 2.0 * side)  # the fold is even: mirrored at 0
    q = np.where(q > side, 2.0 * side - q, q)
    np.clip(q, 0.0, side, out=q)  # against rounding in the two lines above
    return q


def ar_scan(a: np.ndarray, alpha: float, y0: float | np.ndarray) -> np.ndarray:
    """``y_t = alpha·y_{t−1} + a_t`` for t = 1..T along axis 0 (``a[t − 1]`` is a_t; y_0 = y0).

    A log-depth scan: with the start value folded into the first term (``a_1 + alpha·y0``),
    after the pass with shift h ``y_t`` sums the last 2h terms ``alpha^(t−k)·a_k``.
    """
    return _scan(np.array(a, dtype=np.float64, copy=True), alpha, y0)


def _scan(y: np.ndarray, alpha: float, y0: float | np.ndarray) -> np.ndarray:
    """:func:`ar_scan` in place of ``y`` (float64)."""
    T = y.shape[0]
    if T == 0:
        return y
    y[0] += float(alpha) * np.asarray(y0, dtype=np.float64)  # y_1 = alpha·y0 + a_1
    tmp = np.empty_like(y)
    h, power = 1, float(alpha)
    while h < T and power != 0.0:
        np.multiply(y[:-h], power, out=tmp[: T - h])
        y[h:] += tmp[: T - h]
        h, power = 2 * h, power * power
    return y


def gauss_markov_track(
    rng: np.random.Generator,
    xy0: np.ndarray,
    slots: int,
    side: float,
    *,
    alpha: float,
    speed: float,
    direction: float,
    speed_std: float,
    direction_std: float,
) -> np.ndarray:
    """Gauss–Markov track (slots + 1, N, 2) with reflection; the model: module docstring."""
    a = float(alpha)
    if not 0.0 <= a <= 1.0:
        raise ValueError(f"gauss_markov: alpha must lie in [0, 1], got {alpha}")
    start, out = _start(xy0, slots)
    n = start.shape[0]
    w = rng.standard_normal((slots, 2, n))
    if slots == 0:
        return out
    # the track is kept as (T+1, 2, N) (x and y rows per slot, the layout of the computation)
    # and returned as its (T+1, N, 2) view: the same values, without a transposing copy
    buf = np.empty((slots + 1, 2, n), dtype=np.float64)
    buf[0] = start.T
    c = math.sqrt(1.0 - a * a)
    mean = np.array([float(speed), float(direction)])[:, None]  # (2, 1)
    w *= c * np.array([float(speed_std), float(direction_std)])[:, None]
    w += (1.0 - a) * mean
    sd = _scan(w, a, mean)  # (T, 2, N): speeds, headings (in place of the noise)
    s = np.maximum(sd[:, 0], 0.0, out=sd[:, 0])
    # the free path, (T, 2, N): x and y rows
    free = buf[1:]
    np.cos(sd[:, 1], out=free[:, 0])
    np.sin(sd[:, 1], out=free[:, 1])
    free *= s[:, None]
    np.cumsum(free, axis=0, out=free)
    free += start.T
    side = float(side)
    if free.size and (free.min() < 0.0 or free.max() > side):  # cheaper than the mask
        outside = (free < 0.0) | (free > side)
        free[outside] = fold(free[outside], side)
    return buf.transpose(0, 2, 1)
