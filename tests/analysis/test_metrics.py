"""Statistics over episodes (uavmulti.analysis.metrics), by hand and against scipy."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy import stats

from uavmulti.analysis.metrics import ccdf, cdf, defined, mean_ci95, wilson_ci95


def test_ccdf_by_hand():
    # U over 4 episodes: 0, 2, 2, 3 with N = 3 -> Pr(U > n) for n = 0..3
    assert ccdf([0, 2, 2, 3], 3).tolist() == [0.75, 0.75, 0.25, 0.0]
    assert np.isnan(ccdf([], 2)).all() and len(ccdf([], 2)) == 3


def test_cdf_is_strictly_below_over_all_episodes():
    # 6 episodes, two undefined (NaN and None): the denominator stays 6
    c = cdf([3.0, 1.0, 2.0, 2.0, float("nan"), None])
    assert c.x.tolist() == [1.0, 2.0, 3.0]  # the support: defined values only
    assert c.p.tolist() == [0.0, 1 / 6, 3 / 6]  # Pr(D < d), strictly below
    assert (c.undefined, c.episodes) == (2, 6)
    # just above the largest value: every defined episode, never the undefined ones
    assert cdf([3.0, 1.0, 2.0, 2.0, float("nan"), None], at=[3.5, 100.0]).p.tolist() == [
        4 / 6,
        4 / 6,
    ]


def test_cdf_edge_cases():
    c = cdf([float("nan")])
    assert c.x.size == 0 and c.p.size == 0 and (c.undefined, c.episodes) == (1, 1)
    assert cdf([float("nan")], at=[1.0, 5.0]).p.tolist() == [0.0, 0.0]
    c = cdf([])
    assert c.x.size == 0 and (c.undefined, c.episodes) == (0, 0)
    assert np.isnan(cdf([], at=[1.0]).p).all()
    assert cdf([2.0, 2.0]).p.tolist() == [0.0]


@given(
    st.lists(
        st.one_of(st.none(), st.just(math.nan), st.integers(1, 8).map(float)),
        min_size=1,
        max_size=30,
    ),
    st.lists(st.floats(0, 10), max_size=10),
)
def test_cdf_matches_its_definition(values, at):
    c = cdf(values, at=at)
    n = len(values)
    for x, p in zip(at, c.p, strict=True):
        below = sum(1 for v in values if v is not None and not math.isnan(v) and v < x)
        assert p == below / n
    assert c.undefined == sum(1 for v in values if v is None or math.isnan(v))


def test_defined_keeps_order_and_drops_undefined():
    assert defined([2.0, None, math.nan, 1, 0.5]).tolist() == [2.0, 1.0, 0.5]


@given(st.lists(st.floats(-1e3, 1e3), min_size=2, max_size=50))
def test_mean_ci95_against_scipy(values):
    m, h = mean_ci95(values)
    x = np.asarray(values)
    assert m == pytest.approx(x.mean(), abs=1e-9)
    if x.std() == 0:
        assert h == pytest.approx(0.0, abs=1e-9)
        return
    lo, hi = stats.t.interval(0.95, len(x) - 1, loc=x.mean(), scale=stats.sem(x))
    assert h == pytest.approx((hi - lo) / 2, rel=1e-9, abs=1e-9)


def test_mean_ci95_edge_cases():
    m, h = mean_ci95([float("nan"), 2.0, 4.0, None])
    assert m == 3.0
    assert h == pytest.approx(stats.t.ppf(0.975, 1) * np.std([2.0, 4.0], ddof=1) / math.sqrt(2))
    m, h = mean_ci95([5.0])
    assert m == 5.0 and math.isnan(h)
    assert all(math.isnan(v) for v in mean_ci95([]))


def test_wilson_ci95_against_scipy():
    for k, n in ((0, 10), (3, 10), (10, 10), (17, 50)):
        lo, hi = wilson_ci95(k, n)
        ci = stats.binomtest(k, n).proportion_ci(0.95, method="wilson")
        assert lo == pytest.approx(ci.low, abs=1e-12) and hi == pytest.approx(ci.high, abs=1e-12)
    assert wilson_ci95(0, 10)[0] == 0.0 and wilson_ci95(10, 10)[1] == 1.0
    assert all(math.isnan(v) for v in wilson_ci95(0, 0))


def test_cdf_at_integer_points_is_evaluated_as_floats() -> None:
    """``at`` given as integers: F at those points, the points returned as float64 like the
    support."""
    f = cdf([1.0, 2.0, 2.0, None], at=[1, 2, 3])
    assert f.x.dtype == np.float64 and f.x.tolist() == [1.0, 2.0, 3.0]
    assert f.p.tolist() == [0.0, 0.25, 0.75]
