"""Figures and the summary table from results dicts (uavmulti.analysis.figures)."""

from __future__ import annotations

import copy
import json
import math

import numpy as np
import pytest
from family_fixture import FAMILY, family_per

from uavmulti.analysis import figures as plots
from uavmulti.analysis.evaluation import evaluate
from uavmulti.analysis.metrics import ccdf, cdf, mean_ci95
from uavmulti.analysis.results import check_results, load_results


@pytest.fixture(scope="module")
def runs():
    """Small real results: greedy and random on the same draws (slots cut to keep it quick)."""
    kw = {"episodes": 6, "seed": 3, "overrides": {"slots": 15}}
    greedy = evaluate("paper/large_var_k4", "greedy", **kw)
    random_ = evaluate("paper/large_var_k4", "random", **kw)
    return [check_results(greedy, "greedy.json"), check_results(random_, "random.json")]


def fake_oracle(r):
    o = copy.deepcopy(r)
    o["policy"] = "oracle"
    o["_path"] = "oracle.json"
    return o


def with_gap(r, ratios):
    g = copy.deepcopy(r)
    g["per_episode"]["gap_ratio"] = list(ratios)
    return g


def test_labels_policy_then_scenario_then_file():
    a = {"policy": "greedy", "scenario": "paper/x", "n_uavs": 1, "_path": "a/g1.json"}
    b = {"policy": "random", "scenario": "paper/x", "n_uavs": 1, "_path": "b.json"}
    assert plots.labels_for([a, b]) == ["greedy", "random"]
    c = dict(b, scenario="paper/y")
    assert plots.labels_for([a, c]) == ["greedy (paper/x)", "random (paper/y)"]
    d = dict(a, _path="g2.json")
    assert plots.labels_for([a, d]) == ["greedy [g1]", "greedy [g2]"]
    e = dict(a, n_uavs=3)
    assert plots.labels_for([a, e]) == ["greedy, 1 UAV", "greedy, 3 UAVs"]


def test_ccdf_figure_draws_the_metric_and_the_oracle_dashed(runs):
    fig = plots.ccdf_figure([*runs, fake_oracle(runs[0])])
    ax = fig.axes[0]
    lines = [ln for ln in ax.get_lines() if ln.get_label() in ("greedy", "random", "oracle")]
    assert [ln.get_label() for ln in lines] == ["greedy", "random", "oracle"]
    for ln, r in zip(lines, [*runs, runs[0]], strict=True):
        expect = ccdf(r["per_episode"]["distinct_users"], r["n_users"])
        np.testing.assert_allclose(ln.get_ydata(), expect)
    assert lines[2].get_linestyle() == "--" and lines[2].get_color() == "black"
    assert lines[0].get_linestyle() == "-" and lines[0].get_color() != "black"


def test_delay_cdf_counts_undefined_episodes_in_the_denominator():
    r = {
        "policy": "p", "scenario": "s", "n_uavs": 1, "episodes": 4, "n_users": 10, "slots": 10,
        "per_episode": {"distinct_users": [0, 3, 5, 5], "avg_delay": [None, 2.0, 4.0, 4.0],
                        "fairness": [0.0, 0.3, 0.5, 0.5]},
    }  # fmt: skip
    ax = plots.delay_cdf_figure([r]).axes[0]
    (ln,) = [ln for ln in ax.get_lines() if ln.get_label().startswith("p")]
    assert ln.get_label() == "p (1 undefined)"
    x, y = np.asarray(ln.get_xdata()), np.asarray(ln.get_ydata())
    # Pr(D < x) at x = 0, 2, 4, 10, drawn left-continuous ("pre": y_i holds on (x_i-1, x_i]):
    # 0 up to and at 2, 1/4 on (2, 4], 3/4 on (4, 10] (never 1: one episode covered nobody)
    assert list(x) == [0.0, 2.0, 4.0, 10.0] and list(y) == [0.0, 0.0, 0.25, 0.75]
    assert ln.get_drawstyle() == "steps-pre"


def test_delay_cdf_figure_is_the_metrics_cdf(runs):
    """The figure draws metrics.cdf itself: at every point of the line, Pr(D < x)."""
    ax = plots.delay_cdf_figure(runs).axes[0]
    for r in runs:
        (ln,) = [ln for ln in ax.get_lines() if ln.get_label().startswith(r["policy"])]
        delays = [np.nan if d is None else d for d in r["per_episode"]["avg_delay"]]
        x = np.asarray(ln.get_xdata())
        np.testing.assert_array_equal(ln.get_ydata(), cdf(delays, at=x).p)
        assert ln.get_drawstyle() == "steps-pre"
        assert set(cdf(delays).x) <= set(x)  # every jump of the cdf is drawn


def test_coverage_curve_mean_and_band(runs):
    curves = runs[0]["per_episode"]["coverage_curve"]
    mean, half = plots.curve_mean_ci95(curves)
    arr = np.asarray(curves, dtype=float)
    np.testing.assert_allclose(mean, arr.mean(axis=0))
    for t in (0, 5, 14):  # exactly the one mean_ci95, slot by slot
        assert (mean[t], half[t]) == mean_ci95(arr[:, t]) or math.isnan(half[t])
    ax = plots.coverage_curve_figure(runs).axes[0]
    line = [ln for ln in ax.get_lines() if ln.get_label() == "greedy"][0]
    assert line.get_xdata()[0] == 0 and len(line.get_xdata()) == 16  # slot 0 and the 15 slots
    assert len(ax.collections) == 2  # one band per file


def test_coverage_curve_skips_files_without_curves(runs):
    r = copy.deepcopy(runs[1])
    del r["per_episode"]["coverage_curve"]
    ax = plots.coverage_curve_figure([runs[0], r]).axes[0]
    assert "no coverage curve in: random" in ax.get_title()


def test_summary_markdown_matches_the_evaluation_summary(runs):
    md = plots.summary_markdown(runs)
    s = runs[0]["summary"]
    assert f"{s['distinct_users_mean']:.2f} ± {s['distinct_users_ci95']:.2f} of 100" in md
    assert f"{s['p_all_users']:.3f}" in md
    rows = [ln for ln in md.splitlines() if ln.startswith("| greedy") or ln.startswith("| random")]
    assert len(rows) == 2
    assert "U / U_oracle" not in md
    md_gap = plots.summary_markdown([with_gap(runs[0], [0.5] * 6), runs[1]])
    assert "U / U_oracle" in md_gap and "0.500" in md_gap


def test_gap_figure_bar_is_the_mean_ratio(runs):
    ratios = [0.4, 0.5, 0.6, 0.7, 0.8, 0.9]
    fig = plots.gap_figure([with_gap(runs[0], ratios), runs[1]])
    bars = fig.axes[0].patches
    assert len(bars) == 1 and bars[0].get_height() == pytest.approx(0.65)
    with pytest.raises(ValueError, match="gap_ratio"):
        plots.gap_figure(runs)


def test_plot_results_writes_files_and_gap_when_present(runs, tmp_path):
    paths = []
    for i, r in enumerate([with_gap(runs[0], [0.9] * 6), runs[1]]):
        p = tmp_path / f"r{i}.json"
        p.write_text(json.dumps({k: v for k, v in r.items() if not k.startswith("_")}))
        paths.append(p)
    out = tmp_path / "fig"
    written = plots.plot_results(paths, out)
    names = sorted(p.name for p in written)
    assert names == ["ccdf.png", "coverage_curve.png", "delay_cdf.png", "gap.png", "summary.md"]
    assert sorted(p.name for p in out.iterdir()) == names  # no temporary files left behind
    for p in written:
        if p.suffix == ".png":
            assert p.read_bytes().startswith(b"\x89PNG")
    assert "r0.json" in (out / "summary.md").read_text()


def test_summary_handles_all_undefined_delays():
    r = {
        "policy": "p", "scenario": "s", "n_uavs": 1, "episodes": 2, "n_users": 5,
        "per_episode": {"distinct_users": [0, 0], "avg_delay": [None, None], "fairness": [0.0, 0.0]},
    }  # fmt: skip
    md = plots.summary_markdown([r])
    assert "n/a" in md and "| 2 |" in md
    assert math.isnan(plots.summary_rows([r])[0]["delay_mean"])
    plots.delay_cdf_figure([r])  # draws an empty line, no error


def test_summary_rows_are_the_results_summary(runs):
    """The table and the results file share one summary: the same numbers, bit for bit."""
    for r, row in zip(runs, plots.summary_rows(runs), strict=True):
        s = r["summary"]
        assert (row["users_mean"], row["users_ci95"]) == (
            s["distinct_users_mean"],
            s["distinct_users_ci95"],
        )
        assert (row["fairness_mean"], row["fairness_ci95"]) == (
            s["fairness_mean"],
            s["fairness_ci95"],
        )
        assert row["p_all_users"] == s["p_all_users"]
        assert row["delay_undefined"] == s["avg_delay_undefined"]


def test_gap_cdf_uses_the_same_convention(runs):
    ratios = [0.5, 0.75, 0.75, 1.0, 1.0, 1.0]
    fig = plots.gap_figure([with_gap(runs[0], ratios)])
    (ln,) = fig.axes[1].get_lines()
    assert fig.axes[1].get_ylabel() == "Pr(ratio < r)"
    x, y = np.asarray(ln.get_xdata()), np.asarray(ln.get_ydata())
    np.testing.assert_array_equal(y, cdf(ratios, at=x).p)
    assert ln.get_drawstyle() == "steps-pre"
    # Pr(ratio < 1) = 3/6 at r = 1; the rise to 1 is drawn just after 1
    assert y[x == 1.0].tolist() == [0.5] and y[-1] == 1.0 and x[-1] > 1.0


def _family_results():
    """The hand-made family file of :mod:`family_fixture`, checked."""
    from uavmulti.analysis.results import build_results

    r = build_results(scenario="fam", policy="greedy", policy_info={}, family=FAMILY, seed=0,
                      per_episode=family_per())  # fmt: skip
    return check_results(json.loads(json.dumps(r)), "fam.json")


def test_a_familys_ccdf_is_of_the_covered_share(runs):
    fam = _family_results()
    fig = plots.ccdf_figure([fam, runs[0]], ["fam", "plain"])
    ax = fig.axes[0]
    line = next(ln for ln in ax.get_lines() if ln.get_label() == "fam")
    # shares 1 and 1/2: Pr(U / N > x) is 1 below 1/2, 1/2 up to 1, 0 at 1
    np.testing.assert_allclose(line.get_xdata(), [0.0, 0.5, 1.0])
    np.testing.assert_allclose(line.get_ydata(), [1.0, 0.5, 0.0])
    plain = next(ln for ln in ax.get_lines() if ln.get_label() == "plain")
    share = np.asarray(runs[0]["per_episode"]["distinct_users"]) / runs[0]["n_users"]
    assert plain.get_ydata()[0] == np.mean(share > 0)
    assert "U / N" in ax.get_ylabel() and ax.get_xlim() == (0.0, 1.0)


def test_a_familys_coverage_curve_runs_to_the_longest_episode_holding_shares():
    fig = plots.coverage_curve_figure([_family_results()], ["fam"])
    ax = fig.axes[0]
    line = next(ln for ln in ax.get_lines() if ln.get_label() == "fam")
    first = np.array([10, 20, 30, 40, 40, 40, 40, 40, 40]) / 40  # held at 1 after slot 5
    second = np.array([5, 10, 20, 30, 40, 45, 50, 50, 50]) / 100
    np.testing.assert_allclose(line.get_xdata(), np.arange(10))
    np.testing.assert_allclose(line.get_ydata(), [0.0, *(first + second) / 2])
    assert "U_t / N" in ax.get_ylabel()


def test_plot_results_of_a_family_file_and_a_plain_one(runs, tmp_path):
    written = plots.plot_results(None, tmp_path, results=[_family_results(), runs[0]])
    assert {p.name for p in written} >= {"ccdf.png", "coverage_curve.png", "summary.md"}
    md = (tmp_path / "summary.md").read_text()
    row = next(line for line in md.splitlines() if "`fam.json`" in line)
    assert "| 1–2 |" in row and "of 40–100 |" in row and "| 0.500 | 0.750 ± " in row
    plain = next(line for line in md.splitlines() if "`greedy.json`" in line)
    assert f"of {runs[0]['n_users']} |" in plain and "| — |" in plain


def test_plot_of_a_real_family_evaluation_with_varying_slots(tmp_path):
    """families/mixed draws T from 20 to 67: the coverage curve runs to the longest episode
    (once an error: curves of unequal length), the ccdf is of the covered share."""
    out = tmp_path / "f.json"
    evaluate("families/mixed", "random", episodes=4, seed=1, out=out, inline_episodes=2)
    plots.plot_results([out], tmp_path / "figs")
    fam = load_results(out)
    slots = fam["per_episode"]["slots"]
    assert len(set(slots)) > 1
    line = plots.coverage_curve_figure([fam], ["f"]).axes[0].get_lines()[0]
    assert len(line.get_xdata()) == max(slots) + 1
    final = np.mean(
        np.asarray(fam["per_episode"]["distinct_users"]) / fam["per_episode"]["n_users"]
    )
    assert line.get_ydata()[-1] == pytest.approx(final)
    assert fam["summary"]["covered_fraction_mean"] == pytest.approx(final)
