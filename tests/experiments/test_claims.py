"""The claims' estimates and intervals on hand-made cells, against scipy's paired percentile
bootstrap and by hand (the claims' verdict rules themselves: test_sweep_reproduction.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from test_stats import scipy_percentile

from uavmulti.experiments.celldata import CellData
from uavmulti.experiments.cells import Cell
from uavmulti.experiments.claims import (
    Interval,
    across,
    claim_data,
    diff,
    level,
    mean_estimate,
    mean_ratio,
    never_all,
    ratio,
    verdict,
)

SCN, OTHER = "paper/large_var_k4", "paper/small_var_k4"


def _cell(scn: str, label: str, seed: int, users: list[int], delay: float = 5.0) -> CellData:
    cell = Cell(f"{scn}-{label}-{seed}", scn, scn, 1, None, label, label, seed, len(users), 0)
    u = np.asarray(users, dtype=np.int64)
    return CellData(cell, 10, 67, u, np.full(u.size, delay), None)


def _data(per_label: dict[tuple[str, str], list[list[int]]]):
    return claim_data(
        [
            _cell(scn, lab, s, users)
            for (scn, lab), seeds in per_label.items()
            for s, users in enumerate(seeds)
        ]
    )


# per seed: greedy's and random's episodes (their means are the paired values)
GREEDY = [[9, 9], [6, 7], [8, 8], [10, 9], [5, 5], [9, 10], [7, 7]]
RANDOM = [[6, 6], [6, 6], [6, 7], [8, 8], [4, 5], [7, 7], [3, 4]]


def _scipy_paired(a, b, statistic, level=0.95):
    return scipy_percentile((np.asarray(a), np.asarray(b)), statistic, level, paired=True)


def test_ratio_claim_is_scipy_paired_percentile_at_95_percent() -> None:
    data = _data({(SCN, "greedy"): GREEDY, (SCN, "random"): RANDOM})
    needs, f = ratio("users", SCN, "greedy", "random")
    assert needs == ((SCN, "greedy"), (SCN, "random"))
    est = f(data)
    a = [np.mean(x) for x in GREEDY]
    b = [np.mean(x) for x in RANDOM]
    assert est.value == pytest.approx(np.mean(a) / np.mean(b)) and est.seeds == 7

    def r(x: np.ndarray, y: np.ndarray, axis: int = -1) -> np.ndarray:
        return x.mean(axis=axis) / y.mean(axis=axis)

    assert (est.low, est.high) == pytest.approx(_scipy_paired(a, b, r), rel=1e-12)
    lo90, hi90 = _scipy_paired(a, b, r, 0.90)
    assert est.low < lo90 and est.high > hi90  # the 95 % interval, wider than the 90 % one


def test_diff_and_level_claims_by_hand() -> None:
    # greedy covers exactly 2 more than random on every seed: the paired difference is 2 in
    # every resample; random's mean over 16 seeds of 0 or 1 user has the binomial interval
    rand = [[0]] * 9 + [[1]] * 7
    greedy = [[u[0] + 2] for u in rand]
    data = _data({(SCN, "greedy"): greedy, (SCN, "random"): rand})
    est = diff("users", SCN, "greedy", "random")[1](data)
    assert (est.value, est.low, est.high, est.seeds) == pytest.approx((2.0, 2.0, 2.0, 16))
    est = level("users", SCN, "random")[1](data)
    assert (est.value, est.low, est.high) == pytest.approx((7 / 16, 3 / 16, 11 / 16))
    assert mean_estimate(data, SCN, "random") == est
    # the verdicts these intervals give, at the edge of the claimed sets
    assert verdict(est, Interval(3 / 16, 11 / 16)) == "holds"
    assert verdict(est, Interval(0.2, 1.0)).startswith("inconclusive")


def test_across_and_mean_ratio_claims_resample_scenarios_independently() -> None:
    rand = [[0]] * 9 + [[1]] * 7
    data = _data(
        {
            (SCN, "greedy"): [[4]] * 16,
            (OTHER, "greedy"): [[u[0] + 4] for u in rand],
            (SCN, "random"): [[2]] * 16,
            (OTHER, "random"): [[2]] * 16,
        }
    )
    # OTHER minus SCN for greedy: SCN is constant, so the interval is OTHER's, shifted by -4
    est = across("users", "greedy", SCN, OTHER)[1](data)
    assert (est.value, est.low, est.high) == pytest.approx((7 / 16, 3 / 16, 11 / 16))
    # mean over the two scenarios of greedy / random: (4/2 + (4 + K/16)/2) / 2
    needs, f = mean_ratio((SCN, OTHER), "greedy", "random")
    assert len(needs) == 4
    est = f(data)
    assert est.value == pytest.approx((2 + (4 + 7 / 16) / 2) / 2)
    assert (est.low, est.high) == pytest.approx(
        ((2 + (4 + 3 / 16) / 2) / 2, (2 + (4 + 11 / 16) / 2) / 2)
    )


def test_claims_pending_undefined_and_exact() -> None:
    data = _data({(SCN, "greedy"): GREEDY})
    assert ratio("users", SCN, "greedy", "random")[1](data) is None  # random not finished
    assert across("users", "greedy", SCN, OTHER)[1](data) is None
    assert mean_ratio((SCN,), "greedy", "random")[1](data) is None
    # one seed: an estimate without interval
    one = _data({(SCN, "greedy"): GREEDY[:1]})
    est = level("users", SCN, "greedy")[1](one)
    assert est.value == 9.0 and math.isnan(est.low) and est.seeds == 1
    # a delay undefined on every seed
    nan = claim_data([_cell(SCN, "greedy", s, [1], delay=math.nan) for s in range(3)])
    est = level("delay", SCN, "greedy")[1](nan)
    assert math.isnan(est.value) and est.seeds == 0
    assert verdict(est, Interval()) == "undefined"
    # "never covers all N users": an exact count over every episode of every seed
    full = _data({(SCN, "greedy"): [[10, 9], [9, 10], [3, 3]]})
    est = never_all(SCN, "greedy")[1](full)
    assert (est.value, est.seeds, est.exact, est.note) == (2.0, 3, True, "2 of 6 episodes")
    assert math.isnan(est.low) and math.isnan(est.high)
    assert verdict(est, Interval(0.0, 0.0)) == "does not hold"
    assert never_all(SCN, "random")[1](full) is None
