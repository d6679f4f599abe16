"""Statistics across seeds: the interquartile mean and percentile bootstrap intervals.

rliable-style estimates for a handful of seeds: :func:`iqm` (the mean of the middle half,
``int(n/4)`` values cut at each end as in rliable), :func:`bootstrap_ci` and
:func:`stratified_bootstrap_ci` (the mean, seeds resampled within each stratum), and
:func:`bootstrap_statistic` (any statistic of several policies' means, seeds paired within a
group). Every bootstrap draws :data:`BOOTSTRAP` resamples from a generator seeded with a fixed
value, so the same numbers give the same interval.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

__all__ = ["BOOTSTRAP", "bootstrap_ci", "bootstrap_statistic", "iqm", "stratified_bootstrap_ci"]

#: Bootstrap resamples.
BOOTSTRAP = 2000
_SEED = 0


def iqm(values: Sequence[float]) -> float:
    """The interquartile mean of ``values`` (NaN when empty)."""
    x = np.sort(np.asarray(values, dtype=np.float64))
    if x.size == 0:
        return math.nan
    cut = int(x.size * 0.25)
    return float(x[cut : x.size - cut].mean())


def stratified_bootstrap_ci(
    groups: Sequence[Sequence[float]], level: float = 0.95
) -> tuple[float, float]:
    """Percentile interval of the mean over groups of the group means, seeds resampled within
    each group; (nan, nan) when no group has two values."""
    arrays = [np.asarray(g, dtype=np.float64) for g in groups if len(g)]
    if not arrays or all(a.size < 2 for a in arrays):
        return math.nan, math.nan
    rng = np.random.default_rng(_SEED)
    stat = np.zeros(BOOTSTRAP)
    for a in arrays:
        idx = rng.integers(0, a.size, size=(BOOTSTRAP, a.size))
        stat += a[idx].mean(axis=1)
    stat /= len(arrays)
    alpha = (1 - level) / 2
    lo, hi = np.quantile(stat, [alpha, 1 - alpha])
    return float(lo), float(hi)


def bootstrap_ci(values: Sequence[float], level: float = 0.95) -> tuple[float, float]:
    """Percentile bootstrap interval of the mean of ``values`` (:func:`stratified_bootstrap_ci`
    with one group)."""
    return stratified_bootstrap_ci([values], level)


def bootstrap_statistic(
    groups: Sequence[Sequence[Sequence[float]]],
    stat: Callable[..., np.ndarray],
    level: float = 0.95,
) -> tuple[float, float, float]:
    """A statistic of means across seeds, with its percentile bootstrap interval.

    ``groups``: groups of equal-length value lists, aligned by seed (the values of policies
    evaluated on the same episodes); the seeds of a group are resampled jointly (paired), those
    of different groups independently. ``stat`` gets one array of means per value list, in
    order (shape (1,) for the estimate, (:data:`BOOTSTRAP`,) for the resamples) and returns
    one value per row. Returns (estimate, low, high); the interval is (nan, nan) when a group
    has fewer than two seeds or the resamples give no defined value.
    """
    arrays = [[np.asarray(v, dtype=np.float64) for v in g] for g in groups]
    with np.errstate(divide="ignore", invalid="ignore"):
        point = float(np.asarray(stat(*[np.array([a.mean()]) for g in arrays for a in g]))[0])
    if not arrays or any(g[0].size < 2 for g in arrays):
        return point, math.nan, math.nan
    rng = np.random.default_rng(_SEED)
    means = []
    for g in arrays:
        idx = rng.integers(0, g[0].size, size=(BOOTSTRAP, g[0].size))
        means += [a[idx].mean(axis=1) for a in g]
    with np.errstate(divide="ignore", invalid="ignore"):
        values = np.asarray(stat(*means), dtype=np.float64)
    values = values[~np.isnan(values)]
    if values.size == 0:
        return point, math.nan, math.nan
    alpha = (1 - level) / 2
    method = "linear" if np.isfinite(values).all() else "inverted_cdf"  # no inf - inf
    lo, hi = np.quantile(values, [alpha, 1 - alpha], method=method)
    return point, float(lo), float(hi)
