"""Claims as tests on a sweep's cells: the statistics, their intervals across seeds, the verdict.

A :class:`Claim` names the (scenario, policy label) cells it needs and computes an
:class:`Estimate` from the finished ones (:data:`Data`, :func:`claim_data`); the labels are those
of ``sweeps/paper.yaml`` (:data:`LABELS`; ``dqn-paper``: the paper's CNN and hyperparameters,
the DQN the paper's claims are about; ``dqn-default``: ours). The paper's claims themselves are
in :mod:`.paper_claims`.

Statistics (:func:`ratio`, :func:`diff`, :func:`level`, :func:`across`, :func:`mean_ratio`):
per cell its mean over the evaluation episodes; per claim a statistic of the means across seeds
(a ratio or a difference of two policies' means, or one policy's mean) with a 95 % percentile
bootstrap interval over seeds (:func:`.stats.bootstrap_statistic`). Two policies of one
seed meet the same episodes, so their seeds are resampled together (paired); two scenarios are
resampled independently. Seeds where a value is undefined (a delay when no episode covered
anyone) are left out of that claim. :func:`verdict`: *holds* when the whole interval lies in
the set of values the paper claims, *does not hold* when it lies wholly outside,
*inconclusive* when it straddles the set's edge; with one seed the estimate alone decides. A
claim about what never happens (:func:`never_all`: "greedy never covers all 100 users") is an
exact count over every episode of every seed.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from .celldata import CellData
from .stats import bootstrap_statistic

__all__ = [
    "DQNS",
    "LABELS",
    "PRIMARY",
    "SCENARIOS",
    "Claim",
    "Data",
    "Estimate",
    "Interval",
    "claim_data",
    "mean_estimate",
    "across",
    "diff",
    "level",
    "mean_ratio",
    "never_all",
    "ratio",
    "verdict",
]

LV4, LV8 = "paper/large_var_k4", "paper/large_var_k8"
SV4, SV8 = "paper/small_var_k4", "paper/small_var_k8"
MB4, MB8 = "paper/mobile_k4", "paper/mobile_k8"
SCENARIOS = (LV4, LV8, SV4, SV8, MB4, MB8)
#: Policy labels of the paper sweep, in table order.
LABELS = ("dqn-paper", "dqn-default", "dqn-rnn", "greedy", "random", "oracle")
#: The DQN the paper's claims are about, then ours; what each is.
DQNS = {
    "dqn-paper": "the paper's DQN (`dqn-paper`: its CNN and hyperparameters)",
    "dqn-default": "our default DQN (`dqn-default`: an MLP, our preset)",
}

#: The DQN whose claims decide whether a sweep is a reproduction at all.
PRIMARY = "dqn-paper"

Data = dict[tuple[str, str], dict[int, CellData]]
#: A cell group a claim needs: (scenario name, policy label).
Need = tuple[str, str]


@dataclass(frozen=True)
class Interval:
    """A set of values on the real line: from ``low`` to ``high``, each end open or closed."""

    low: float = -math.inf
    high: float = math.inf
    low_open: bool = False
    high_open: bool = False

    def contains(self, x: float) -> bool:
        above = x > self.low if self.low_open else x >= self.low
        below = x < self.high if self.high_open else x <= self.high
        return above and below

    def disjoint(self, lo: float, hi: float) -> bool:
        """Whether [lo, hi] misses the set entirely."""
        left = hi < self.low or (hi == self.low and self.low_open)
        right = lo > self.high or (lo == self.high and self.high_open)
        return left or right

    def text(self, digits: int) -> str:
        f = f"{{:.{digits}f}}"
        if self.low == self.high:
            return "= " + f.format(self.low)
        if math.isinf(self.high):
            return ("> " if self.low_open else "≥ ") + f.format(self.low)
        if math.isinf(self.low):
            return ("< " if self.high_open else "≤ ") + f.format(self.high)
        a = "(" if self.low_open else "["
        b = ")" if self.high_open else "]"
        return f"in {a}{f.format(self.low)}, {f.format(self.high)}{b}"


@dataclass(frozen=True)
class Estimate:
    """Our value of a claim's statistic: the estimate, its interval and the seeds it used."""

    value: float
    low: float
    high: float
    seeds: int
    exact: bool = False
    """An exact observation (a count over every episode), not an estimate: no interval."""
    note: str = ""


@dataclass(frozen=True)
class Claim:
    """One claim of the paper: where, what it says, what we test and how we compute it."""

    figure: str
    scenario: str
    paper: str
    test: str
    claimed: Interval
    needs: tuple[Need, ...]
    compute: Callable[[Data], Estimate | None]
    digits: int = 2


def verdict(est: Estimate | None, claimed: Interval) -> str:
    """The verdict on one claim (module docstring)."""
    if est is None:
        return "pending (cells not finished)"
    if math.isnan(est.value):
        return "undefined"
    if est.exact or math.isnan(est.low):
        ok = "holds" if claimed.contains(est.value) else "does not hold"
        return ok if est.exact else f"{ok} (one seed: no interval)"
    if claimed.contains(est.low) and claimed.contains(est.high):
        return "holds"
    if claimed.disjoint(est.low, est.high):
        return "does not hold"
    return "inconclusive (the interval reaches past the claimed bound)"


# ----------------------------------------------------------------------------- statistics
_METRICS: dict[str, Callable[[CellData], float]] = {
    "users": lambda d: d.users_mean,
    "p_all": lambda d: d.p_all,
    "delay": lambda d: d.delay_mean,
    "max_users": lambda d: d.max_users,
}


def _paired(data: Data, scn: str, labels: Sequence[str], metric: str) -> list[np.ndarray] | None:
    """Per label, the metric of the seeds every label finished and where it is defined, in seed
    order (empty arrays: none defined); None when no seed is finished by every label."""
    per = [data.get((scn, lab), {}) for lab in labels]
    seeds = sorted(set.intersection(*(set(p) for p in per)))
    if not seeds:
        return None
    get = _METRICS[metric]
    rows = [[get(p[s]) for p in per] for s in seeds]
    rows = [r for r in rows if not any(math.isnan(v) for v in r)]
    return [np.asarray([r[i] for r in rows], dtype=np.float64) for i in range(len(labels))]


def _estimate(groups: list[list[np.ndarray]], stat: Callable[..., np.ndarray]) -> Estimate:
    if any(g[0].size == 0 for g in groups):  # finished, but undefined (no delay anywhere)
        return Estimate(math.nan, math.nan, math.nan, seeds=0)
    value, lo, hi = bootstrap_statistic(groups, stat)
    return Estimate(value, lo, hi, seeds=min(g[0].size for g in groups))


def ratio(metric: str, scn: str, a: str, b: str) -> tuple[tuple[Need, ...], Callable]:
    def f(data: Data) -> Estimate | None:
        v = _paired(data, scn, (a, b), metric)
        return None if v is None else _estimate([v], lambda x, y: x / y)

    return ((scn, a), (scn, b)), f


def diff(metric: str, scn: str, a: str, b: str) -> tuple[tuple[Need, ...], Callable]:
    def f(data: Data) -> Estimate | None:
        v = _paired(data, scn, (a, b), metric)
        return None if v is None else _estimate([v], lambda x, y: x - y)

    return ((scn, a), (scn, b)), f


def level(metric: str, scn: str, a: str) -> tuple[tuple[Need, ...], Callable]:
    def f(data: Data) -> Estimate | None:
        v = _paired(data, scn, (a,), metric)
        return None if v is None else _estimate([v], lambda x: x)

    return ((scn, a),), f


def across(metric: str, lab: str, s1: str, s2: str) -> tuple[tuple[Need, ...], Callable]:
    """``lab``'s metric on ``s2`` minus on ``s1`` (independent seeds)."""

    def f(data: Data) -> Estimate | None:
        v1, v2 = _paired(data, s1, (lab,), metric), _paired(data, s2, (lab,), metric)
        if v1 is None or v2 is None:
            return None
        return _estimate([v1, v2], lambda x, y: y - x)

    return ((s1, lab), (s2, lab)), f


def mean_ratio(scns: Sequence[str], a: str, b: str) -> tuple[tuple[Need, ...], Callable]:
    """The mean over ``scns`` of ``a`` / ``b`` users (seeds paired within, independent across)."""

    def f(data: Data) -> Estimate | None:
        groups = [_paired(data, s, (a, b), "users") for s in scns]
        if any(g is None for g in groups):
            return None

        def stat(*m: np.ndarray) -> np.ndarray:
            return np.mean([m[i] / m[i + 1] for i in range(0, len(m), 2)], axis=0)

        return _estimate([g for g in groups if g is not None], stat)

    return tuple(n for s in scns for n in ((s, a), (s, b))), f


def never_all(scn: str, lab: str) -> tuple[tuple[Need, ...], Callable]:
    """Episodes (of every seed) in which ``lab`` covered all N users: an exact count."""

    def f(data: Data) -> Estimate | None:
        cells = list(data.get((scn, lab), {}).values())
        if not cells:
            return None
        hits = sum(int(d.covered_all.sum()) for d in cells)
        total = sum(int(d.distinct_users.size) for d in cells)
        note = f"{hits} of {total} episodes"
        return Estimate(float(hits), math.nan, math.nan, len(cells), exact=True, note=note)

    return ((scn, lab),), f


def claim_data(data: Sequence[CellData]) -> Data:
    """The finished one-UAV cells ``data`` by (scenario, label), then by seed."""
    out: Data = {}
    for d in data:
        if d.cell.n_uavs == 1:
            out.setdefault((d.cell.scenario_name, d.cell.label), {})[d.cell.seed] = d
    return out


def mean_estimate(data: Data, scn: str, label: str, metric: str = "users") -> Estimate | None:
    """``label``'s mean ``metric`` on ``scn`` across its seeds, with its interval (None: none
    finished)."""
    return level(metric, scn, label)[1](data)
