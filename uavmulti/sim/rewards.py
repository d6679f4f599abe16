"""The reward of one slot for K UAVs (the paper's Eq. 1, extended to a team), as pure functions.

    r_t = ΔN_t + g·V_t + F_t + p_t (+ an overlap term, beyond the paper; 0 by default)

Every term and its credit rule with several UAVs is described in ``docs/model.md``; the terms keep
their names (:data:`TERM_NAMES`) in the env's ``info``.

Sets of users are bitsets (:mod:`uavmulti.sim.bitsets`). The cumulative coverage counts c_n (for
Jain's index) are kept *bit-sliced* in a :class:`Tally`: bit j of c_n is bit n of ``planes[j]``,
so Σ_{n∈C} c_n = Σ_j 2^j·|C ∧ planes[j]| and adding 1 to every c_n of a set is a ripple-carry over
the planes. With s = Σ c_n and s2 = Σ c_n², a slot covering the set C gives s' = s + |C| and
s2' = s2 + 2·Σ_{n∈C} c_n + |C| (:meth:`Tally.moments_after`, the one place this is written), and
F = s'² / (N·s2').

:func:`slot_rewards` is the one place the reward is computed: the world's step and the greedy
look-ahead (:func:`candidate_totals`) both call it.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal, NamedTuple

import numpy as np

from ..scenario import RewardConfig
from .bitsets import bits_of, bools_of

__all__ = [
    "TERM_NAMES",
    "RewardCoefficients",
    "SlotRewards",
    "Tally",
    "bits_of",
    "bools_of",
    "credit_new_users",
    "jain_index",
    "overlap_flags",
    "slot_rewards",
    "candidate_totals",
]

#: The names of the reward terms, as they appear in ``info``.
TERM_NAMES = ("new_users", "new_point", "fairness", "penalty", "overlap")


@dataclass(frozen=True)
class RewardCoefficients:
    """Every coefficient of the reward, by name: a scenario's ``reward`` section as plain values.
    No defaults here: they live in the schema (:class:`~uavmulti.scenario.RewardConfig`;
    ``from_config(RewardConfig())`` gives them)."""

    new_point_bonus: float  # g
    out_of_area_penalty: float  # P
    fairness: bool
    mode: Literal["individual", "team"]
    overlap_penalty: float

    @classmethod
    def from_config(cls, cfg: RewardConfig) -> RewardCoefficients:
        return cls(
            new_point_bonus=cfg.new_point_bonus,
            out_of_area_penalty=cfg.out_of_area_penalty,
            fairness=cfg.fairness,
            mode=cfg.mode,
            overlap_penalty=cfg.overlap_penalty,
        )


def _increment(planes: tuple[int, ...], users: int) -> tuple[int, ...]:
    """Bit-sliced +1 on every count of ``users``."""
    out = list(planes)
    carry = users
    j = 0
    while carry:
        if j == len(out):
            out.append(carry)
            break
        p = out[j]
        out[j] = p ^ carry
        carry &= p
        j += 1
    return tuple(out)


def jain_index(s: float, s2: float, n_users: int) -> float:
    """Jain's index (Σc)² / (N·Σc²) from s = Σc and s2 = Σc²; 0 while nobody was covered."""
    return (s * s) / (n_users * s2) if s2 > 0 else 0.0


class Tally(NamedTuple):
    """Cumulative coverage of an episode (immutable: :meth:`add` returns a new tally).

    ``covered``: users covered in some slot; ``planes``: the counts c_n, bit-sliced;
    ``s`` = Σ c_n; ``s2`` = Σ c_n².
    """

    n_users: int
    covered: int = 0
    planes: tuple[int, ...] = ()
    s: int = 0
    s2: int = 0

    def sum_counts(self, users: int) -> int:
        """Σ_{n ∈ users} c_n."""
        total = 0
        j = 0
        for p in self.planes:
            total += (users & p).bit_count() << j
            j += 1
        return total

    def moments_after(self, users: int) -> tuple[int, int]:
        """(s', s2'): Σ c_n and Σ c_n² after one more slot covering the set ``users``."""
        m = users.bit_count()
        return self.s + m, self.s2 + 2 * self.sum_counts(users) + m

    def jain_after(self, users: int) -> float:
        """F after one more slot covering the set ``users`` (the tally itself is not built)."""
        s, s2 = self.moments_after(users)
        return jain_index(s, s2, self.n_users)

    def after(self, users: int) -> tuple[float, Tally]:
        """(F, the tally) after a slot in which the set ``users`` was covered by at least one UAV."""
        if not users:
            return self.jain, self
        s, s2 = self.moments_after(users)
        tally = Tally(self.n_users, self.covered | users, _increment(self.planes, users), s, s2)
        return jain_index(s, s2, self.n_users), tally

    def add(self, users: int) -> Tally:
        """The tally after a slot in which the set ``users`` was covered (by at least one UAV)."""
        return self.after(users)[1]

    @property
    def jain(self) -> float:
        return jain_index(self.s, self.s2, self.n_users)

    def counts(self) -> np.ndarray:
        """c_n as an (N,) int64 array."""
        c = np.zeros(self.n_users, dtype=np.int64)
        for j, p in enumerate(self.planes):
            c += bools_of(p, self.n_users).astype(np.int64) << j
        return c


# ------------------------------------------------------------------------------- terms
def _exactly(planes: Sequence[int], j: int, within: int) -> int:
    """Users of ``within`` whose bit-sliced count equals j."""
    if j >> len(planes):
        return 0
    m = within
    for b, p in enumerate(planes):
        m &= p if (j >> b) & 1 else ~p
    return m


def credit_new_users(cov: Sequence[int], newly: int, mode: str) -> list[float]:
    """ΔN per UAV from each UAV's coverage bitset and the newly covered users.

    ``individual``: each new user is split equally among the UAVs covering it this slot;
    ``team``: every UAV gets the team's total.
    """
    k = len(cov)
    if mode == "team":
        return [float(newly.bit_count())] * k
    if k == 1:
        return [float((cov[0] & newly).bit_count())]
    hits, own, total = [], [], 0  # one loop (a comprehension per list costs more, K small)
    for c in cov:
        h = c & newly
        n = h.bit_count()
        hits.append(h)
        own.append(float(n))
        total += n
    if total == newly.bit_count():  # no new user shared: each UAV keeps its own (the
        return own  # general split below gives 0.0 + c / 1, the same)
    planes: tuple[int, ...] = ()
    for h in hits:
        planes = _increment(planes, h)
    out = [0.0] * k
    for j in range(1, k + 1):
        m = _exactly(planes, j, newly)
        if m:
            for i, h in enumerate(hits):
                c = (h & m).bit_count()
                if c:
                    out[i] += c / j
    return out


def overlap_flags(points: Sequence[int]) -> list[bool]:
    """Hover-point ids of K UAVs -> for each, whether another UAV hovers at the same point."""
    if len(points) < 2:
        return [False] * len(points)
    seen: dict[int, int] = {}
    for p in points:
        seen[p] = seen.get(p, 0) + 1
    return [seen[p] > 1 for p in points]


class SlotRewards(NamedTuple):
    """Reward terms of one slot, one entry per UAV; ``total`` is their sum."""

    total: list[float]
    new_users: list[float]
    new_point: list[float]
    fairness: list[float]
    penalty: list[float]
    overlap: list[float]
    covered_now: int  # bitset: covered by at least one UAV this slot
    newly: int  # bitset: covered for the first time this slot
    jain: float  # F_t, whether or not it enters the reward
    tally: Tally | None = None  # the tally after this slot (``tally.add(covered_now)``)


def slot_rewards(
    cov: Sequence[int],
    new_point: Sequence[bool],
    out_of_area: Sequence[bool],
    overlap: Sequence[bool] | None,
    tally: Tally,
    coef: RewardCoefficients,
) -> SlotRewards:
    """All reward terms of one slot for K UAVs.

    Args:
        cov: K bitsets, the users each UAV covers in this slot.
        new_point: K flags V_t, the UAV's hover point was not hovered by any UAV in an earlier slot.
        out_of_area: K flags, the UAV's action tried to leave the area (p_t = P).
        overlap: K flags (another UAV at the same point), or None for no overlap term.
        tally: the coverage so far (before this slot).
        coef: the coefficients.

    The returned ``tally`` is the tally after the slot (the env keeps it), computed with the same
    Σ c_n as F_t. One UAV takes a shortcut with the same floating-point operations in the same
    order (ΔN = |cov ∧ ¬covered| in both credit modes).
    """
    g, pen, ovp = coef.new_point_bonus, coef.out_of_area_penalty, coef.overlap_penalty
    k = len(cov)
    if k == 1:
        now = cov[0]
        newly = now & ~tally.covered
        nu = float(newly.bit_count())
        jain, after = tally.after(now)
        f = jain if coef.fairness else 0.0
        v = g if new_point[0] else 0.0
        p = pen if out_of_area[0] else 0.0
        o = ovp if overlap is not None and overlap[0] else 0.0
        return SlotRewards([nu + v + f + p + o], [nu], [v], [f], [p], [o], now, newly, jain, after)
    now = 0
    for c in cov:
        now |= c
    newly = now & ~tally.covered
    new_users = credit_new_users(cov, newly, coef.mode)
    jain, after = tally.after(now)
    f = jain if coef.fairness else 0.0
    v, p, o, total = [], [], [], []  # one loop (a comprehension per list costs more, K small)
    for nu, npt, out, ov in zip(
        new_users, new_point, out_of_area, overlap or (False,) * k, strict=True
    ):
        vi, pi, oi = g if npt else 0.0, pen if out else 0.0, ovp if ov else 0.0
        v.append(vi)
        p.append(pi)
        o.append(oi)
        total.append(nu + vi + f + pi + oi)
    return SlotRewards(total, new_users, v, [f] * k, p, o, now, newly, jain, after)


def candidate_totals(
    cov: Sequence[int],
    new_point: Sequence[bool],
    out_of_area: Sequence[bool],
    nodes: Sequence[int],
    cand_cov: Sequence[int],
    cand_new_point: Sequence[bool],
    cand_out: Sequence[bool],
    cand_nodes: Sequence[int],
    tally: Tally,
    coef: RewardCoefficients,
) -> list[float]:
    """``slot_rewards(...).total[-1]`` for each candidate of one more UAV, beside K fixed ones.

    The fixed UAVs are given as in :func:`slot_rewards` (``nodes``: their hover-point ids, for
    the overlap term); candidate c adds a UAV with ``cand_cov[c]``, ``cand_new_point[c]``,
    ``cand_out[c]`` at ``cand_nodes[c]``. The greedy baselines score their nine actions with it.
    It is :func:`slot_rewards` term by term (the tests check it), with the fixed UAVs' share of
    the work done once.
    """
    if cov:
        totals = []
        for c, npt, out, node in zip(cand_cov, cand_new_point, cand_out, cand_nodes, strict=True):
            ov = overlap_flags([*nodes, node]) if coef.overlap_penalty else None
            r = slot_rewards([*cov, c], [*new_point, npt], [*out_of_area, out], ov, tally, coef)
            totals.append(r.total[-1])
        return totals
    # one UAV alone: ΔN = |c ∧ ¬covered| in both modes; no overlap. F is memoised per distinct
    # candidate set (out-of-area candidates repeat `stay`); an empty set leaves F = tally.jain and
    # ΔN = 0. The float operations are those of slot_rewards, in its order.
    g, pen, fair = coef.new_point_bonus, coef.out_of_area_penalty, coef.fairness
    not_cov = ~tally.covered
    jain0 = tally.jain
    jain_memo: dict[int, float] = {}
    totals = []
    for c, npt, out in zip(cand_cov, cand_new_point, cand_out, strict=True):
        if c:
            r = float((c & not_cov).bit_count())
            if npt:
                r += g
            if fair:
                f = jain_memo.get(c)
                if f is None:
                    f = jain_memo[c] = tally.jain_after(c)
                r += f
        else:
            r = g if npt else 0.0  # 0.0 + g == g exactly
            if fair:
                r += jain0
        if out:
            r += pen
        totals.append(r)
    return totals
