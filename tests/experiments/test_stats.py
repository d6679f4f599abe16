"""The statistics across seeds against hand-worked cases and an independent implementation.

The interquartile mean is checked against ``scipy.stats.trim_mean(x, 0.25)``; the percentile
bootstrap intervals against ``scipy.stats.bootstrap(method="percentile")`` fed the same
generator (same seed, same number of resamples: scipy draws the indices the same way, one
``integers(0, n, (resamples, n))`` per sample in order), so the two agree to rounding, and
against exact binomial cases: the resampled mean of n values of which m are 1 is K / n with
K ~ Binomial(n, m / n), so the percentile interval is known by hand wherever the quantile falls
well inside one atom of that distribution.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy import stats as sps

from uavmulti.experiments import stats
from uavmulti.experiments.stats import (
    BOOTSTRAP,
    bootstrap_ci,
    bootstrap_statistic,
    iqm,
    stratified_bootstrap_ci,
)

ASYMMETRIC = [3.0, 4.0, 4.0, 5.0, 6.0, 9.0, 15.0, 40.0]  # a long right tail


def scipy_percentile(data, statistic, level=0.95, paired=False):
    """scipy's percentile interval with the project's generator and number of resamples."""
    res = sps.bootstrap(
        data,
        statistic,
        n_resamples=BOOTSTRAP,
        method="percentile",
        confidence_level=level,
        paired=paired,
        vectorized=True,
        rng=np.random.default_rng(stats._SEED),
    )
    return res.confidence_interval.low, res.confidence_interval.high


# ----------------------------------------------------------------------------- IQM
def test_iqm_by_hand_on_asymmetric_values() -> None:
    assert iqm([1, 2, 3, 10]) == 2.5  # int(4 / 4) = 1 cut at each end: mean(2, 3)
    assert iqm([10, 1, 3, 2]) == 2.5  # order does not matter
    assert iqm([1, 2, 3, 4, 5, 6, 7, 100]) == 4.5  # 2 cut at each end: mean(3, 4, 5, 6)
    assert iqm([1, 2, 3]) == 2.0  # int(3 / 4) = 0: nothing cut
    assert iqm([7.0]) == 7.0
    assert math.isnan(iqm([]))


@given(
    st.lists(st.floats(-1e6, 1e6, allow_nan=False, allow_infinity=False), min_size=1, max_size=40)
)
def test_iqm_is_scipy_trim_mean_a_quarter(values: list[float]) -> None:
    assert iqm(values) == pytest.approx(sps.trim_mean(values, 0.25), rel=1e-9, abs=1e-6)


@pytest.mark.parametrize("n", range(1, 13))
def test_iqm_matches_trim_mean_for_every_small_size(n: int) -> None:
    x = [float(2**i) for i in range(n)]  # skewed: each trim gives its own mean
    assert iqm(x) == pytest.approx(sps.trim_mean(x, 0.25), rel=1e-12)


# ----------------------------------------------------------------------------- bootstrap
@pytest.mark.parametrize(
    ("zeros", "ones", "ci95", "ci90"),
    [
        # K ~ Bin(8, 1/2): P(K <= 0) = 1/256, P(K <= 1) = 9/256 = 0.035, P(K <= 2) = 0.145:
        # the 2.5 % quantile is K = 1, the 5 % quantile K = 2; symmetrically at the top.
        (4, 4, (1 / 8, 7 / 8), (2 / 8, 6 / 8)),
        # asymmetric: K ~ Bin(16, 7/16): P(K <= 2) = 0.015, P(K <= 3) = 0.065,
        # P(K <= 9) = 0.939, P(K <= 10) = 0.986, P(K <= 11) = 0.996
        (9, 7, (3 / 16, 11 / 16), (4 / 16, 10 / 16)),
    ],
)
def test_bootstrap_ci_on_binary_values_by_hand(
    zeros: int, ones: int, ci95: tuple[float, float], ci90: tuple[float, float]
) -> None:
    values = [0.0] * zeros + [1.0] * ones
    assert bootstrap_ci(values) == pytest.approx(ci95)  # the default level is 95 %
    assert bootstrap_ci(values, level=0.95) == pytest.approx(ci95)
    assert bootstrap_ci(values, level=0.90) == pytest.approx(ci90)
    assert stratified_bootstrap_ci([values]) == pytest.approx(ci95)


@pytest.mark.parametrize("level", [0.95, 0.90, 0.5])
@pytest.mark.parametrize(
    "values", [ASYMMETRIC, [10.0, 10.0, 12.0, 15.0, 10.0, 11.0], [0.0, 1.0, 1.0, 1.0, 1.0]]
)
def test_bootstrap_ci_isscipy_percentile(values: list[float], level: float) -> None:
    expected = scipy_percentile((values,), np.mean, level)
    assert bootstrap_ci(values, level) == pytest.approx(expected, rel=1e-12)


def test_bootstrap_ci_default_is_scipy_at_95_percent() -> None:
    lo, hi = bootstrap_ci(ASYMMETRIC)
    assert (lo, hi) == pytest.approx(scipy_percentile((ASYMMETRIC,), np.mean), rel=1e-12)
    lo90, hi90 = scipy_percentile((ASYMMETRIC,), np.mean, 0.90)
    assert lo < lo90 and hi > hi90  # and not the narrower 90 % one
    assert lo < float(np.mean(ASYMMETRIC)) < hi
    # the long tail: the interval reaches further above the mean than below it
    assert hi - np.mean(ASYMMETRIC) > np.mean(ASYMMETRIC) - lo


def test_stratified_bootstrap_is_scipy_with_one_sample_per_stratum() -> None:
    groups = [ASYMMETRIC, [0.2, 0.4, 0.1], [5.0, 5.5, 7.0, 8.0, 6.0]]

    def mean_of_means(*samples: np.ndarray, axis: int = -1) -> np.ndarray:
        return np.mean([s.mean(axis=axis) for s in samples], axis=0)

    for level in (0.95, 0.9):
        expected = scipy_percentile(tuple(groups), mean_of_means, level)
        assert stratified_bootstrap_ci(groups, level) == pytest.approx(expected, rel=1e-12)
    assert stratified_bootstrap_ci(groups) == pytest.approx(
        scipy_percentile(tuple(groups), mean_of_means), rel=1e-12
    )


def test_stratified_bootstrap_ignores_empty_groups_and_needs_two_values() -> None:
    assert stratified_bootstrap_ci([ASYMMETRIC, []]) == bootstrap_ci(ASYMMETRIC)
    assert all(math.isnan(v) for v in stratified_bootstrap_ci([[1.0], [2.0]]))
    assert all(math.isnan(v) for v in stratified_bootstrap_ci([]))
    # one stratum of one value, one of several: only the second varies
    lo, hi = stratified_bootstrap_ci([[4.0], [0.0] * 4 + [1.0] * 4])
    assert (lo, hi) == pytest.approx(((4 + 1 / 8) / 2, (4 + 7 / 8) / 2))


def test_paired_bootstrap_statistic_is_scipy_paired_percentile() -> None:
    a = [12.0, 9.0, 15.0, 11.0, 30.0, 10.0, 13.0]
    b = [10.0, 8.0, 11.0, 10.0, 20.0, 9.5, 10.0]
    est, lo, hi = bootstrap_statistic([[a, b]], lambda x, y: x / y)
    assert est == pytest.approx(np.mean(a) / np.mean(b))

    def ratio(x: np.ndarray, y: np.ndarray, axis: int = -1) -> np.ndarray:
        return x.mean(axis=axis) / y.mean(axis=axis)

    assert (lo, hi) == pytest.approx(scipy_percentile((a, b), ratio, paired=True), rel=1e-12)
    lo90, hi90 = scipy_percentile((a, b), ratio, 0.90, paired=True)
    assert bootstrap_statistic([[a, b]], lambda x, y: x / y, level=0.9)[1:] == pytest.approx(
        (lo90, hi90), rel=1e-12
    )
    assert lo < lo90 < hi90 < hi


def test_bootstrap_statistic_groups_independent_pairs_within() -> None:
    """Two groups: each group's seeds resampled jointly, groups independently, in order; the
    same as scipy on one index sample per group."""
    g1 = ([5.0, 7.0, 6.0, 9.0], [4.0, 5.0, 5.0, 6.0])
    g2 = ([1.0, 2.0, 8.0], [1.0, 1.5, 2.0])

    def mean_ratio(*m: np.ndarray) -> np.ndarray:
        return (m[0] / m[1] + m[2] / m[3]) / 2

    est, lo, hi = bootstrap_statistic([list(g1), list(g2)], mean_ratio)
    A = [np.asarray(v) for v in (*g1, *g2)]

    def on_indices(i: np.ndarray, j: np.ndarray, axis: int = -1) -> np.ndarray:
        return mean_ratio(
            A[0][i].mean(axis), A[1][i].mean(axis), A[2][j].mean(axis), A[3][j].mean(axis)
        )

    expected = scipy_percentile((np.arange(4), np.arange(3)), on_indices)
    assert (lo, hi) == pytest.approx(expected, rel=1e-12)
    assert est == pytest.approx((np.mean(A[0]) / np.mean(A[1]) + np.mean(A[2]) / np.mean(A[3])) / 2)


def test_bootstrap_statistic_by_hand_on_binary_values() -> None:
    """Paired: y - x is exactly 1 in every resample when y is x shifted by 1; the mean of x
    alone has the binomial interval worked out above."""
    x = [0.0] * 9 + [1.0] * 7
    y = [v + 1.0 for v in x]
    est, lo, hi = bootstrap_statistic([[x, y]], lambda p, q: q - p)
    assert est == pytest.approx(1.0)
    assert (lo, hi) == pytest.approx((1.0, 1.0), abs=1e-12)
    est, lo, hi = bootstrap_statistic([[x]], lambda p: p)
    assert (est, lo, hi) == pytest.approx((7 / 16, 3 / 16, 11 / 16))
    assert bootstrap_statistic([[x]], lambda p: p, level=0.9)[1:] == pytest.approx(
        (4 / 16, 10 / 16)
    )


def test_the_sweep_summary_reports_the_95_percent_interval() -> None:
    """The summary's per-cell table: the users' interval over seeds is the 95 % one worked out
    above (seeds covering 0 or 1 users on average), not a narrower one."""
    from uavmulti.experiments.aggregate import _per_cell_table

    users = [0.0] * 9 + [1.0] * 7
    rows = [
        {
            "scenario": "s",
            "n_uavs": "1",
            "policy": "greedy",
            "distinct_users_mean": str(u),
            "p_all_users": "0",
            "avg_delay_mean": "nan",
            "fairness_mean": "0.5",
        }
        for u in users
    ]
    line = _per_cell_table(rows)[2]
    # mean 7/16, interval (3/16, 11/16); IQM: 4 cut at each end, the middle 8 hold three 1s
    assert "| s | 1 | greedy | 16 | 0.44 [0.19, 0.69] | 0.38 |" in line
