"""The sweep folder: temporaries out of the cell-id namespace, and one run at a time."""

from __future__ import annotations

import fcntl
import os
from pathlib import Path

import pytest

from uavmulti.cli.app import main
from uavmulti.experiments.cells import expand
from uavmulti.experiments.runner import run_sweep
from uavmulti.experiments.spec import load_sweep
from uavmulti.experiments.store import (
    CELLS,
    LOCK,
    WORK,
    clean_temporary,
    lock_out,
    write_cell,
)
from uavmulti.experiments.table import read_table
from uavmulti.scenario import SCENARIO_DIR

ONE = """\
name: one
scenarios: [{scenario}]
seeds: [0]
policies: [greedy]
evaluate: {{episodes: 2, seed: 5}}
"""


def _renamed_scenario(tmp_path: Path, name: str) -> Path:
    """A copy of paper/large_var_k4 whose name is ``name``."""
    text = (SCENARIO_DIR / "paper" / "large_var_k4.yaml").read_text(encoding="utf-8")
    path = tmp_path / "renamed.yaml"
    path.write_text(text.replace("name: paper/large_var_k4", f"name: {name}", 1), "utf-8")
    return path


def _sweep_file(tmp_path: Path, scenario: str, name: str = "one.yaml") -> Path:
    path = tmp_path / name
    path.write_text(ONE.format(scenario=scenario), encoding="utf-8")
    return path


@pytest.mark.slow
def test_a_scenario_named_like_a_temporary_keeps_its_cells(tmp_path: Path) -> None:
    _renamed_scenario(tmp_path, ".tmp-x")
    sweep = load_sweep(_sweep_file(tmp_path, "renamed.yaml"))
    out = tmp_path / "run"
    first = run_sweep(sweep, out, workers=1, log=None)
    (cell,) = expand(sweep)
    assert cell.id == ".tmp-x__k1__greedy__s0"
    assert first.complete and (out / CELLS / cell.id / "results.json").is_file()
    assert [r["cell"] for r in read_table(out / "table.csv")] == [cell.id]
    again = run_sweep(sweep, out, workers=1, log=None)
    assert again.skipped == [cell.id] and again.computed == []


@pytest.mark.slow
def test_a_sweep_nested_in_another_sweeps_folder_survives_its_rerun(tmp_path: Path) -> None:
    outer = load_sweep(_sweep_file(tmp_path, "paper/large_var_k4"))
    out = tmp_path / "run"
    run_sweep(outer, out, workers=1, log=None)
    nested = out / CELLS / ".tmp-x"
    run_sweep(outer, nested, workers=1, log=None)  # a user's sweep written there
    assert (nested / "table.csv").is_file()
    run_sweep(outer, out, workers=1, log=None)
    assert (nested / "table.csv").is_file() and (nested / CELLS).is_dir()


def test_clean_up_removes_only_the_sweeps_own_temporaries(tmp_path: Path) -> None:
    out = tmp_path / "run"
    work = out / WORK
    ours = [work / ("stage-" + "0123456789abcdef"), work / "uavmulti-cell-k3j_x9"]
    theirs = [work / "notes", work / "stage-xyz", out / CELLS / ".tmp-a-deadbeef"]
    for p in ours + theirs:
        p.mkdir(parents=True)
        (p / "f").write_text("x")
    assert clean_temporary(out) == 2
    assert not any(p.exists() for p in ours)
    assert all((p / "f").is_file() for p in theirs)


def test_write_cell_stages_outside_the_cells_folder(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    out = tmp_path / "run"
    seen: list[tuple[Path, Path]] = []
    real_rename = os.rename

    def spy(src: Path, dst: Path) -> None:
        seen.append((Path(src), Path(dst)))
        real_rename(src, dst)

    monkeypatch.setattr(os, "rename", spy)
    write_cell(out, "c__k1__l__s0", {"cell.json": b"{}"})
    ((src, dst),) = seen
    assert src.parent == out / WORK and dst == out / CELLS / "c__k1__l__s0"
    assert (dst / "cell.json").read_bytes() == b"{}"


def test_a_second_run_into_a_folder_in_use_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = _sweep_file(tmp_path, "paper/large_var_k4")
    sweep = load_sweep(path)
    out = tmp_path / "run"
    (cell,) = expand(sweep)
    # what a first run has in flight: a finished cell and a cell being written
    write_cell(out, cell.id, {"cell.json": b"{}"})
    staged = out / WORK / ("stage-" + "ab" * 8)
    staged.mkdir(parents=True)
    fd = os.open(out / LOCK, os.O_RDWR | os.O_CREAT)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        os.write(fd, b"4242\n")
        assert main(["sweep", str(path), "--out", str(out)]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1, err
        assert err.startswith(f"uavmulti: error: --out {out}: another sweep is running")
        assert "(process 4242)" in err
        assert "removed" not in err
        assert staged.is_dir() and (out / CELLS / cell.id / "cell.json").is_file()
    finally:
        os.close(fd)


@pytest.mark.slow
def test_a_stale_lock_file_does_not_block(tmp_path: Path) -> None:
    sweep = load_sweep(_sweep_file(tmp_path, "paper/large_var_k4"))
    out = tmp_path / "run"
    out.mkdir()
    (out / LOCK).write_text("999999\n")  # left by a killed run: no process holds it
    assert run_sweep(sweep, out, workers=1, log=None).complete
    assert not (out / WORK).exists()  # the temporaries' folder removed once empty


def test_links_in_place_of_the_sweeps_own_files_are_refused(tmp_path: Path) -> None:
    elsewhere = tmp_path / "elsewhere"
    (elsewhere / ("stage-" + "cd" * 8)).mkdir(parents=True)
    (elsewhere / "lock").write_text("keep")
    out = tmp_path / "run"
    out.mkdir()
    (out / WORK).symlink_to(elsewhere)
    with pytest.raises(ValueError, match=r"\.sweep-work: expected the sweep's own folder"):
        clean_temporary(out)
    assert (elsewhere / ("stage-" + "cd" * 8)).is_dir()
    (out / LOCK).symlink_to(elsewhere / "lock")
    with pytest.raises(OSError):
        with lock_out(out):
            pass
    assert (elsewhere / "lock").read_text() == "keep"
