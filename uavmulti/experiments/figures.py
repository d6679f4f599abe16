"""The sweep's figures: per scenario and team size, across seeds, into ``<out>/figures/``.

For every (scenario, K) of the sweep, over its finished cells (:mod:`.celldata`):

- ``<scenario>__k<K>__learning_curve.png`` (where some policy is trained; the paper's Fig. 2):
  per trained policy, each seed's distinct users per training episode smoothed by a moving mean
  over :data:`WINDOW` episodes, then the mean across seeds with its 95 % Student-t band across
  seeds (:func:`uavmulti.analysis.figures.curve_mean_ci95`); seeds of unequal length are cut to
  the shortest. The untrained policies' evaluation means are drawn as horizontal reference lines.
- ``<scenario>__k<K>__ccdf.png`` and ``__delay_cdf.png`` (the paper's Figs. 3–8): Pr(U > n) and
  the cdf Pr(D < d) of the average first-coverage delay per policy, each policy's episodes
  pooled over its seeds, drawn by :func:`uavmulti.analysis.figures.ccdf_figure` and
  :func:`~uavmulti.analysis.figures.delay_cdf_figure` exactly as for one results file.
- ``<scenario>__scaling.png`` where the sweep gives the scenario several team sizes: mean
  distinct users against K per policy, with the 95 % bootstrap interval across seeds
  (:func:`.stats.bootstrap_ci`).

``<scenario>`` is the scenario's name with ``/`` as ``-`` (:func:`.spec.id_part`). Every policy keeps
one colour in all figures of a sweep (policies that appear in more groups first, then in sweep
order; the oracle dashed black). Figures are written atomically by
:func:`uavmulti.io.save_figure` and are the same bytes for the same cells.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..analysis.figures import ORACLE, ccdf_figure, curve_mean_ci95, delay_cdf_figure
from ..io import new_figure, save_figure
from .celldata import CellData
from .spec import id_part
from .stats import bootstrap_ci

__all__ = ["FIGURES", "WINDOW", "figure_stem", "label_order", "write_figures"]

#: Moving-mean window (training episodes) of the learning curves.
WINDOW = 20
#: Folder of the figures inside the sweep's ``--out``.
FIGURES = "figures"

Group = tuple[str, int]


def figure_stem(scenario: str, n_uavs: int) -> str:
    """The file-name stem of the figures of ``scenario`` with ``n_uavs`` UAVs."""
    return f"{id_part(scenario)}__k{n_uavs}"


def _groups(data: Sequence[CellData]) -> dict[Group, list[CellData]]:
    out: dict[Group, list[CellData]] = {}
    for d in data:
        out.setdefault((d.cell.scenario_name, d.cell.n_uavs), []).append(d)
    return out


def label_order(data: Sequence[CellData]) -> list[str]:
    """Policy labels: those in more (scenario, K) groups first, then in sweep order."""
    first: dict[str, int] = {}
    groups: dict[str, set[Group]] = {}
    for i, d in enumerate(data):
        first.setdefault(d.cell.label, i)
        groups.setdefault(d.cell.label, set()).add((d.cell.scenario_name, d.cell.n_uavs))
    return sorted(first, key=lambda lab: (-len(groups[lab]), first[lab]))


def _styles(data: Sequence[CellData]) -> dict[str, dict[str, Any]]:
    out: dict[str, dict[str, Any]] = {}
    policy = {d.cell.label: d.cell.policy for d in data}
    c = 0
    for lab in label_order(data):
        if policy[lab] == ORACLE:
            out[lab] = {"color": "black", "linestyle": "--", "linewidth": 1.6}
        else:
            out[lab] = {"color": f"C{c % 10}", "linestyle": "-", "linewidth": 1.6}
            c += 1
    return out


def _by_label(cells: Sequence[CellData], order: Sequence[str]) -> list[list[CellData]]:
    per: dict[str, list[CellData]] = {}
    for d in cells:
        per.setdefault(d.cell.label, []).append(d)
    return [sorted(per[lab], key=lambda d: d.cell.seed) for lab in order if lab in per]


def _uavs(k: int) -> str:
    return f"{k} UAV{'s' if k != 1 else ''}"


def _seeds(n: int) -> str:
    return f"{n} seed{'s' if n != 1 else ''}"


def _pooled(cells: Sequence[CellData]) -> dict[str, Any]:
    """One results-like dict of ``cells`` (one policy), their episodes pooled over seeds."""
    c0 = cells[0]
    users = np.concatenate([d.distinct_users for d in cells])
    delays = np.concatenate([d.avg_delay for d in cells])
    return {
        "policy": c0.cell.policy,
        "scenario": c0.cell.scenario_name,
        "n_uavs": c0.cell.n_uavs,
        "n_users": c0.n_users,
        "slots": c0.slots,
        "episodes": int(users.size),
        "per_episode": {
            "distinct_users": [int(u) for u in users],
            "avg_delay": [None if np.isnan(x) else float(x) for x in delays],
        },
    }


def _restyle(fig: Any, styles: Sequence[dict[str, Any]], legend: str) -> Any:
    """Give the lines of ``fig`` (one per policy, in order) the sweep's colours, and redraw
    the legend at ``legend`` (the analysis figures colour by position in their own list)."""
    ax = fig.axes[0]
    for line, st in zip(ax.get_lines(), styles, strict=True):
        line.set(**st)
    ax.legend(loc=legend, fontsize=9)
    return fig


def _distribution_figures(
    cells: Sequence[CellData],
    order: Sequence[str],
    styles: dict[str, dict[str, Any]],
    stem: Path,
) -> list[Path]:
    per = _by_label(cells, order)
    results = [_pooled(ds) for ds in per]
    labels = [f"{ds[0].cell.label} ({_seeds(len(ds))})" for ds in per]
    mine = [styles[ds[0].cell.label] for ds in per]
    ccdf = _restyle(ccdf_figure(results, labels), mine, "lower left")
    delay = _restyle(delay_cdf_figure(results, labels), mine, "upper left")
    return [
        save_figure(ccdf, stem.with_name(stem.name + "__ccdf.png")),
        save_figure(delay, stem.with_name(stem.name + "__delay_cdf.png")),
    ]


def _smoothed(curve: np.ndarray, window: int) -> np.ndarray:
    if curve.size < window:
        return np.full(0, np.nan)
    return np.convolve(curve, np.ones(window) / window, mode="valid")


def _learning_figure(
    cells: Sequence[CellData], order: Sequence[str], styles: dict[str, dict[str, Any]]
) -> Any | None:
    per = _by_label(cells, order)
    trained = [[d for d in ds if d.curve is not None] for ds in per]
    trained = [ds for ds in trained if ds]
    if not trained:
        return None
    fig = new_figure(6.4, 4.4)
    ax = fig.add_subplot()
    scenario, k = cells[0].cell.scenario_name, cells[0].cell.n_uavs
    for ds in trained:
        lab = ds[0].cell.label
        curves = [_smoothed(d.curve, WINDOW) for d in ds if d.curve is not None]
        length = min(c.size for c in curves)
        if length == 0:
            ax.plot([], [], label=f"{lab}: fewer than {WINDOW} training episodes", **styles[lab])
            continue
        mean, half = curve_mean_ci95([c[:length] for c in curves])
        x = np.arange(WINDOW, WINDOW + length)
        h = np.nan_to_num(half)
        ax.plot(x, mean, label=f"{lab} ({_seeds(len(curves))})", **styles[lab])
        ax.fill_between(x, mean - h, mean + h, color=styles[lab]["color"], alpha=0.2, lw=0)
    for ds in per:  # untrained policies: their evaluation mean, for reference
        if all(d.curve is None for d in ds) and not any(d.cell.train for d in ds):
            lab = ds[0].cell.label
            level = float(np.mean([d.users_mean for d in ds]))
            st = {**styles[lab], "linewidth": 1.0, "alpha": 0.7}
            ax.axhline(level, label=f"{lab} (evaluation mean)", **{**st, "linestyle": ":"})
    n_users = cells[0].n_users
    ax.set_ylim(0, n_users * 1.04)
    ax.set_xlim(left=0)
    ax.set_xlabel("training episode")
    ax.set_ylabel(f"distinct users (moving mean over {WINDOW})")
    ax.set_title(
        f"learning curves — {scenario}, {_uavs(k)}\nmean across seeds, 95 % band across seeds",
        fontsize=10,
    )
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right", fontsize=8)
    fig.tight_layout()
    return fig


def _scaling_figure(
    scenario: str,
    groups: dict[Group, list[CellData]],
    order: Sequence[str],
    styles: dict[str, dict[str, Any]],
) -> Any:
    ks = sorted(k for s, k in groups if s == scenario)
    fig = new_figure(6.4, 4.4)
    ax = fig.add_subplot()
    for lab in order:
        xs, ms, lo, hi = [], [], [], []
        for k in ks:
            vals = [d.users_mean for d in groups[(scenario, k)] if d.cell.label == lab]
            if not vals:
                continue
            m = float(np.mean(vals))
            a, b = bootstrap_ci(vals)
            xs.append(k)
            ms.append(m)
            lo.append(0.0 if np.isnan(a) else m - a)
            hi.append(0.0 if np.isnan(b) else b - m)
        if xs:
            ax.errorbar(xs, ms, yerr=[lo, hi], label=lab, marker="o", capsize=3, **styles[lab])
    n_users = max(d.n_users for k in ks for d in groups[(scenario, k)])
    ax.set_xticks(ks)
    ax.set_ylim(0, n_users * 1.04)
    ax.set_xlabel("UAVs")
    ax.set_ylabel("distinct users (mean across seeds, 95 % CI)")
    ax.set_title(f"scaling — {scenario}", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right", fontsize=8)
    fig.tight_layout()
    return fig


def write_figures(out: Path, data: Sequence[CellData]) -> list[Path]:
    """Write the figures of the finished cells ``data`` into ``out/figures/``; the files written."""
    if not data:
        return []
    folder = out / FIGURES
    order = label_order(data)
    styles = _styles(data)
    groups = _groups(data)
    written: list[Path] = []
    for (scenario, k), cells in groups.items():
        stem = folder / figure_stem(scenario, k)
        fig = _learning_figure(cells, order, styles)
        if fig is not None:
            written.append(save_figure(fig, stem.with_name(stem.name + "__learning_curve.png")))
        written += _distribution_figures(cells, order, styles, stem)
    for scenario in dict.fromkeys(s for s, _ in groups):
        if sum(1 for s, _ in groups if s == scenario) > 1:
            path = folder / f"{id_part(scenario)}__scaling.png"
            written.append(save_figure(_scaling_figure(scenario, groups, order, styles), path))
    return written
