"""The sweep's figures: which files, the same bytes twice, the numbers drawn, one colour per
policy, and one-line errors for unreadable cell files."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
from sweep_fixture import fake_sweep, sweep_file

from uavmulti.analysis.figures import ccdf_figure
from uavmulti.analysis.metrics import ccdf
from uavmulti.cli.app import main
from uavmulti.experiments.celldata import load_cell_data, read_learning_curve
from uavmulti.experiments.figures import (
    WINDOW,
    _distribution_figures,
    _learning_figure,
    _pooled,
    _restyle,
    _styles,
    label_order,
)
from uavmulti.experiments.runner import aggregate_sweep
from uavmulti.experiments.store import CELLS

SCALING = """\
name: scaling
scenarios: [paper/large_var_k4, paper/mobile_k4]
n_uavs: [1, 2]
seeds: [0, 1, 2]
policies:
  - greedy
  - {policy: dqn, train: {episodes: 3}, scenarios: [paper/mobile_k4]}
  - oracle
evaluate: {episodes: 5, seed: 0}
"""


TINY = """\
name: tiny
scenarios: [paper/large_var_k4]
seeds: [0, 1]
policies: [greedy]
evaluate: {episodes: 4, seed: 0}
"""


def _figures(out: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted((out / "figures").glob("*"))}


def test_figures_are_written_and_the_same_bytes_twice(tmp_path: Path) -> None:
    sweep = sweep_file(tmp_path, SCALING)
    out = tmp_path / "run"
    fake_sweep(sweep, out)
    assert aggregate_sweep(sweep, out) == 2 * 2 * 3 * 2 + 2 * 3
    first = _figures(out)
    lv, mb = "paper-large_var_k4", "paper-mobile_k4"
    assert sorted(first) == sorted(
        [f"{lv}__k{k}__{kind}.png" for k in (1, 2) for kind in ("ccdf", "delay_cdf")]
        + [f"{mb}__k{k}__{kind}.png" for k in (1, 2) for kind in ("ccdf", "delay_cdf")]
        + [f"{mb}__k{k}__learning_curve.png" for k in (1, 2)]  # only where a policy is trained
        + [f"{lv}__scaling.png", f"{mb}__scaling.png"]
    )
    assert all(b.startswith(b"\x89PNG") for b in first.values())
    # from a fresh copy of the cells: the same bytes
    copy = tmp_path / "copy"
    shutil.copytree(out / CELLS, copy / CELLS)
    aggregate_sweep(sweep, copy)
    assert _figures(copy) == first
    assert not list((out / "figures").glob(".*"))  # no temporary file left
    assert not (out / "reproduction.md").exists()  # not the paper's sweep: no reproduction


def _data(tmp_path: Path, text: str = SCALING):
    sweep = sweep_file(tmp_path, text)
    out = tmp_path / "run"
    cells = fake_sweep(sweep, out)
    return [load_cell_data(out, c) for c in cells]


def test_learning_curve_is_the_mean_across_seeds_of_moving_means(tmp_path: Path) -> None:
    data = _data(tmp_path)
    group = [d for d in data if d.cell.scenario_name == "paper/mobile_k4" and d.cell.n_uavs == 1]
    fig = _learning_figure(group, label_order(data), _styles(data))
    ax = fig.axes[0]
    line = next(ln for ln in ax.get_lines() if ln.get_label().startswith("dqn-default"))
    curves = [d.curve for d in group if d.curve is not None]
    assert len(curves) == 3
    by_hand = np.mean(
        [[c[i : i + WINDOW].mean() for i in range(c.size - WINDOW + 1)] for c in curves], axis=0
    )
    np.testing.assert_allclose(line.get_ydata(), by_hand, rtol=1e-12)
    assert line.get_xdata()[0] == WINDOW  # the first full window ends at episode WINDOW
    # the untrained policies are reference lines at their evaluation mean across seeds
    ref = next(ln for ln in ax.get_lines() if ln.get_label().startswith("greedy"))
    greedy = np.mean([d.users_mean for d in group if d.cell.label == "greedy"])
    assert ref.get_ydata()[0] == pytest.approx(greedy)
    # no trained policy: no learning-curve figure
    lv = [d for d in data if d.cell.scenario_name == "paper/large_var_k4" and d.cell.n_uavs == 1]
    assert _learning_figure(lv, label_order(data), _styles(data)) is None


def test_ccdf_pools_the_seeds_and_colours_follow_the_policy(tmp_path: Path) -> None:
    data = _data(tmp_path)
    order, styles = label_order(data), _styles(data)
    assert order == ["greedy", "oracle", "dqn-default"]  # in every group first
    assert styles["oracle"]["color"] == "black" and styles["oracle"]["linestyle"] == "--"
    colours = {}
    for scn in ("paper/large_var_k4", "paper/mobile_k4"):
        group = [d for d in data if d.cell.scenario_name == scn and d.cell.n_uavs == 1]
        stem = tmp_path / "figs" / scn.replace("/", "-")
        paths = _distribution_figures(group, order, styles, stem)
        assert [p.name.split("__")[-1] for p in paths] == ["ccdf.png", "delay_cdf.png"]
        greedy = [d for d in group if d.cell.label == "greedy"]
        pooled = np.concatenate([d.distinct_users for d in greedy])
        expected = ccdf(pooled, 100)
        # the figure as _distribution_figures draws it (saving clears it): read its line
        fig = _restyle(ccdf_figure([_pooled(greedy)], ["greedy"]), [styles["greedy"]], "lower left")
        np.testing.assert_allclose(fig.axes[0].get_lines()[0].get_ydata(), expected)
        colours[scn] = fig.axes[0].get_lines()[0].get_color()
    assert colours["paper/large_var_k4"] == colours["paper/mobile_k4"] == styles["greedy"]["color"]


def test_bad_learning_curve_is_one_line_naming_the_file(tmp_path: Path) -> None:
    bad = tmp_path / "learning_curve.csv"
    bad.write_text("episode,timesteps\n1,67\n", encoding="utf-8")
    with pytest.raises(ValueError, match=r"learning_curve\.csv: missing column 'distinct_users'"):
        read_learning_curve(bad)
    bad.write_text("episode,distinct_users\n1,many\n", encoding="utf-8")
    with pytest.raises(ValueError, match=r"learning_curve\.csv: line 2: "):
        read_learning_curve(bad)
    bad.write_text("episode,distinct_users\n3,5\n1,7\n2,6\n", encoding="utf-8")
    assert read_learning_curve(bad).tolist() == [7.0, 6.0, 5.0]  # in episode order


def test_aggregate_only_errors_are_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    sweep = sweep_file(tmp_path, TINY)
    path = tmp_path / "sweep.yaml"
    assert main(["sweep", str(path), "--out", str(tmp_path / "absent"), "--aggregate-only"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "absent: no such sweep folder" in err
    out = tmp_path / "run"
    cells = fake_sweep(sweep, out)
    (out / CELLS / cells[0].id / "results.json").write_text("{", encoding="utf-8")
    assert main(["sweep", str(path), "--out", str(out), "--aggregate-only"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"{cells[0].id}/results.json: not a JSON results file" in err
    (out / CELLS / cells[0].id / "results.json").unlink()
    shutil.rmtree(out / CELLS / cells[0].id)  # an unfinished cell is simply not drawn
    assert main(["sweep", str(path), "--out", str(out), "--aggregate-only"]) == 0
    assert f"{len(cells) - 1} finished cells aggregated" in capsys.readouterr().out
    assert "paper-large_var_k4__k1__ccdf.png" in _figures(out)
