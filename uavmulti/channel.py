"""The air-to-ground channel: the path loss between a UAV and a ground user, and its coverage disk.

The model is the one of Al-Hourani, Kandeepan and Lardner, "Optimal LAP Altitude for Maximum
Coverage", IEEE Wireless Communications Letters 3(6), 2014. A UAV hovers at altitude ``h`` (m);
a user lies at ground (horizontal) distance ``r`` (m) from the point below it. The elevation
angle is ``θ = atan2(h, r)`` in **degrees** and the distance ``d = √(r² + h²)``.

- Probability of a line of sight (LoS): ``P_LoS(θ) = 1 / (1 + a·exp(−b·(θ − a)))``, with the
  environment's fitted parameters ``a, b``.
- Free-space loss: ``FSPL(d, f) = 20·log10(4π·d·f / c)`` dB, ``c = 299 792 458 m/s``.
- LoS / NLoS loss: ``FSPL + η_LoS`` / ``FSPL + η_NLoS`` (the mean excess losses, dB).
- Mean path loss: ``FSPL + P_LoS·η_LoS + (1 − P_LoS)·η_NLoS``.

A user is covered when its path loss is at most the threshold ``threshold_db`` (a maximum path
loss, or a link budget ``tx_power − noise − min_snr``). With ``η_NLoS ≥ η_LoS`` (required of
every environment) each of the three losses grows strictly with ``r`` at a fixed ``h``, so the
covered users form a disk ``r ≤ R(h)``: :func:`ground_radius` finds ``R(h)`` by bisection to
full float precision, with ``PL(R) ≤ threshold < PL(nextafter(R))``.

Convention when nobody is covered: if even a user directly below the UAV (``r = 0``) has a
path loss above the threshold, :func:`ground_radius` returns ``0.0``. A disk test ``r ≤ 0``
then still holds for a user exactly below the UAV; scenario validation refuses every scenario
where this can happen for the mean loss (``los: mean``) or the LoS loss (``los: random``), so
only the NLoS radius of ``los: random`` can be this ``0.0``.

:func:`los_distance` inverts ``P_LoS``: for a uniform draw ``u``, ``u < P_LoS(θ(r, h))`` holds
exactly for ``r < los_distance(u, h)`` (``inf`` when every ``r`` is LoS, ``0.0`` when none is).

:func:`optimal_altitude` maximises ``R(h)``. At a fixed elevation angle the excess loss is
fixed, so the farthest covered point at angle ``θ`` lies at distance ``d(θ)`` with
``FSPL(d(θ)) + excess(θ) = threshold``, i.e. at ground distance ``cos θ · d(θ)``; the best
angle ``θ*`` does not depend on the threshold (only on ``a, b, η``), and then
``R* = cos θ* · d(θ*)``, ``h* = sin θ* · d(θ*)``.

Environment presets (``a, b, η_LoS, η_NLoS``), from the fitted values of that paper:
suburban (4.88, 0.43, 0.1, 21), urban (9.61, 0.16, 1.0, 20), dense urban (12.08, 0.11, 1.6, 23),
highrise urban (27.23, 0.08, 2.3, 34). At 100 m, 2 GHz and 100 dB their mean ground radii are
about 546, 261, 178 and 48 m.

This module is a leaf: it imports only :mod:`math` and numpy. Every function but
:func:`ground_radius` and :func:`optimal_altitude` works on numpy arrays element-wise.
"""

from __future__ import annotations

import math
from typing import Literal, NamedTuple

import numpy as np

__all__ = [
    "ENVIRONMENTS",
    "SPEED_OF_LIGHT",
    "ArrayLike",
    "Kind",
    "Channel",
    "elevation_deg",
    "fspl_db",
    "ground_radii",
    "ground_radius",
    "los_distance",
    "los_nlos_loss_db",
    "los_probability",
    "los_probability_at",
    "optimal_altitude",
    "optimal_angle",
    "reach_log10",
    "path_loss_db",
]

#: m/s.
SPEED_OF_LIGHT = 299_792_458.0

#: name -> (a, b, η_LoS dB, η_NLoS dB).
ENVIRONMENTS: dict[str, tuple[float, float, float, float]] = {
    "suburban": (4.88, 0.43, 0.1, 21.0),
    "urban": (9.61, 0.16, 1.0, 20.0),
    "dense_urban": (12.08, 0.11, 1.6, 23.0),
    "highrise_urban": (27.23, 0.08, 2.3, 34.0),
}

Kind = Literal["mean", "los", "nlos"]
ArrayLike = float | np.ndarray


class Channel(NamedTuple):
    """An environment at a frequency, with the coverage threshold (the maximum path loss, dB)."""

    a: float
    b: float
    eta_los_db: float
    eta_nlos_db: float
    frequency_hz: float
    threshold_db: float

    @classmethod
    def preset(cls, environment: str, frequency_hz: float, threshold_db: float) -> Channel:
        """The channel of a named environment (a key of :data:`ENVIRONMENTS`)."""
        a, b, e_los, e_nlos = ENVIRONMENTS[environment]
        return cls(a, b, e_los, e_nlos, float(frequency_hz), float(threshold_db))


#: ``|b|·(180° + |a|)`` below this bounds ``−b·(θ − a)`` for every angle ``atan2`` gives (in
#: ``[−180°, 180°]``) well under the overflow of ``exp`` (709.78): no overflow to silence.
_EXP_SAFE = 700.0

# The functions below compute in place on a fresh array (the same operations in the same order as
# the formulas of the module docstring, so the same floats, without a temporary per operation);
# the public ones give numpy's scalar for a 0-d result, as its operators do.


def _value(x: np.ndarray) -> ArrayLike:
    """``x``, or its one float for a 0-d array."""
    return x if x.ndim else x[()]


def _los_p(theta: np.ndarray, a: float, b: float, angle: bool) -> np.ndarray:
    """``P_LoS`` of the angles ``theta`` (degrees; overwritten and returned); ``angle``: they are
    ``atan2``'s (no overflow to silence where :data:`_EXP_SAFE` bounds the exponent)."""
    theta -= a
    theta *= -b
    if angle and abs(b) * (180.0 + abs(a)) < _EXP_SAFE:
        np.exp(theta, out=theta)
    else:
        with np.errstate(over="ignore"):
            np.exp(theta, out=theta)
    theta *= a
    theta += 1.0
    return np.divide(1.0, theta, out=theta)


def _fspl(d: np.ndarray, frequency_hz: float) -> np.ndarray:
    """The free-space loss of the distances ``d`` (overwritten and returned)."""
    d *= 4.0 * math.pi
    d *= frequency_hz
    d /= SPEED_OF_LIGHT
    np.log10(d, out=d)
    d *= 20.0
    return d


def _elevation(r: np.ndarray, h: np.ndarray) -> np.ndarray:
    """:func:`elevation_deg` as a fresh array."""
    theta = np.asarray(np.arctan2(h, r))  # numpy gives a scalar for 0-d arrays
    return np.degrees(theta, out=theta)


def los_probability(theta_deg: ArrayLike, a: float, b: float) -> ArrayLike:
    """``P_LoS(θ) = 1 / (1 + a·exp(−b·(θ − a)))``, ``θ`` in degrees (an overflow of the
    exponential gives ``P_LoS = 0``, its limit)."""
    return _value(_los_p(np.array(theta_deg, dtype=np.float64), a, b, angle=False))


def fspl_db(d: ArrayLike, frequency_hz: float) -> ArrayLike:
    """Free-space path loss ``20·log10(4π·d·f / c)`` in dB at distance ``d`` metres."""
    return _value(_fspl(np.array(d, dtype=np.float64), frequency_hz))


def elevation_deg(r: ArrayLike, h: ArrayLike) -> ArrayLike:
    """The elevation angle ``atan2(h, r)`` in degrees."""
    return _value(_elevation(np.asarray(r, dtype=np.float64), np.asarray(h, dtype=np.float64)))


def _free(r: np.ndarray, h: np.ndarray, frequency_hz: float) -> np.ndarray:
    """The free-space loss at the 3-D distance ``hypot(r, h)``, a fresh array."""
    return _fspl(np.asarray(np.hypot(r, h)), frequency_hz)


def los_probability_at(r: ArrayLike, h: ArrayLike, ch: Channel) -> ArrayLike:
    """:func:`los_probability` at :func:`elevation_deg` ``(r, h)``: the chance of a line of
    sight to a user at ground distance ``r`` from a UAV at altitude ``h``."""
    r = np.asarray(r, dtype=np.float64)
    return _value(_los_p(_elevation(r, np.asarray(h, dtype=np.float64)), ch.a, ch.b, angle=True))


def los_nlos_loss_db(r: ArrayLike, h: ArrayLike, ch: Channel) -> tuple[ArrayLike, ArrayLike]:
    """The LoS and the NLoS loss (dB), :func:`path_loss_db` ``"los"`` and ``"nlos"``, from one
    free-space loss."""
    free = _free(np.asarray(r, dtype=np.float64), np.asarray(h, dtype=np.float64), ch.frequency_hz)
    return _value(free + ch.eta_los_db), _value(np.add(free, ch.eta_nlos_db, out=free))


def path_loss_db(r: ArrayLike, h: ArrayLike, ch: Channel, kind: Kind = "mean") -> ArrayLike:
    """The path loss (dB) to a user at ground distance ``r`` from a UAV at altitude ``h``:
    ``"mean"`` (expected over LoS), ``"los"`` or ``"nlos"``."""
    r = np.asarray(r, dtype=np.float64)
    h = np.asarray(h, dtype=np.float64)
    if kind not in ("mean", "los", "nlos"):
        raise ValueError(f"kind: expected 'mean', 'los' or 'nlos', got {kind!r}")
    free = _free(r, h, ch.frequency_hz)
    if kind != "mean":
        free += ch.eta_los_db if kind == "los" else ch.eta_nlos_db
        return _value(free)
    # free + P·η_LoS + (1 − P)·η_NLoS, left to right
    p = _los_p(_elevation(r, h), ch.a, ch.b, angle=True)
    free += p * ch.eta_los_db
    np.subtract(1.0, p, out=p)
    p *= ch.eta_nlos_db
    free += p
    return _value(free)


def _pl(r: float, h: float, ch: Channel, kind: Kind) -> float:
    return float(path_loss_db(r, h, ch, kind))


def reach_log10(ch: Channel, kind: Kind = "mean") -> float:
    """``log10`` of the largest 3-D distance (m) at which any user can be covered: where the
    free-space loss plus the least excess loss of ``kind`` meets the threshold."""
    least = {"los": ch.eta_los_db, "nlos": ch.eta_nlos_db}.get(
        kind, min(ch.eta_los_db, ch.eta_nlos_db)
    )
    k = 20.0 * math.log10(4.0 * math.pi * ch.frequency_hz / SPEED_OF_LIGHT)
    return (ch.threshold_db - least - k) / 20.0


def _max_distance(ch: Channel, kind: Kind) -> float:
    return 10.0 ** min(reach_log10(ch, kind), 300.0)


def ground_radius(h: float, ch: Channel, kind: Kind = "mean") -> float:
    """The largest ground distance ``R ≥ 0`` with path loss ``≤ ch.threshold_db`` at altitude
    ``h`` (metres): ``PL(R) ≤ threshold < PL(nextafter(R))``. ``0.0`` when even ``r = 0`` is
    above the threshold (module docstring)."""
    h = float(h)
    thr = ch.threshold_db
    if not _pl(0.0, h, ch, kind) <= thr:
        return 0.0
    lo = 0.0
    d = _max_distance(ch, kind)
    hi = math.sqrt(max(d * d - h * h, 0.0)) * (1.0 + 1e-9) + 1.0
    while not _pl(hi, h, ch, kind) > thr:  # a safety net: the bound above should hold
        lo, hi = hi, 2.0 * hi
        if not math.isfinite(hi):
            return math.inf
    while True:
        mid = lo + (hi - lo) / 2.0
        if mid <= lo or mid >= hi:
            return lo
        if _pl(mid, h, ch, kind) <= thr:
            lo = mid
        else:
            hi = mid


def _refine(r: float, h: float, ch: Channel, kind: Kind) -> float | None:
    """``r`` moved by a few floats so that ``PL(r) ≤ threshold < PL(nextafter(r))`` holds for
    the scalar loss; None if that takes more than a few steps."""
    thr = ch.threshold_db
    for _ in range(64):
        if r > 0.0 and not _pl(r, h, ch, kind) <= thr:
            r = float(np.nextafter(r, 0.0))
            continue
        nxt = float(np.nextafter(r, math.inf))
        if _pl(nxt, h, ch, kind) <= thr:
            r = nxt
            continue
        return r
    return None


def ground_radii(altitudes: ArrayLike, ch: Channel, kind: Kind = "mean") -> tuple[float, ...]:
    """:func:`ground_radius` at every altitude of ``altitudes``, the bisection run on all of
    them at once (then each result checked, and moved by a float or two where the array and the
    scalar loss differ in the last bit): the same values, fast for many altitudes."""
    h = np.asarray(altitudes, dtype=np.float64).ravel()
    if h.size == 0:
        return ()
    thr = ch.threshold_db
    d = _max_distance(ch, kind)
    lo = np.zeros_like(h)
    with np.errstate(over="ignore", invalid="ignore"):
        hi = np.sqrt(np.maximum(d * d - h * h, 0.0)) * (1.0 + 1e-9) + 1.0
    for _ in range(2100):  # a safety net: the bound above should hold
        short = ~(path_loss_db(hi, h, ch, kind) > thr) & np.isfinite(hi)
        if not short.any():
            break
        lo, hi = np.where(short, hi, lo), np.where(short, 2.0 * hi, hi)
    for _ in range(2200):  # enough halvings to go from 1e308 to the smallest float
        mid = lo + (hi - lo) / 2.0
        active = (mid > lo) & (mid < hi)
        if not active.any():
            break
        ok = path_loss_db(mid, h, ch, kind) <= thr
        lo = np.where(active & ok, mid, lo)
        hi = np.where(active & ~ok, mid, hi)
    out = []
    for r, alt in zip(lo.tolist(), h.tolist(), strict=True):
        if not _pl(0.0, alt, ch, kind) <= thr:
            out.append(0.0)
        elif not math.isfinite(r):
            out.append(ground_radius(alt, ch, kind))
        else:
            fine = _refine(r, alt, ch, kind)
            out.append(ground_radius(alt, ch, kind) if fine is None else fine)
    return tuple(out)


def los_distance(u: ArrayLike, h: ArrayLike, ch: Channel) -> ArrayLike:
    """The ground distance at which ``P_LoS = u`` for a UAV at altitude ``h``: a user at ground
    distance ``r`` has a line of sight for the draw ``u`` (``u < P_LoS``) iff ``r < los_distance``.
    ``inf`` where every distance is LoS (``u ≤ P_LoS(0°)``), ``0.0`` where none is
    (``u ≥ P_LoS(90°)``)."""
    u = np.asarray(u, dtype=np.float64)
    h = np.asarray(h, dtype=np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        # (1 − u)/u = a·exp(−b(θ − a))  ⇒  θ = a − ln((1 − u)/(u·a)) / b
        theta = ch.a - np.log((1.0 - u) / (u * ch.a)) / ch.b
        r = h / np.tan(np.radians(theta))
    never = u >= los_probability(90.0, ch.a, ch.b)
    always = u <= los_probability(0.0, ch.a, ch.b)
    out = np.where(never | (theta >= 90.0), 0.0, np.where(always | (theta <= 0.0), np.inf, r))
    return out if out.ndim else float(out)


def _best_angle_objective(theta_deg: float, ch: Channel) -> float:
    """``ln(cos θ) − excess(θ)·ln 10 / 20``: the log of the ground reach at angle θ, up to a
    constant (module docstring)."""
    p = float(los_probability(theta_deg, ch.a, ch.b))
    excess = p * ch.eta_los_db + (1.0 - p) * ch.eta_nlos_db
    return math.log(math.cos(math.radians(theta_deg))) - excess * math.log(10.0) / 20.0


def optimal_angle(ch: Channel) -> float:
    """The elevation angle θ* (degrees) that maximises the mean-loss ground radius: a scan of
    0.05° steps, then golden-section refinement in the best step's bracket."""
    steps = 1800
    grid = [90.0 * i / steps for i in range(1, steps)]
    vals = [_best_angle_objective(t, ch) for t in grid]
    i = max(range(len(vals)), key=vals.__getitem__)
    lo = grid[i - 1] if i > 0 else 1e-9
    hi = grid[i + 1] if i + 1 < len(grid) else 90.0 - 1e-9
    g = (math.sqrt(5.0) - 1.0) / 2.0
    x1, x2 = hi - g * (hi - lo), lo + g * (hi - lo)
    f1, f2 = _best_angle_objective(x1, ch), _best_angle_objective(x2, ch)
    for _ in range(200):
        if hi - lo <= 1e-12:
            break
        if f1 >= f2:
            hi, x2, f2 = x2, x1, f1
            x1 = hi - g * (hi - lo)
            f1 = _best_angle_objective(x1, ch)
        else:
            lo, x1, f1 = x1, x2, f2
            x2 = lo + g * (hi - lo)
            f2 = _best_angle_objective(x2, ch)
    return (lo + hi) / 2.0


def optimal_altitude(ch: Channel) -> tuple[float, float]:
    """``(h*, R*)``: the altitude that maximises the mean-loss ground radius, and that radius
    (:func:`ground_radius` at ``h*``)."""
    theta = math.radians(optimal_angle(ch))
    p = float(los_probability(math.degrees(theta), ch.a, ch.b))
    excess = p * ch.eta_los_db + (1.0 - p) * ch.eta_nlos_db
    k = 20.0 * math.log10(4.0 * math.pi * ch.frequency_hz / SPEED_OF_LIGHT)
    d = 10.0 ** ((ch.threshold_db - excess - k) / 20.0)
    h = math.sin(theta) * d
    return h, ground_radius(h, ch, "mean")
