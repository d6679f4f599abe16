"""SINR coverage with interference, and each user's rate (``coverage.model: sinr``).

Small pure functions over arrays, then the slot's rule (:func:`slot_sinr`) and the episode's
figures (:class:`SinrLog`). The model (``docs/radio.md``):

- **Received power.** UAV k at ground point ``x_k`` and altitude ``h_k`` reaches user n with
  ``P_kn = P_tx − PL(r_kn, h_k)`` dBm, ``PL`` the air-to-ground path loss of
  :mod:`uavmulti.channel`: the mean loss with ``los: mean``; with ``los: random`` the LoS loss
  where the user's draw of the slot ``u[t, n] < P_LoS(θ_kn)``, else the NLoS loss (the rule of
  the ``a2g`` model, one draw per user and slot for every UAV); with buildings the LoS loss
  where no building blocks the link (:mod:`uavmulti.sim.shading`). Powers add in milliwatts.
- **Full buffer.** Every flying UAV transmits in every slot, whether it serves anyone or not; a
  landed UAV (empty battery) neither serves nor interferes. UAV k transmits on channel
  ``k mod reuse``.
- **SINR.** ``SINR_kn = P_kn / (N₀ + Σ_j P_jn)`` over the other transmitting UAVs j on k's
  channel; ``N₀`` the noise over one UAV's bandwidth.
- **Association.** Each user listens to the UAV of its best SINR (ties: the lower index).
- **Served users.** User n is served by its UAV k when n lies in k's interference-free (SNR)
  disk (the per-node coverage of the ``a2g`` rule at the threshold ``P_tx − N₀ − γ₀``) and
  ``SINR_kn ≥ γ₀`` (linear), where γ₀ is ``10^(min_sinr_db / 10)``, or with ``min_rate_bps`` the
  SINR at which a user alone on its UAV reaches that rate, ``2^(min_rate / B) − 1``. Since ``SINR ≤ SNR``, the disk is implied up to rounding;
  it is part of the rule so that the SINR-served users are *exactly* a subset of the SNR disk.
- **Rate.** UAV k's bandwidth B is shared equally among the ``n_k`` users it serves:
  ``rate_n = B / n_k · log2(1 + SINR_kn)``; a user not served has rate 0. One pass, no fixed
  point: the sharers are decided by SINR alone, before the rates.
- **Covered.** Under ``min_sinr_db`` a user is covered when it is served. Under
  ``min_rate_bps``, when it is served and its shared rate reaches ``min_rate_bps`` (a sharer
  below it still takes its share: the pass is not repeated).
- **Reachable.** The users in the SNR disk of some transmitting UAV in the slot: the only ones
  the SINR is computed for (everyone else is covered by nobody), and the population of the
  outage and the 5th-percentile rate.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..channel import Channel, los_nlos_loss_db, los_probability_at, path_loss_db
from .bitsets import bools_of

__all__ = [
    "SinrLog",
    "SinrModel",
    "SlotSinr",
    "associate",
    "dbm_to_mw",
    "interference_matrix",
    "pair_loss_db",
    "rx_power_mw",
    "served_rates",
    "sinr",
    "slot_sinr",
]


def dbm_to_mw(dbm: float | np.ndarray) -> np.ndarray:
    """dBm -> milliwatts, ``10^(dBm / 10)``."""
    return np.power(10.0, np.asarray(dbm, dtype=np.float64) / 10.0)


def pair_loss_db(
    uav_xy: np.ndarray,
    uav_h: np.ndarray,
    user_xy: np.ndarray,
    ch: Channel,
    los_u: np.ndarray | None = None,
    los: np.ndarray | None = None,
) -> np.ndarray:
    """(K, M) path loss, dB, from K UAVs ((K, 2) ground points, (K,) altitudes, metres) to M
    users ((M, 2)): the mean loss, or with ``los_u`` ((M,) draws in [0, 1)) the LoS loss where
    ``u < P_LoS(θ)`` and the NLoS loss elsewhere, or with ``los`` ((K, M) bool, buildings) the
    LoS loss where it is true."""
    r = np.hypot(uav_xy[:, 0:1] - user_xy[:, 0], uav_xy[:, 1:2] - user_xy[:, 1])
    h = np.asarray(uav_h, dtype=np.float64)[:, None]
    if los_u is None and los is None:
        return path_loss_db(r, h, ch, "mean")
    if los is None:
        los = los_u[None, :] < los_probability_at(r, h, ch)
    los_db, nlos_db = los_nlos_loss_db(r, h, ch)
    np.copyto(nlos_db, los_db, where=los)
    return nlos_db


def rx_power_mw(tx_dbm: float, loss_db: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """Received power, mW: ``10^((P_tx − PL) / 10)`` (:func:`dbm_to_mw`; into ``out`` when
    given, which may be ``loss_db`` itself)."""
    x = np.subtract(tx_dbm, loss_db, out=out)
    x /= 10.0
    return np.power(10.0, x, out=x)


def interference_matrix(channels: np.ndarray, active: np.ndarray) -> np.ndarray:
    """(K, K) float64: 1 where UAV j interferes with UAV k's users (j ≠ k, j active, the same
    channel), else 0."""
    same = channels[:, None] == channels[None, :]
    np.fill_diagonal(same, False)
    return (same & active[None, :]).astype(np.float64)


def sinr(rx_mw: np.ndarray, mix: np.ndarray, active: np.ndarray, noise_mw: float) -> np.ndarray:
    """(K, M) linear SINR of every UAV at every user: ``rx[k] / (noise + Σ_j mix[k, j]·rx[j])``
    (``mix``: :func:`interference_matrix` of the UAVs' channels and ``active``); 0 for an
    inactive UAV k."""
    out = _sinr(rx_mw, mix, noise_mw)
    if not active.all():
        out[~active] = 0.0
    return out


def _sinr(rx_mw: np.ndarray, mix: np.ndarray, noise_mw: float) -> np.ndarray:
    """:func:`sinr` with every UAV active: ``rx / (noise + mix @ rx)``, a fresh array."""
    den = mix @ rx_mw
    den += noise_mw
    return np.divide(rx_mw, den, out=den)


def associate(sinr_lin: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Each user's UAV of best SINR ((M,) int64, ties: the lower index) and that SINR (the
    column's maximum: the very value at ``best``)."""
    return sinr_lin.argmax(axis=0), np.maximum.reduce(sinr_lin, axis=0)


def served_rates(
    best: np.ndarray, best_sinr: np.ndarray, sharing: np.ndarray, n_uavs: int, bandwidth_hz: float
) -> tuple[np.ndarray, np.ndarray]:
    """((K,) users sharing each UAV, (M,) rates in bit/s): UAV k's bandwidth split equally among
    the users with ``sharing`` associated to it, each getting ``B / n_k · log2(1 + SINR)``; 0 for
    a user not sharing."""
    n_k = np.bincount(best[sharing], minlength=n_uavs)
    rates = np.add(best_sinr, 1.0)
    np.log2(rates, out=rates)
    rates *= (bandwidth_hz / np.maximum(n_k, 1))[best]
    rates *= sharing
    return n_k, rates


@dataclass(frozen=True)
class SinrModel:
    """The settings of ``coverage.model: sinr`` as the slot uses them."""

    channel: Channel
    altitudes: tuple[float, ...]  # metres per level
    tx_dbm: float
    noise_mw: float
    bandwidth_hz: float
    reuse: int
    min_sinr_db: float | None  # exactly one of the two criteria
    min_rate_bps: float | None
    #: γ₀, linear: ``10^(min_sinr_db / 10)``, or ``2^(min_rate / B) − 1`` (set from the above)
    gamma0: float = field(init=False, repr=False)
    #: per tuple of flags (which UAVs are active): :func:`interference_matrix` and the flags as an
    #: array; per tuple of levels: the altitudes; computed on first use
    _mix: dict[tuple[bool, ...], tuple[np.ndarray, np.ndarray]] = field(
        default_factory=dict, init=False, repr=False, compare=False
    )
    _heights: dict[tuple[int, ...], np.ndarray] = field(
        default_factory=dict, init=False, repr=False, compare=False
    )

    def mix(self, active: tuple[bool, ...]) -> tuple[np.ndarray, np.ndarray]:
        """:func:`interference_matrix` of UAVs on channels ``i mod reuse`` with ``active``, and
        ``active`` as a bool array (do not edit them)."""
        m = self._mix.get(active)
        if m is None:
            on = np.array(active, dtype=bool)
            chans = np.arange(len(active)) % self.reuse
            m = self._mix[active] = (interference_matrix(chans, on), on)
        return m

    def heights(self, levels: tuple[int, ...]) -> np.ndarray:
        """(K,) the altitudes (metres) of UAVs at ``levels`` (do not edit it)."""
        h = self._heights.get(levels)
        if h is None:
            h = self._heights[levels] = np.array(
                [self.altitudes[lv] for lv in levels], dtype=np.float64
            )
        return h

    @classmethod
    def from_scenario(cls, scenario: Any) -> SinrModel | None:
        """The model of a validated scenario; None unless ``coverage.model: sinr``."""
        cov = scenario.coverage
        if cov.model != "sinr":
            return None
        return cls(
            channel=scenario.channel,
            altitudes=scenario.altitude_levels,
            tx_dbm=float(cov.tx_power_dbm),
            noise_mw=float(dbm_to_mw(cov.noise_total_dbm)),
            bandwidth_hz=float(cov.bandwidth_hz),
            reuse=int(cov.reuse),
            min_sinr_db=None if cov.min_sinr_db is None else float(cov.min_sinr_db),
            min_rate_bps=None if cov.min_rate_bps is None else float(cov.min_rate_bps),
        )

    def __post_init__(self) -> None:
        if self.min_sinr_db is not None:
            gamma0 = 10.0 ** (self.min_sinr_db / 10.0)
        else:
            assert self.min_rate_bps is not None
            gamma0 = math.expm1(self.min_rate_bps / self.bandwidth_hz * math.log(2.0))
        object.__setattr__(self, "gamma0", gamma0)

    def sharing(self, best_sinr: np.ndarray) -> np.ndarray:
        """(M,) bool: the users whose SINR reaches γ₀ (module docstring)."""
        return best_sinr >= self.gamma0


class SlotSinr:
    """One slot under SINR: the users each UAV covers (bitsets, UAV order), and for the reachable
    users (ascending index) their rate (bit/s) and whether they are covered.

    Under ``min_sinr_db`` nothing in the slot needs the rates: :func:`slot_sinr` leaves them
    for ``rates``' first use (``late``: :func:`served_rates`' arguments but the sharers, which
    are ``covered``), the same floats whenever they are asked for."""

    __slots__ = ("_late", "_rates", "cov", "covered")

    def __init__(
        self,
        cov: list[int],
        rates: np.ndarray | None,
        covered: np.ndarray,
        late: tuple[np.ndarray, np.ndarray, int, float] | None = None,
    ) -> None:
        if rates is None and late is None:
            raise ValueError("SlotSinr: give the rates or what computes them")
        self.cov, self.covered, self._rates, self._late = cov, covered, rates, late

    @property
    def rates(self) -> np.ndarray:
        """(M,) the reachable users' rates, bit/s."""
        if self._rates is None:
            assert self._late is not None
            best, best_s, n_uavs, bandwidth_hz = self._late
            self._rates = served_rates(best, best_s, self.covered, n_uavs, bandwidth_hz)[1]
            self._late = None
        return self._rates


def slot_sinr(
    model: SinrModel,
    snr_cov: list[int],
    uav_xy: np.ndarray,
    levels: list[int],
    active: list[bool],
    user_xy: np.ndarray,
    los_u: np.ndarray | None,
    los_of: Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray] | None = None,
) -> SlotSinr:
    """The slot's SINR coverage (module docstring) from the interference-free coverage
    ``snr_cov`` (K bitsets; an inactive UAV's is 0), the UAVs' ground points (K, 2) and levels,
    which UAVs transmit, the users' positions (N, 2) and the slot's LoS draws ((N,) or None);
    with buildings, ``los_of(uav_xy, altitudes, users)`` gives the (K, M) line of sight."""
    k, n = len(snr_cov), user_xy.shape[0]
    if not any(snr_cov):
        empty = np.zeros(0)
        return SlotSinr([0] * k, empty, empty.astype(bool))
    union = 0
    for c in snr_cov:
        union |= c
    idx = bools_of(union, n).nonzero()[0]  # the reachable users
    h = model.heights(tuple(levels))
    users = user_xy.take(idx, axis=0)  # user_xy[idx] (take: the same rows, cheaper)
    los = None if los_of is None else los_of(uav_xy, h, users)
    draws = None if los_u is None else los_u.take(idx)
    loss = pair_loss_db(uav_xy, h, users, model.channel, draws, los)
    mix, on_arr = model.mix(tuple(active))
    rx = rx_power_mw(model.tx_dbm, loss, out=loss)
    # sinr() without its inactive rows where every UAV transmits (the same floats)
    s = _sinr(rx, mix, model.noise_mw) if all(active) else sinr(rx, mix, on_arr, model.noise_mw)
    best, best_s = associate(s)
    sharing = model.sharing(best_s)
    # ... and in the UAV's SNR disk: each bitset tested, the covered bitsets built on the way
    out = [0] * k
    outside = False
    for user, uav in zip(idx[sharing].tolist(), best[sharing].tolist(), strict=True):
        bit = 1 << user
        if snr_cov[uav] & bit:
            out[uav] |= bit
        else:
            outside = True
    if outside:  # a rounding case (SINR ≤ SNR): the users outside their UAV's disk drop out
        disk = np.array([bools_of(c, n) for c in snr_cov])
        sharing &= disk[best, idx]
    if model.min_rate_bps is None:  # covered: the sharers (``out``); their rates on first use
        return SlotSinr(out, None, sharing, (best, best_s, k, model.bandwidth_hz))
    _, rates = served_rates(best, best_s, sharing, k, model.bandwidth_hz)
    covered = sharing & (rates >= model.min_rate_bps)
    return SlotSinr(_bitsets(k, idx, best, covered), rates, covered)


def _bitsets(k: int, idx: np.ndarray, best: np.ndarray, covered: np.ndarray) -> list[int]:
    """The users each of the K UAVs covers (bitsets) from the reachable users ``idx``, their
    UAV ``best`` and whether they are ``covered``."""
    out = [0] * k
    for user, uav in zip(idx[covered].tolist(), best[covered].tolist(), strict=True):
        out[uav] |= 1 << user
    return out


@dataclass
class SinrLog:
    """Per slot played: the reachable users' rates and which of them were covered (the
    episode's figures, from them: :meth:`figures`)."""

    slots: list[SlotSinr] = field(default_factory=list)

    def add(self, slot: SlotSinr) -> None:
        self.slots.append(slot)

    def figures(self) -> dict[str, float]:
        """``sum_rate_bps``: the mean over slots of the users' summed rate; ``rate_p5_bps``: the
        5th percentile (linear interpolation) of the rate over the reachable user-slots;
        ``outage``: the share of the reachable user-slots not covered. NaN where there is no
        slot, or no reachable user-slot."""
        rates = [slot.rates for slot in self.slots]
        t = len(rates)
        sum_rate = math.fsum([float(r.sum()) for r in rates]) / t if t else math.nan
        reachable = sum(r.size for r in rates)
        if not reachable:
            return {"sum_rate_bps": sum_rate, "rate_p5_bps": math.nan, "outage": math.nan}
        p5 = float(np.percentile(np.concatenate(rates), 5.0))
        covered = sum(int(np.count_nonzero(slot.covered)) for slot in self.slots)
        outage = 1.0 - covered / reachable
        return {"sum_rate_bps": sum_rate, "rate_p5_bps": p5, "outage": outage}
