"""The aggregate step: ``summary.md`` (the table across seeds), then figures and reproduction.

:func:`write_aggregate` writes ``summary.md`` (below), the figures (:mod:`.figures`) and, where
the sweep has the paper's claims, ``reproduction.md`` (:mod:`.reproduction`).

``summary.md``: the table aggregated across seeds, with interval estimates across seeds.

Per (scenario, n_uavs, policy), over the seeds' per-cell means: the mean with a 95 % percentile
bootstrap interval (resampling seeds), and the IQM (interquartile mean: the mean of the middle
half, ``int(n/4)`` values cut at each end as in rliable). Across scenarios, per (n_uavs,
policy), the share of users covered (distinct users / N, so that scenarios of different N
compare) with a bootstrap stratified by scenario (seeds resampled within each scenario; the
statistic is the mean over scenarios of the per-scenario means) and the IQM of all the cells.
The statistics are :mod:`.stats`'s (re-exported here): :data:`BOOTSTRAP` resamples from a fixed
generator, so the same table gives the same summary. With one seed an interval is undefined (``n/a``). Wall times are left out.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..io import atomic_write_text
from .celldata import load_cell_data
from .cells import Cell
from .figures import write_figures
from .reproduction import write_reproduction
from .stats import BOOTSTRAP, bootstrap_ci, bootstrap_statistic, iqm, stratified_bootstrap_ci
from .store import finished

__all__ = [
    "BOOTSTRAP",
    "bootstrap_ci",
    "bootstrap_statistic",
    "iqm",
    "stratified_bootstrap_ci",
    "summary_markdown",
    "write_aggregate",
    "write_summary",
]


def _num(v: Any) -> float:
    return math.nan if v in (None, "") else float(v)


def _fmt(v: float, digits: int = 2) -> str:
    return "n/a" if math.isnan(v) else f"{v:.{digits}f}"


def _interval(lo: float, hi: float, digits: int = 2) -> str:
    return "n/a" if math.isnan(lo) else f"[{lo:.{digits}f}, {hi:.{digits}f}]"


def _per_cell_table(rows: list[dict[str, Any]]) -> list[str]:
    groups: dict[tuple[str, int, str], list[dict[str, Any]]] = {}
    for r in rows:
        groups.setdefault((r["scenario"], int(r["n_uavs"]), r["policy"]), []).append(r)
    lines = [
        "| scenario | K | policy | seeds | users: mean [95 % CI] | users: IQM | Pr(U = N): mean "
        "[95 % CI] | delay: mean | fairness: mean |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for (scn, k, pol), rs in groups.items():
        u = [_num(r["distinct_users_mean"]) for r in rs]
        p = [_num(r["p_all_users"]) for r in rs]
        d = [x for x in (_num(r["avg_delay_mean"]) for r in rs) if not math.isnan(x)]
        f = [_num(r["fairness_mean"]) for r in rs]
        lines.append(
            f"| {scn} | {k} | {pol} | {len(rs)} | {_fmt(float(np.mean(u)))} "
            f"{_interval(*bootstrap_ci(u))} | {_fmt(iqm(u))} | {_fmt(float(np.mean(p)))} "
            f"{_interval(*bootstrap_ci(p))} | {_fmt(float(np.mean(d)) if d else math.nan)} | "
            f"{_fmt(float(np.mean(f)), 3)} |"
        )
    return lines


def _across_table(rows: list[dict[str, Any]]) -> list[str]:
    by: dict[tuple[int, str], dict[str, list[float]]] = {}
    for r in rows:
        share = _num(r["distinct_users_mean"]) / _num(r["n_users"])
        key = (int(r["n_uavs"]), r["policy"])
        by.setdefault(key, {}).setdefault(r["scenario"], []).append(share)
    lines = [
        "| K | policy | scenarios | cells | share of users: mean [95 % CI, stratified] | IQM |",
        "|---|---|---|---|---|---|",
    ]
    for (k, pol), per in by.items():
        groups = list(per.values())
        mean = float(np.mean([np.mean(g) for g in groups]))
        pooled = [x for g in groups for x in g]
        lines.append(
            f"| {k} | {pol} | {len(groups)} | {len(pooled)} | {_fmt(mean, 3)} "
            f"{_interval(*stratified_bootstrap_ci(groups), 3)} | {_fmt(iqm(pooled), 3)} |"
        )
    return lines


def summary_markdown(name: str, rows: list[dict[str, Any]], total: int) -> str:
    """The text of ``summary.md`` for the table ``rows`` of a sweep of ``total`` cells."""
    head = [
        f"# Sweep {name}",
        "",
        f"{len(rows)} of {total} cells finished. Per cell: the mean over its evaluation "
        "episodes; below, across the seeds of each row: the mean with a 95 % percentile "
        f"bootstrap interval ({BOOTSTRAP} resamples of the seeds) and the interquartile mean.",
        "",
    ]
    if not rows:
        return "\n".join([*head, "No cell has finished yet.", ""])
    body = [
        *_per_cell_table(rows),
        "",
        "## Across scenarios",
        "",
        "The share of users covered (distinct users / N); the interval resamples seeds within "
        "each scenario (stratified bootstrap).",
        "",
        *_across_table(rows),
        "",
    ]
    return "\n".join([*head, *body])


def write_summary(path: Path, name: str, rows: list[dict[str, Any]], total: int) -> None:
    """Write :func:`summary_markdown` to ``path`` atomically."""
    atomic_write_text(path, summary_markdown(name, rows, total))


def write_aggregate(
    out: Path, name: str, cells: Sequence[Cell], rows: list[dict[str, Any]]
) -> list[Path]:
    """The aggregate step of the sweep ``name`` in ``out`` over its finished ``cells`` (table
    ``rows``): ``summary.md``, the figures (:mod:`.figures`) and, for a sweep with the paper's
    claims, ``reproduction.md`` (:mod:`.reproduction`); the files written."""
    write_summary(out / "summary.md", name, rows, len(cells))
    data = [load_cell_data(out, c) for c in cells if finished(out, c)]
    written = [out / "summary.md", *write_figures(out, data)]
    if write_reproduction(out / "reproduction.md", name, cells, data):
        written.append(out / "reproduction.md")
    return written
