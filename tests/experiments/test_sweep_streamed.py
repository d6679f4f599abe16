"""Cells stream their episodes: a cell of more than 1,000 episodes is a format-2 results file
plus its JSON Lines file, and the table, the figures and the reproduction read it; a cell of an
older run (format 1, no lines file) still reads."""

from __future__ import annotations

import json
import math
import shutil
import tracemalloc
from pathlib import Path

import pytest

from uavmulti.analysis.results import iter_episodes, load_results
from uavmulti.experiments.celldata import load_cell_data
from uavmulti.experiments.cells import EPISODES_FILE, RESULTS_FILE, expand, run_cell
from uavmulti.experiments.runner import aggregate_sweep, run_sweep
from uavmulti.experiments.spec import load_sweep
from uavmulti.experiments.store import CELLS
from uavmulti.experiments.table import read_table

#: A scenario small enough for 1,500 episodes in a few seconds: 8 users, 4 slots.
SCENARIO = """\
name: test/streamed_tiny
description: a tiny scenario for the streamed-cell test
uavs: {count: 1, slots: 4}
users:
  count: 8
  clusters:
    - {weight: 1.0, mean: [500, 500], variance: 10000}
"""

SWEEP = """\
name: streamed
scenarios: [tiny.yaml]
seeds: [0]
policies: [random]
evaluate: {{episodes: {episodes}, seed: 7}}
"""


def _sweep(tmp_path: Path, episodes: int):
    (tmp_path / "tiny.yaml").write_text(SCENARIO, encoding="utf-8")
    p = tmp_path / "sweep.yaml"
    p.write_text(SWEEP.format(episodes=episodes), encoding="utf-8")
    return load_sweep(p)


@pytest.mark.slow
def test_a_long_cell_is_format_2_and_every_reader_reads_it(tmp_path: Path) -> None:
    sweep = _sweep(tmp_path, 1500)
    out = tmp_path / "run"
    outcome = run_sweep(sweep, out, workers=1, log=None)
    assert outcome.complete and len(outcome.computed) == 1
    (cell,) = expand(sweep)
    folder = out / CELLS / cell.id
    assert sorted(p.name for p in folder.iterdir()) == sorted(
        ["cell.json", RESULTS_FILE, EPISODES_FILE]
    )
    raw = json.loads((folder / RESULTS_FILE).read_text(encoding="utf-8"))
    assert raw["format"] == 2 and "per_episode" not in raw
    assert raw["episodes_file"] == EPISODES_FILE and raw["episodes"] == 1500
    recs = list(iter_episodes(folder / EPISODES_FILE))
    assert len(recs) == 1500
    assert [r["seed"] for r in recs] == list(range(cell.eval_seed, cell.eval_seed + 1500))
    users = [r["distinct_users"] for r in recs]
    assert len(set(users)) > 1  # random covers different numbers: the mean below means something
    assert raw["distinct_users_counts"] == [users.count(n) for n in range(9)]
    # the table's row: the mean over the lines (summed in order, as the summary sums)
    (row,) = read_table(out / "table.csv")
    assert row["episodes"] == "1500"
    assert float(row["distinct_users_mean"]) == math.fsum(users) / 1500
    p_all = sum(u == 8 for u in users) / 1500
    assert float(row["p_all_users"]) == p_all
    # the aggregate's per-episode values are the lines' values
    data = load_cell_data(out, cell)
    assert data.distinct_users.tolist() == users
    delays = [r["avg_delay"] for r in recs]
    assert [None if math.isnan(x) else x for x in data.avg_delay.tolist()] == delays
    assert load_results(folder / RESULTS_FILE)["per_episode"]["distinct_users"] == users
    # figures of the per-episode distributions are written
    figs = sorted(p.name for p in (out / "figures").iterdir())
    stem = "test-streamed_tiny__k1"
    assert figs == [f"{stem}__ccdf.png", f"{stem}__delay_cdf.png"], figs
    assert all((out / "figures" / f).stat().st_size > 1000 for f in figs)
    assert "1 of 1 cells finished" in (out / "summary.md").read_text(encoding="utf-8")


def test_a_short_cell_keeps_format_1_and_adds_the_lines(tmp_path: Path) -> None:
    sweep = _sweep(tmp_path, 12)
    (cell,) = expand(sweep)
    files = run_cell(cell, str(tmp_path))
    res = json.loads(files[RESULTS_FILE])
    assert res["format"] == 1 and "episodes_file" not in res
    lines = [json.loads(x) for x in files[EPISODES_FILE].decode().splitlines()]
    assert [r["distinct_users"] for r in lines] == res["per_episode"]["distinct_users"]
    assert [r["avg_delay"] for r in lines] == res["per_episode"]["avg_delay"]
    assert [r["trajectory"] for r in lines] == res["per_episode"]["trajectory"]
    assert not list(tmp_path.glob("uavmulti-cell-*"))  # the temporary folder is gone


def test_a_cell_of_an_older_run_without_lines_still_reads(tmp_path: Path) -> None:
    sweep = _sweep(tmp_path, 12)
    out = tmp_path / "run"
    run_sweep(sweep, out, workers=1, log=None)
    (cell,) = expand(sweep)
    folder = out / CELLS / cell.id
    table = (out / "table.csv").read_bytes()
    figs = {p.name: p.read_bytes() for p in (out / "figures").iterdir()}
    (folder / EPISODES_FILE).unlink()  # what the code before streaming left
    assert aggregate_sweep(sweep, out) == 1
    assert (out / "table.csv").read_bytes() == table
    assert {p.name: p.read_bytes() for p in (out / "figures").iterdir()} == figs


def test_a_format_2_cell_without_its_lines_is_a_one_line_error(tmp_path: Path) -> None:
    sweep = _sweep(tmp_path, 12)
    (cell,) = expand(sweep)
    folder = tmp_path / "run" / CELLS / cell.id
    folder.mkdir(parents=True)
    files = run_cell(cell, str(tmp_path))
    res = json.loads(files[RESULTS_FILE])
    del res["per_episode"]
    res |= {"format": 2, "episodes_file": EPISODES_FILE}
    (folder / RESULTS_FILE).write_text(json.dumps(res), encoding="utf-8")
    with pytest.raises(ValueError, match="episodes_file: no such file") as err:
        load_cell_data(tmp_path / "run", cell)
    assert "\n" not in str(err.value)
    (folder / EPISODES_FILE).write_bytes(files[EPISODES_FILE])
    assert load_cell_data(tmp_path / "run", cell).distinct_users.size == 12
    shutil.rmtree(folder)


def _peak(cell) -> tuple[int, int]:
    """The tracemalloc peak of ``run_cell`` and the size of the lines file it ships."""
    tracemalloc.start()
    try:
        files = run_cell(cell)
        return tracemalloc.get_traced_memory()[1], len(files[EPISODES_FILE])
    finally:
        tracemalloc.stop()


@pytest.mark.slow
def test_memory_of_a_cell_does_not_grow_with_its_trajectories(tmp_path: Path) -> None:
    """Reported, not a timing: the peak of Python allocations of 5,000 episodes against 1,000
    (format 1, the lists in memory) and 1,001 (streamed); past 1,000 the only thing that grows
    with the episodes is the lines file's bytes, which the cell ships to the driver."""
    inline, small, large = (expand(_sweep(tmp_path, n))[0] for n in (1000, 1001, 5000))
    _peak(small)  # imports and caches out of the way
    (a, _), (b, _), (c, size) = _peak(inline), _peak(small), _peak(large)
    print(
        f"tracemalloc peak: 1,000 episodes {a / 2**20:.2f} MiB, 1,001 {b / 2**20:.2f} MiB, "
        f"5,000 {c / 2**20:.2f} MiB (lines file {size / 2**20:.2f} MiB)"
    )
    assert c <= 1.1 * a
    assert c - b <= size + 2**18  # the growth is the lines file's bytes, no objects per episode
