"""Figures and tables from results files, like the paper's Figs. 3–8.

Every function takes *loaded* results dicts (:func:`uavmulti.analysis.results.load_results`),
so the CLI's ``plot`` and the training report share them. Both results formats are read: a
format-1 file carries its ``per_episode`` lists, a format-2 (streamed) file gets them from its
``.episodes.jsonl`` when loaded, so every figure below draws either kind the same way:

- :func:`ccdf_figure`: Pr(U > n) for n = 0..N, one line per results file;
- :func:`delay_cdf_figure`: the cdf Pr(D < d) of the average first-coverage delay;
- :func:`coverage_curve_figure`: mean distinct users after each slot with a 95 % band;
- :func:`gap_figure`: the policy / oracle ratio per episode (files evaluated with ``--gap``);
- :func:`summary_markdown`: one markdown table row per file;
- :func:`plot_results`: all of the above from paths, written atomically into a folder.

A scenario family's file (each episode its own N and T) has no one N to count users against:
where any file drawn is one, the ccdf and the coverage curve are of the covered *share* of
each episode's own users, U / N (plain files alike, against their N), the coverage curve over
slots up to the longest episode, a shorter episode keeping its final share after its last slot
(its battery is empty: nobody more is covered), and the table gives N as the family's range
and the mean covered share.

A results file whose policy is ``oracle`` is drawn as a dashed black reference line. Figures
are made by :func:`uavmulti.io.new_figure` (no pyplot state) and saved by
:func:`uavmulti.io.save_figure`; statistics come from :mod:`uavmulti.analysis.metrics`.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..io import atomic_write_text, new_figure, save_figure
from .metrics import ccdf, ccdf_at, cdf, mean_ci95
from .results import check_results, load_results, size_range, sizes_text, summarize

__all__ = [
    "ccdf_figure",
    "coverage_curve_figure",
    "curve_mean_ci95",
    "delay_cdf_figure",
    "gap_figure",
    "labels_for",
    "plot_results",
    "summary_markdown",
    "summary_rows",
]

ORACLE = "oracle"


# ----------------------------------------------------------------------------- labels and styles
def labels_for(results: Sequence[Mapping[str, Any]]) -> list[str]:
    """Legend labels: the policy, plus the scenario / UAV count where files differ in them;
    a file name is added where labels would still clash."""
    scen = {r["scenario"] for r in results}
    uavs = {sizes_text(r, "n_uavs") for r in results}
    labels = []
    for r in results:
        lab = str(r["policy"])
        k = sizes_text(r, "n_uavs")
        if len(uavs) > 1:
            lab += f", {k} UAV{'s' if k != '1' else ''}"
        if len(scen) > 1:
            lab += f" ({r['scenario']})"
        labels.append(lab)
    base = list(labels)
    for i, lab in enumerate(base):
        if base.count(lab) > 1:
            stem = Path(str(results[i].get("_path", f"#{i + 1}"))).stem
            labels[i] = f"{lab} [{stem}]"
    for i, lab in enumerate(list(labels)):  # still equal (same file stem): number them
        if labels.count(lab) > 1:
            labels[i] = f"{lab} #{i + 1}"
    return labels


def _styles(results: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """Line styles: the oracle dashed black, the others the tab10 colours in file order."""
    out, c = [], 0
    for r in results:
        if r["policy"] == ORACLE:
            out.append({"color": "black", "linestyle": "--", "linewidth": 1.6})
        else:
            out.append({"color": f"C{c % 10}", "linestyle": "-", "linewidth": 1.6})
            c += 1
    return out


def _title(results: Sequence[Mapping[str, Any]], what: str) -> str:
    scen = sorted({str(r["scenario"]) for r in results})
    eps = sorted({int(r["episodes"]) for r in results})
    s = scen[0] if len(scen) == 1 else f"{len(scen)} scenarios"
    e = f"{eps[0]} episodes" if len(eps) == 1 else "episodes " + "/".join(map(str, eps))
    return f"{what} — {s}, {e}"


def _by_share(results: Sequence[Mapping[str, Any]]) -> bool:
    """Whether users are drawn as shares U / N (module docstring): some file is a family's."""
    return any("family" in r for r in results)


def _users_of(r: Mapping[str, Any]) -> np.ndarray:
    """N per episode of a checked results dict (a family's own per episode)."""
    per = r["per_episode"]
    n = per["n_users"] if "family" in r else [r["n_users"]] * len(per["distinct_users"])
    return np.asarray(n, dtype=np.float64)


def _delays(r: Mapping[str, Any]) -> list[float]:
    return [math.nan if d is None else float(d) for d in r["per_episode"]["avg_delay"]]


# ----------------------------------------------------------------------------- figures
def ccdf_figure(results: Sequence[Mapping[str, Any]], labels: Sequence[str] | None = None):
    """Pr(U > n) for n = 0..N (the paper's Figs. 3, 5, 7), one step line per results file;
    with a family's file, Pr(U / N > x) of the covered share (module docstring)."""
    labels = list(labels or labels_for(results))
    if _by_share(results):
        return _share_ccdf_figure(results, labels)
    fig = new_figure()
    ax = fig.add_subplot()
    n_max = max(int(r["n_users"]) for r in results)
    for r, lab, st in zip(results, labels, _styles(results), strict=True):
        n = int(r["n_users"])
        y = ccdf(r["per_episode"]["distinct_users"], n)
        ax.step(np.arange(n + 1), y, where="post", label=lab, **st)
    ax.set_xlim(0, n_max)
    ax.set_ylim(-0.02, 1.02)
    title = _title(results, "ccdf of distinct users")
    return _finish(fig, ax, "n (distinct users covered)", "Pr(U > n)", title, "lower left")


def _share_ccdf_figure(results: Sequence[Mapping[str, Any]], labels: Sequence[str]) -> Any:
    fig = new_figure()
    ax = fig.add_subplot()
    for r, lab, st in zip(results, labels, _styles(results), strict=True):
        share = np.asarray(r["per_episode"]["distinct_users"], dtype=np.float64) / _users_of(r)
        x = np.unique(np.concatenate([[0.0], share, [1.0]]))
        ax.step(x, ccdf_at(share, x), where="post", label=lab, **st)
    ax.set_xlim(0, 1)
    ax.set_ylim(-0.02, 1.02)
    title = _title(results, "ccdf of the covered share of each episode's users")
    xlabel = "x (share of the episode's own N users covered)"
    return _finish(fig, ax, xlabel, "Pr(U / N > x)", title, "lower left")


def _finish(fig: Any, ax: Any, xlabel: str, ylabel: str, title: str, legend: str) -> Any:
    """Axis labels, the title, a light grid and the legend at ``legend``; ``fig``, laid out."""
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(loc=legend, fontsize=9)
    fig.tight_layout()
    return fig


def delay_cdf_figure(results: Sequence[Mapping[str, Any]], labels: Sequence[str] | None = None):
    """The cdf Pr(D < d) of the average first-coverage delay (Figs. 4, 6, 8), by
    :func:`~uavmulti.analysis.metrics.cdf`: over all episodes, an undefined D (nobody covered)
    never below d, so the curve then tops out below 1; the undefined count is in the legend."""
    labels = list(labels or labels_for(results))
    fig = new_figure()
    ax = fig.add_subplot()
    t_max = max(int(size_range(r, "slots")[1] or 0) for r in results) or None
    for r, lab, st in zip(results, labels, _styles(results), strict=True):
        delays = _delays(r)
        support = cdf(delays)
        if support.undefined:
            lab = f"{lab} ({support.undefined} undefined)"
        if support.x.size == 0:
            ax.plot([], [], label=lab, **st)
            continue
        # F is left-continuous: drawn "pre", F(x_i) holds on (x_{i-1}, x_i]
        x = np.concatenate([[0.0], support.x, [max(t_max or 0, support.x[-1] + 1)]])
        ax.step(x, cdf(delays, at=x).p, where="pre", label=lab, **st)
    if t_max:
        ax.set_xlim(0, t_max)
    ax.set_ylim(-0.02, 1.02)
    title = _title(results, "cdf of the average first-coverage delay")
    return _finish(fig, ax, "d (slots)", "Pr(D < d)", title, "upper left")


def curve_mean_ci95(curves: Sequence[Sequence[float]]) -> tuple[np.ndarray, np.ndarray]:
    """Per-slot :func:`~uavmulti.analysis.metrics.mean_ci95` of equal-length coverage curves
    (E episodes × T slots): two arrays of T values."""
    x = np.asarray(curves, dtype=np.float64)
    if x.ndim != 2:
        raise ValueError("coverage_curve: expected equal-length lists of slots per episode")
    mean, half = zip(*(mean_ci95(col) for col in x.T), strict=True) if x.shape[1] else ((), ())
    return np.asarray(mean, dtype=np.float64), np.asarray(half, dtype=np.float64)


def coverage_curve_figure(
    results: Sequence[Mapping[str, Any]], labels: Sequence[str] | None = None
):
    """Mean distinct users covered after each slot, with its 95 % band; files without
    ``per_episode.coverage_curve`` are left out (named in the title). With a family's file,
    the mean covered share of each episode's users, up to the longest episode (module
    docstring)."""
    labels = list(labels or labels_for(results))
    share = _by_share(results)
    fig = new_figure()
    ax = fig.add_subplot()
    skipped = []
    for r, lab, st in zip(results, labels, _styles(results), strict=True):
        curves = r["per_episode"].get("coverage_curve")
        if not curves:
            skipped.append(lab)
            continue
        if share:
            curves = _share_curves(curves, _users_of(r))
        try:
            mean, half = curve_mean_ci95(curves)
        except ValueError:
            raise ValueError(
                f"{r.get('_path', 'results')}: per_episode.coverage_curve: "
                "expected one list per episode, all of the same length"
            ) from None
        t = np.arange(0, mean.size + 1)
        m = np.concatenate([[0.0], mean])
        h = np.concatenate([[0.0], np.nan_to_num(half)])
        ax.plot(t, m, label=lab, **st)
        ax.fill_between(
            t,
            m - h,
            m + h,
            color=st["color"],
            alpha=0.18 if st["color"] != "black" else 0.1,
            linewidth=0,
        )
    n_max = 1 if share else max(int(r["n_users"]) for r in results)
    ax.axhline(n_max, color="grey", linewidth=0.8, linestyle=":")
    ax.set_ylim(0, n_max * 1.04)
    ax.set_xlim(left=0)
    title = _title(results, "coverage curve" + (" of each episode's own N users" if share else ""))
    if skipped:
        title += f"\n(no coverage curve in: {', '.join(skipped)})"
    if share:
        ylabel = "covered share U_t / N (mean, 95 % band)"
        xlabel = "slot t (an episode of fewer slots keeps its final share)"
        return _finish(fig, ax, xlabel, ylabel, title, "upper left")
    ylabel = "distinct users covered (mean, 95 % band)"
    return _finish(fig, ax, "slot t", ylabel, title, "upper left")


def _share_curves(curves: Sequence[Sequence[int]], n_users: np.ndarray) -> np.ndarray:
    """Coverage curves as shares U_t / N, each held at its last value up to the longest."""
    t_max = max(len(c) for c in curves)
    out = np.zeros((len(curves), t_max), dtype=np.float64)
    for i, (c, n) in enumerate(zip(curves, n_users, strict=True)):
        if c:
            out[i, : len(c)] = np.asarray(c, dtype=np.float64) / n
            out[i, len(c) :] = c[-1] / n
    return out


def has_gap(r: Mapping[str, Any]) -> bool:
    return bool(r["per_episode"].get("gap_ratio"))


def gap_figure(results: Sequence[Mapping[str, Any]], labels: Sequence[str] | None = None):
    """Policy / oracle distinct users per episode, for the files that carry ``gap_ratio``: the
    mean with its 95 % CI (left) and the ratio's empirical cdf (right)."""
    labels = list(labels or labels_for(results))
    chosen = [
        (r, lab, st)
        for r, lab, st in zip(results, labels, _styles(results), strict=True)
        if has_gap(r)
    ]
    if not chosen:
        raise ValueError(
            "gap figure: no results file carries per_episode.gap_ratio (evaluate --gap)"
        )
    fig = new_figure(9.6, 4.2)
    ax_bar, ax_cdf = fig.subplots(1, 2, gridspec_kw={"width_ratios": [1, 1.4]})
    for i, (r, lab, st) in enumerate(chosen):
        g = [math.nan if v is None else float(v) for v in r["per_episode"]["gap_ratio"]]
        m, h = mean_ci95(g)
        ax_bar.bar(i, m, color=st["color"], alpha=0.8, yerr=None if math.isnan(h) else h, capsize=4)
        ax_bar.text(i, 0.02, f"{m:.3f}", ha="center", va="bottom", fontsize=8, color="white")
        ratio = cdf(g)
        if ratio.x.size:
            d = ratio.x
            x = np.concatenate([[min(d[0], 0.5)], d, [max(1.0, d[-1]) + 0.02]])
            ax_cdf.step(x, cdf(g, at=x).p, where="pre", label=lab, **st)
    ax_bar.set_xticks(
        range(len(chosen)), [lab for _, lab, _ in chosen], rotation=20, ha="right", fontsize=8
    )
    ax_bar.set_ylim(0, 1.05)
    ax_bar.axhline(1.0, color="black", linestyle="--", linewidth=1)
    ax_bar.set_ylabel("mean U / U_oracle (95 % CI)")
    ax_cdf.set_xlabel("U / U_oracle per episode")
    ax_cdf.set_ylabel("Pr(ratio < r)")
    ax_cdf.set_ylim(-0.02, 1.02)
    ax_cdf.grid(alpha=0.3)
    ax_cdf.legend(loc="upper left", fontsize=8)
    fig.suptitle(_title([r for r, _, _ in chosen], "gap to the oracle"), fontsize=10)
    fig.tight_layout()
    return fig


# ----------------------------------------------------------------------------- tables
def _pm(m: float, h: float, digits: int = 2) -> str:
    if m is None or math.isnan(m):
        return "n/a"
    if h is None or math.isnan(h):
        return f"{m:.{digits}f}"
    return f"{m:.{digits}f} ± {h:.{digits}f}"


def summary_rows(results: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """One dict of summary numbers per results file, by
    :func:`~uavmulti.analysis.results.summarize` from its per-episode lists."""
    rows = []
    for r in results:
        per = r["per_episode"]
        family = "family" in r  # sizes: the family's ranges, each episode its own
        s = summarize(per, None if family else r["n_users"])
        row = {
            "file": str(r.get("_path", "")),
            "policy": r["policy"],
            "scenario": r["scenario"],
            "n_uavs": sizes_text(r, "n_uavs") if family else r["n_uavs"],
            "episodes": len(per["distinct_users"]),
            "n_users": sizes_text(r, "n_users") if family else r["n_users"],
            "users_mean": s["distinct_users_mean"],
            "users_ci95": s["distinct_users_ci95"],
            "p_all_users": s["p_all_users"],
            "delay_mean": s["avg_delay_mean"],
            "delay_ci95": s["avg_delay_ci95"],
            "delay_undefined": s["avg_delay_undefined"],
            "fairness_mean": s["fairness_mean"],
            "fairness_ci95": s["fairness_ci95"],
        }
        if family:
            row["covered_fraction_mean"] = s["covered_fraction_mean"]
            row["covered_fraction_ci95"] = s["covered_fraction_ci95"]
        if has_gap(r):
            row["gap_ratio_mean"] = s["gap_ratio_mean"]
            row["gap_ratio_ci95"] = s["gap_ratio_ci95"]
        rows.append(row)
    return rows


def summary_markdown(results: Sequence[Mapping[str, Any]], title: str | None = "Results") -> str:
    """A markdown table, one row per results file (means with 95 % CI half-widths)."""
    rows = summary_rows(results)
    gap = any("gap_ratio_mean" in row for row in rows)
    share = any("covered_fraction_mean" in row for row in rows)
    head = [
        "policy",
        "scenario",
        "UAVs",
        "episodes",
        "distinct users (95 % CI)",
        "Pr(U = N)",
        "mean delay, slots (95 % CI)",
        "undefined delays",
        "fairness F_T",
    ]
    if share:
        head.insert(6, "covered U / N (95 % CI)")
    if gap:
        head.append("U / U_oracle (95 % CI)")
    head.append("file")
    lines = []
    if title:
        lines += [f"# {title}", ""]
    lines += ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for row in rows:
        cells = [
            str(row["policy"]),
            str(row["scenario"]),
            str(row["n_uavs"]),
            str(row["episodes"]),
            f"{_pm(row['users_mean'], row['users_ci95'])} of {row['n_users']}",
            f"{row['p_all_users']:.3f}",
            _pm(row["delay_mean"], row["delay_ci95"]),
            str(row["delay_undefined"]),
            _pm(row["fairness_mean"], row["fairness_ci95"], 3),
        ]
        if share:
            m = row.get("covered_fraction_mean")
            cells.insert(6, "—" if m is None else _pm(m, row["covered_fraction_ci95"], 3))
        if gap:
            cells.append(
                _pm(row["gap_ratio_mean"], row["gap_ratio_ci95"], 3)
                if "gap_ratio_mean" in row
                else "—"
            )
        cells.append(f"`{row['file']}`" if row["file"] else "")
        lines.append("| " + " | ".join(cells) + " |")
    lines.append("")
    lines.append(
        "Means over episodes with the half-width of the 95 % Student-t interval; the delay is the "
        "average first-coverage slot D (docs/model.md), undefined when no user was covered."
    )
    if share:
        lines.append(
            "A scenario family's row: N is the range its episodes draw from; Pr(U = N) is the "
            "share of episodes that covered all of their own N users, and covered U / N the "
            "mean share of each episode's users covered."
        )
    return "\n".join(lines) + "\n"


# ----------------------------------------------------------------------------- files
def plot_results(
    paths: Sequence[str | os.PathLike[str]] | None,
    out_dir: str | os.PathLike[str],
    results: Sequence[Mapping[str, Any]] | None = None,
) -> list[Path]:
    """Write ccdf.png, delay_cdf.png, coverage_curve.png, gap.png (when some file carries
    ``gap_ratio``) and summary.md into ``out_dir``; return the files written.

    Give ``paths`` (results files) or already loaded ``results`` dicts (or both: they are joined).
    """
    loaded = [load_results(p) for p in (paths or [])]
    loaded += [
        check_results(r, source=str(r.get("_path", f"results #{i + 1}")))
        for i, r in enumerate(results or [])
    ]
    if not loaded:
        raise ValueError("plot: no results files given")
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise ValueError(f"{out}: --out must be a folder")
    labels = labels_for(loaded)
    written = [
        save_figure(ccdf_figure(loaded, labels), out / "ccdf.png"),
        save_figure(delay_cdf_figure(loaded, labels), out / "delay_cdf.png"),
        save_figure(coverage_curve_figure(loaded, labels), out / "coverage_curve.png"),
    ]
    if any(has_gap(r) for r in loaded):
        written.append(save_figure(gap_figure(loaded, labels), out / "gap.png"))
    md = out / "summary.md"
    atomic_write_text(md, summary_markdown(loaded))
    written.append(md)
    return written
