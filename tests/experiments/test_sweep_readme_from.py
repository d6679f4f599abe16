"""``sweep-readme --from``: a bad or hostile source changes nothing in the results folder.

Every source file is checked (present, a regular file and no symbolic link, a PNG for a figure,
UTF-8 text for the tables) before the first write; a refusal is one line, exit status 2."""

from __future__ import annotations

import os
import signal
from pathlib import Path
from typing import Any

import pytest

from uavmulti.cli.app import main
from uavmulti.experiments.readme import MAX_RESULT_FILE_BYTES, collect

PNG = b"\x89PNG\r\n\x1a\n" + b"\x00" * 40


def _run(tmp_path: Path) -> Path:
    """A sweep folder's small files: the tables and three figures."""
    run = tmp_path / "run"
    (run / "figures").mkdir(parents=True)
    (run / "table.csv").write_text("scenario,policy\npaper/large_var_k4,greedy\n")
    (run / "summary.md").write_text("# s\n")
    for i in range(3):
        (run / "figures" / f"new{i}.png").write_bytes(PNG + bytes([i]))
    return run


def _results(tmp_path: Path) -> Path:
    """A results folder with the files of an earlier sweep: six figures and the tables."""
    results = tmp_path / "docs" / "results" / "x"
    (results / "figures").mkdir(parents=True)
    for i in range(6):
        (results / "figures" / f"old{i}.png").write_bytes(PNG + b"old" + bytes([i]))
    (results / "table.csv").write_text("old\n")
    (results / "summary.md").write_text("# old\n")
    (results / "reproduction.md").write_text("# old claims\n")
    return results


def _snapshot(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in folder.rglob("*") if p.is_file()}


def _break(run: Path, how: str, tmp_path: Path) -> str:
    """Spoil the source ``run`` one way; the text the refusal must hold."""
    fig = run / "figures" / "new1.png"
    if how == "not_png":
        fig.write_bytes(b"GIF89a" + b"\x00" * 20)
        return f"{fig}: not a PNG image"
    if how == "symlink_figure":
        fig.unlink()
        fig.symlink_to("/etc/passwd")
        return f"{fig}: a symbolic link"
    if how == "symlink_table":
        (tmp_path / "elsewhere.csv").write_text("a\n")
        (run / "table.csv").unlink()
        (run / "table.csv").symlink_to(tmp_path / "elsewhere.csv")
        return f"{run / 'table.csv'}: a symbolic link"
    if how == "symlink_folder":
        (tmp_path / "other").mkdir()
        (run / "figures").rename(tmp_path / "other" / "figures")
        (run / "figures").symlink_to(tmp_path / "other" / "figures")
        return f"{run / 'figures'}: a symbolic link"
    if how == "not_utf8":
        (run / "summary.md").write_bytes(b"\xff\xfe# s\n")
        return f"{run / 'summary.md'}: not UTF-8 text"
    if how == "fifo":
        fig.unlink()
        os.mkfifo(fig)
        return f"{fig}: not a regular file"
    if how == "folder":
        fig.unlink()
        fig.mkdir()
        return f"{fig}: not a regular file"
    if how == "huge":
        with open(fig, "ab") as fh:
            fh.truncate(MAX_RESULT_FILE_BYTES + 1)  # sparse
        return f"{fig}: larger than"
    raise AssertionError(how)


HOW = ["not_png", "symlink_figure", "symlink_table", "symlink_folder", "not_utf8", "fifo",
       "folder", "huge"]  # fmt: skip


def _no_hang(seconds: int) -> None:
    def hang(*_: Any) -> None:
        raise TimeoutError("blocked on a FIFO")

    signal.signal(signal.SIGALRM, hang)
    signal.alarm(seconds)


@pytest.mark.parametrize("how", HOW)
def test_a_bad_source_changes_nothing(tmp_path: Path, how: str) -> None:
    run, results = _run(tmp_path), _results(tmp_path)
    before = _snapshot(results)
    text = _break(run, how, tmp_path)
    _no_hang(20)
    try:
        with pytest.raises(ValueError, match="--from: ") as info:
            collect(run, results)
    finally:
        signal.alarm(0)
    assert text in str(info.value) and "\n" not in str(info.value)
    assert _snapshot(results) == before  # the six figures and the tables as they were
    assert not any(p.name.endswith(".tmp") or ".tmp." in p.name for p in results.rglob("*"))


@pytest.mark.parametrize("how", ["not_png", "symlink_figure"])
def test_the_cli_refuses_in_one_line(tmp_path: Path, how: str, capsys) -> None:
    run, results = _run(tmp_path), _results(tmp_path)
    readme = tmp_path / "README.md"
    readme.write_text("x\n<!-- sweep:x:begin -->\n<!-- sweep:x:end -->\n")
    before = _snapshot(results)
    text = _break(run, how, tmp_path)
    assert main(["sweep-readme", str(results), str(readme), "--from", str(run)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("uavmulti: error: --from: ") and text in err
    assert _snapshot(results) == before
    assert b"root:" not in b"".join(_snapshot(results).values())


def test_a_good_source_replaces_the_results(tmp_path: Path) -> None:
    run, results = _run(tmp_path), _results(tmp_path)
    written = collect(run, results)
    assert sorted(p.name for p in written) == [
        "new0.png", "new1.png", "new2.png", "summary.md", "table.csv",
    ]  # fmt: skip
    assert _snapshot(results) == _snapshot(run)  # stale figures and reproduction.md gone


def test_a_source_without_figures_removes_the_old_ones(tmp_path: Path) -> None:
    run, results = _run(tmp_path), _results(tmp_path)
    for png in (run / "figures").iterdir():
        png.unlink()
    collect(run, results)
    assert not (results / "figures").exists()
    assert sorted(_snapshot(results)) == ["summary.md", "table.csv"]


def test_a_killed_figure_writers_temporary_is_no_figure(tmp_path: Path) -> None:
    """An interrupted sweep can leave the empty temporary of a figure write beside the figures
    (``.<name>.png.<8 hex>.tmp.png``): no figure, neither copied nor refused nor linked."""
    from uavmulti.experiments.readme import readme_block

    run, results = _run(tmp_path), _results(tmp_path)
    (run / "figures" / ".new1.png.0a1b2c3d.tmp.png").write_bytes(b"")
    written = collect(run, results)
    assert sorted(p.name for p in written) == [
        "new0.png", "new1.png", "new2.png", "summary.md", "table.csv",
    ]  # fmt: skip
    assert sorted(p.name for p in (results / "figures").iterdir()) == [
        "new0.png", "new1.png", "new2.png",
    ]  # fmt: skip
    (results / "figures" / ".new2.png.ffffffff.tmp.png").write_bytes(b"")  # in the results too
    (results / "summary.md").write_text("# s\n\n1 of 1 cells finished.\n\n| a |\n|---|\n| 1 |\n")
    readme = tmp_path / "README.md"
    block = readme_block(results, readme, "x")
    assert "new2.png" in block and ".tmp" not in block
