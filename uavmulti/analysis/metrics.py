"""Statistics over episodes: means with confidence intervals, the ccdf of U and the cdf of D.

One rule each (see ``docs/model.md``):

- :func:`mean_ci95`: the mean and the half-width of its 95 % Student-t interval, the one way the
  package summarises a per-episode quantity (results files, tables, figures, the scaling study);
- :func:`wilson_ci95`: the 95 % Wilson score interval of a proportion such as Pr(U = N);
- :func:`ccdf`: Pr(U > n) of the distinct users covered; :func:`ccdf_at`: Pr(X > x) of any
  per-episode value (the covered share U / N of a scenario family's episodes, each of its own N);
- :func:`cdf`: the empirical cdf Pr(X < x) of a per-episode value (the delay D, the gap ratio),
  with undefined values counted, never dropped.

The per-episode metrics themselves (U_t, D) are in :mod:`uavmulti.sim.metrics`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["Cdf", "ccdf", "ccdf_at", "cdf", "defined", "format_mean_ci", "mean_ci95", "wilson_ci95"]


def format_mean_ci(m: float | None, h: float | None, digits: int = 2, missing: str = "n/a") -> str:
    """``"m ± h"`` with ``digits`` decimals; ``"m"`` when the half-width is undefined (None or
    NaN) and ``missing`` when the mean is."""
    if m is None or (isinstance(m, float) and math.isnan(m)):
        return missing
    if h is None or (isinstance(h, float) and math.isnan(h)):
        return f"{m:.{digits}f}"
    return f"{m:.{digits}f} ± {h:.{digits}f}"


def defined(values: Sequence[float | None]) -> np.ndarray:
    """The values that are defined (not None, not NaN), in order, as float64."""
    x = np.asarray(values, dtype=np.float64)  # None becomes NaN
    return x[~np.isnan(x)]


def mean_ci95(values: Sequence[float | None]) -> tuple[float, float]:
    """Mean and the half-width of its 95 % Student-t interval over the defined values.

    Undefined values (None, NaN) are left out; a caller that must report them counts them
    itself. Returns ``(nan, nan)`` when no value is defined and ``(mean, nan)`` for one value.
    """
    x = defined(values)
    if x.size == 0:
        return math.nan, math.nan
    mean = float(x.mean())
    if x.size == 1:
        return mean, math.nan
    from scipy.special import stdtrit  # Student-t quantile; far lighter to import than scipy.stats

    half = float(stdtrit(x.size - 1, 0.975) * x.std(ddof=1) / math.sqrt(x.size))
    return mean, half


def wilson_ci95(successes: int, n: int) -> tuple[float, float]:
    """95 % Wilson score interval (low, high) of a proportion; (nan, nan) when n = 0."""
    if n == 0:
        return math.nan, math.nan
    z = 1.959963984540054
    p = successes / n
    den = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    lo = 0.0 if successes == 0 else max(0.0, centre - half)  # exact ends, no rounding residue
    hi = 1.0 if successes == n else min(1.0, centre + half)
    return lo, hi


def ccdf(distinct: Sequence[int], n_users: int) -> np.ndarray:
    """Pr(U > n) for n = 0..N over episodes."""
    u = np.asarray(distinct)
    n = np.arange(n_users + 1)
    return (u[None, :] > n[:, None]).mean(axis=1) if u.size else np.full(n_users + 1, math.nan)


def ccdf_at(values: Sequence[float], at: ArrayLike) -> np.ndarray:
    """Pr(X > x) over episodes at each point x of ``at`` (NaN for no episodes)."""
    v = np.asarray(values, dtype=np.float64)
    x = np.asarray(at, dtype=np.float64)
    return (v[None, :] > x[:, None]).mean(axis=1) if v.size else np.full(x.shape, math.nan)


class Cdf(NamedTuple):
    """An empirical cdf F(x) = Pr(X < x) over ``episodes`` episodes (see :func:`cdf`)."""

    x: np.ndarray
    """Where F is evaluated: the support (sorted distinct defined values) or the points asked for."""
    p: np.ndarray
    """F(x) = Pr(X < x), strictly below, over all episodes."""
    undefined: int
    """Episodes whose value is undefined (None or NaN)."""
    episodes: int
    """All episodes, defined or not: the denominator of ``p``."""


def cdf(values: Sequence[float | None], at: ArrayLike | None = None) -> Cdf:
    """The empirical cdf F(x) = Pr(X < x) of a per-episode value, over all episodes.

    The convention (``docs/model.md``): F(x) is the fraction of *all* episodes whose value is
    strictly below x. An undefined value (None or NaN: for the delay D, an episode in which
    nobody was covered) is never below any x; it is counted in :attr:`Cdf.undefined`, stays
    in the denominator and is not part of the support, so F rises at most to
    1 − undefined / episodes. F is left-continuous: at a support point d it does not yet
    include the episodes with value d; just above d it does (drawn with ``step(where="pre")``).

    ``at``: the points x to evaluate F at (default: the support, the sorted distinct defined
    values; empty when none is defined).
    """
    x_def = np.sort(defined(values))
    n = len(values)
    x = np.unique(x_def) if at is None else np.asarray(at, dtype=np.float64)
    p = np.searchsorted(x_def, x, side="left") / n if n else np.full(x.shape, math.nan)
    return Cdf(x=x, p=p, undefined=n - x_def.size, episodes=n)
