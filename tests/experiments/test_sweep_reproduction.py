"""reproduction.md: the claims' statistics and verdicts on hand-made cells, pending and missing
cells, sweeps without the paper's policies (no file, no error), and the bootstrap."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from sweep_fixture import PAPER, fake_sweep, sweep_file

from uavmulti.experiments.aggregate import bootstrap_statistic
from uavmulti.experiments.celldata import CellData, load_cell_data
from uavmulti.experiments.cells import Cell, expand
from uavmulti.experiments.claims import Estimate, Interval, verdict
from uavmulti.experiments.reproduction import reproduction_markdown, write_reproduction
from uavmulti.experiments.runner import aggregate_sweep


def test_interval_and_verdict_by_hand() -> None:
    gt0 = Interval(0.0, low_open=True)
    assert not gt0.contains(0.0) and gt0.contains(1e-9)
    band = Interval(1 / 0.85, 1 / 0.80)
    assert band.text(2) == "in [1.18, 1.25]" and gt0.text(1) == "> 0.0"
    assert Interval(0.0, 0.0).text(0) == "= 0"
    assert verdict(Estimate(1.2, 1.19, 1.21, 5), band) == "holds"
    assert verdict(Estimate(1.5, 1.4, 1.6, 5), band) == "does not hold"
    assert verdict(Estimate(1.2, 1.0, 1.3, 5), band).startswith("inconclusive")
    assert verdict(Estimate(0.5, -0.1, 1.0, 5), gt0).startswith("inconclusive")
    assert verdict(Estimate(-1.0, -2.0, 0.0, 5), gt0) == "does not hold"  # 0 is not > 0
    assert verdict(Estimate(1.2, math.nan, math.nan, 1), band) == "holds (one seed: no interval)"
    assert verdict(Estimate(0.0, math.nan, math.nan, 2, exact=True), Interval(0, 0)) == "holds"
    assert verdict(Estimate(1.0, math.nan, math.nan, 2, exact=True), Interval(0, 0)) == (
        "does not hold"
    )
    assert verdict(None, band) == "pending (cells not finished)"


def test_bootstrap_statistic_pairs_seeds_within_a_group() -> None:
    b = [50.0, 60.0, 70.0, 80.0, 55.0]
    a = [x + 10 for x in b]
    # paired: a - b is 10 in every resample
    assert bootstrap_statistic([[a, b]], lambda x, y: x - y) == (10.0, 10.0, 10.0)
    # independent: the spread of the seeds shows
    est, lo, hi = bootstrap_statistic([[a], [b]], lambda x, y: x - y)
    assert est == pytest.approx(10.0) and lo < 5 < 15 < hi
    again = bootstrap_statistic([[a], [b]], lambda x, y: x - y)
    assert again == (est, lo, hi)  # a fixed generator
    est, lo, hi = bootstrap_statistic([[[3.0], [2.0]]], lambda x, y: x / y)
    assert est == 1.5 and math.isnan(lo) and math.isnan(hi)  # one seed: no interval
    # a zero denominator: the ratio is infinite in every resample, 0 / 0 never defined
    assert bootstrap_statistic([[[1.0, 1.0], [0.0, 0.0]]], lambda x, y: x / y) == ((math.inf,) * 3)
    est, lo, hi = bootstrap_statistic([[[0.0, 0.0], [0.0, 0.0]]], lambda x, y: x / y)
    assert math.isnan(est) and math.isnan(lo) and math.isnan(hi)


def _cell_data(cell: Cell, users: list[int], delay: float = 10.0) -> CellData:
    u = np.asarray(users, dtype=np.int64)
    return CellData(cell, 100, 67, u, np.full(u.size, delay), None)


def _rows(text: str) -> dict[tuple[str, str, str], list[str]]:
    """Claim rows by (figure, scenario, start of the test) -> [ours, seeds, verdict]."""
    out = {}
    for line in text.splitlines():
        cols = [c.strip() for c in line.strip("|").split("|")]
        if len(cols) == 7 and cols[0] not in ("Fig.", "---"):
            out.setdefault((cols[0], cols[1], cols[3][:24]), cols[4:])
    return out


def _paper_cells(tmp_path: Path, text: str = PAPER) -> list[Cell]:
    return expand(sweep_file(tmp_path, text))


def _hand_data(cells: list[Cell]) -> list[CellData]:
    """Hand-set users (6 episodes per cell) with known ratios and counts."""
    levels = {
        ("paper/large_var_k4", "dqn-paper"): [72] * 6,  # 72 / 60 = 1.2: 15-20 % above greedy
        ("paper/large_var_k4", "greedy"): [60] * 6,
        ("paper/small_var_k4", "dqn-paper"): [100, 100, 100, 90, 90, 90],  # Pr(U = 100) = 0.5
        ("paper/small_var_k4", "greedy"): [99, 80, 80, 80, 80, 80],  # never 100
        ("paper/mobile_k4", "dqn-paper"): [70] * 6,
        ("paper/mobile_k4", "greedy"): [80] * 6,  # the DQN below greedy: does not hold
        ("paper/large_var_k4", "oracle"): [100] * 6,
        ("paper/small_var_k4", "oracle"): [100] * 6,
        ("paper/mobile_k4", "oracle"): [100] * 6,
    }
    out = []
    for c in cells:
        users = levels.get((c.scenario_name, c.label), [50] * 6)
        if c.scenario_name == "paper/mobile_k4" and c.label == "dqn-rnn":
            users = [75 if c.seed == 0 else 65] * 6  # one seed above the CNN, one below
        out.append(_cell_data(c, users))
    return out


def test_claims_on_hand_made_cells(tmp_path: Path) -> None:
    cells = _paper_cells(tmp_path)
    text = reproduction_markdown("paper", cells, _hand_data(cells))
    assert text is not None
    rows = _rows(text)
    lv, sv, mb = "paper/large_var_k4", "paper/small_var_k4", "paper/mobile_k4"
    assert rows[("3", lv, "`dqn-paper` / greedy use")] == ["1.200 [1.200, 1.200]", "2", "holds"]
    assert rows[("5", sv, "`dqn-paper` Pr(U = 100) ")] == ["0.500 [0.500, 0.500]", "2", "holds"]
    assert rows[("5", sv, "greedy episodes with U =")] == ["0 of 12 episodes", "2", "holds"]
    # most users in one episode: 100 for the DQN, 99 for greedy in each seed
    assert rows[("5", sv, "per seed, most users in ")][0] == "1.0 [1.0, 1.0]"
    assert rows[("7", mb, "`dqn-paper` / greedy use")][2] == "does not hold"
    ours, seeds, rnn = rows[("7", mb, "`dqn-rnn` minus the CNN ")]
    assert ours == "0.00 [-5.00, 5.00]" and rnn.startswith("inconclusive")
    # Fig. 2 averages over the sweep's scenarios: 72/100, 95/100, 70/100
    fig2 = next(v for k, v in rows.items() if k[0] == "2" and "dqn-paper" in k[2])
    assert fig2[0].startswith(f"{(0.72 + 0.95 + 0.70) / 3:.3f}") and fig2[2] == "does not hold"
    # claims about scenarios the sweep lacks (8 clusters) are left out, not pending
    assert "paper/large_var_k8" not in text and "with 8 clusters minus" not in text
    # the second section repeats the DQN claims with our default DQN
    assert "## The same claims with `dqn-default`" in text
    assert rows[("3", lv, "`dqn-default` / greedy u")][0] == "0.833 [0.833, 0.833]"
    # the users table: mean across seeds per scenario and label
    assert f"| {lv} | 72.0 [72.0, 72.0] | 50.0 [50.0, 50.0] |  | 60.0 [60.0, 60.0] |" in text


def test_unfinished_cells_are_pending_and_one_seed_has_no_interval(tmp_path: Path) -> None:
    cells = _paper_cells(tmp_path)
    data = [d for d in _hand_data(cells) if d.cell.label != "greedy"]
    rows = _rows(reproduction_markdown("paper", cells, data) or "")
    assert rows[("3", "paper/large_var_k4", "`dqn-paper` / greedy use")] == [
        "—",
        "—",
        "pending (cells not finished)",
    ]
    # finished, but no episode of random covered anyone: its delay is undefined, not pending
    nobody = [
        CellData(d.cell, 100, 67, np.zeros(6, np.int64), np.full(6, np.nan), None)
        if d.cell.label == "random"
        else d
        for d in _hand_data(cells)
    ]
    rows = _rows(reproduction_markdown("paper", cells, nobody) or "")
    assert rows[("4", "paper/large_var_k4", "`dqn-paper` / random mea")] == [
        "n/a",
        "0",
        "undefined",
    ]
    one = _paper_cells(tmp_path, PAPER.replace("seeds: [0, 1]", "seeds: [0]"))
    rows = _rows(reproduction_markdown("paper", one, _hand_data(one)) or "")
    assert rows[("3", "paper/large_var_k4", "`dqn-paper` / greedy use")] == [
        "1.200",
        "1",
        "holds (one seed: no interval)",
    ]


def test_a_sweep_without_the_papers_policies_gets_no_reproduction(tmp_path: Path) -> None:
    tiny = """\
name: tiny
scenarios: [paper/large_var_k4, paper/mobile_k4]
seeds: [0, 1]
policies: [greedy, random, {policy: dqn, train: {episodes: 3}}]
evaluate: {episodes: 4, seed: 0}
"""
    cells = _paper_cells(tmp_path, tiny)
    data = [_cell_data(c, [50] * 4) for c in cells]
    assert reproduction_markdown("tiny", cells, data) is None
    assert not write_reproduction(tmp_path / "reproduction.md", "tiny", cells, data)
    assert not (tmp_path / "reproduction.md").exists()
    # the paper's labels on other scenarios: no claim applies either
    other = PAPER.replace(
        "[paper/large_var_k4, paper/small_var_k4, paper/mobile_k4]", "[paper_wide/mobile_k4]"
    ).replace("scenarios: [paper/mobile_k4]}", "scenarios: [paper_wide/mobile_k4]}")
    cells = _paper_cells(tmp_path, other)
    assert reproduction_markdown("x", cells, [_cell_data(c, [50] * 6) for c in cells]) is None


def test_the_aggregate_writes_the_same_reproduction_twice(tmp_path: Path) -> None:
    sweep = sweep_file(tmp_path, PAPER)
    out = tmp_path / "run"
    fake_sweep(sweep, out)
    aggregate_sweep(sweep, out)
    text = (out / "reproduction.md").read_text(encoding="utf-8")
    cells = expand(sweep)
    again = reproduction_markdown("paper", cells, [load_cell_data(out, c) for c in cells])
    assert again == text  # from the files the aggregate read: the same text
    assert text.startswith("# The paper's claims beside ours — sweep paper\n")
    assert f"{len(expand(sweep))} of {len(expand(sweep))} cells finished" in text
    assert "pending" not in text
