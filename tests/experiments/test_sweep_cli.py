"""``uavmulti sweep``: one-line errors before any cell, progress per cell, resume, Ctrl-C."""

from __future__ import annotations

from pathlib import Path

import pytest
from sweep_driver import rest_of_stderr

from uavmulti.cli.app import main
from uavmulti.experiments import runner
from uavmulti.experiments.store import WORK
from uavmulti.experiments.table import read_table

TINY = """\
name: tiny
scenarios: [paper/large_var_k4, paper/mobile_k4]
seeds: [0, 1]
policies: [greedy, random]
evaluate: {episodes: 3, seed: 1000}
"""


def _file(tmp_path: Path, text: str = TINY) -> Path:
    p = tmp_path / "tiny.yaml"
    p.write_text(text, encoding="utf-8")
    return p


@pytest.mark.parametrize(
    ("text", "field"),
    [
        (TINY.replace("random]", "nope]"), "policies[1]: unknown policy 'nope'"),
        (TINY.replace("seeds: [0, 1]", "seeds: []"), "seeds"),
        (TINY.replace("paper/mobile_k4]", "paper/absent]"), "scenarios[1]"),
        (TINY.replace("episodes: 3", "episodes: -3"), "evaluate.episodes"),
    ],
)
def test_bad_sweep_file_one_line_exit_2_no_cell(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], text: str, field: str
) -> None:
    path = _file(tmp_path, text)
    out = tmp_path / "out"
    assert main(["sweep", str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(f"uavmulti: error: {path}: ")
    assert field in err
    assert not out.exists()  # nothing started


def test_usage_errors(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = _file(tmp_path)
    assert main(["sweep", str(path), "--out", str(tmp_path / "o"), "--workers", "0"]) == 2
    assert "--workers" in capsys.readouterr().err
    assert main(["sweep", str(path), "--out", str(tmp_path / "o"), "--address", "auto"]) == 2
    assert "--address is for --backend ray" in capsys.readouterr().err
    assert main(["sweep", str(tmp_path / "absent.yaml"), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "absent.yaml" in err
    assert not (tmp_path / "o").exists()


@pytest.mark.slow
def test_cli_runs_and_resumes(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path, out = _file(tmp_path), tmp_path / "out"
    assert main(["sweep", str(path), "--out", str(out), "--workers", "2"]) == 0
    cap = capsys.readouterr()
    lines = [x for x in cap.err.splitlines() if x.startswith("[")]
    assert len(lines) == 8 and lines[-1].startswith("[8/8] ")
    assert f"table: {out / 'table.csv'}" in cap.out
    rows = read_table(out / "table.csv")
    assert [r["cell"] for r in rows][:2] == [
        "paper-large_var_k4__k1__greedy__s0",
        "paper-large_var_k4__k1__greedy__s1",
    ]
    assert (out / "summary.md").is_file() and (out / "sweep.json").is_file()
    assert main(["sweep", str(path), "--out", str(out)]) == 0
    assert "8 of 8 cells already finished" in capsys.readouterr().err


@pytest.mark.slow
def test_ctrl_c_keeps_finished_cells(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    path, out = _file(tmp_path), tmp_path / "out"
    seen: list[str] = []

    def interrupt_after_two(msg: str) -> None:
        if msg.startswith("["):  # a finished cell (not the estimate before the cells)
            seen.append(msg)
        if len(seen) == 2:
            raise KeyboardInterrupt

    monkeypatch.setattr(runner, "progress", interrupt_after_two)
    assert main(["sweep", str(path), "--out", str(out), "--workers", "1"]) == 130
    assert "interrupted" in capsys.readouterr().err
    kept = sorted(p.name for p in (out / "cells").iterdir())
    assert len(kept) == 2 and not (out / WORK).exists()
    assert len(read_table(out / "table.csv")) == 2
    monkeypatch.undo()
    assert main(["sweep", str(path), "--out", str(out), "--workers", "1"]) == 0
    assert "2 of 8 cells already finished" in capsys.readouterr().err
    assert len(read_table(out / "table.csv")) == 8


@pytest.mark.slow
def test_sigint_stops_the_pool_and_resume_finishes(tmp_path: Path) -> None:
    """A real Ctrl-C (SIGINT to the command): exit 130 soon, finished cells whole, no
    temporary folder left once a rerun has finished the rest."""
    import signal
    import subprocess
    import sys

    text = TINY.replace("seeds: [0, 1]", "seeds: [0, 1, 2, 3, 4, 5]").replace(
        "episodes: 3", "episodes: 150"
    )
    path, out = _file(tmp_path, text), tmp_path / "out"
    cmd = [sys.executable, "-m", "uavmulti", "sweep", str(path), "--out", str(out)]
    # the child starts with Ctrl-C's default action whatever this process inherited (a
    # process started with SIGINT ignored, as under nohup, rightly keeps ignoring it)
    proc = subprocess.Popen(
        [*cmd, "--workers", "2"],
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    assert proc.stderr is not None
    lines = []
    for line in proc.stderr:
        lines.append(line)
        if line.startswith("[2/"):
            proc.send_signal(signal.SIGINT)
            break
    rest = rest_of_stderr(proc)
    assert proc.wait(timeout=60) == 130, rest
    assert "interrupted" in rest
    done = list((out / "cells").iterdir())
    assert 2 <= len(done) < 24
    for p in done:
        assert (p / "results.json").is_file() and (p / "cell.json").is_file()
    assert len(read_table(out / "table.csv")) == len(done)
    assert not (out / WORK).exists()  # the stopped workers' folders removed
    again = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert again.returncode == 0, again.stderr
    assert f"{len(done)} of 24 cells already finished" in again.stderr
    assert len(read_table(out / "table.csv")) == 24
    assert not (out / WORK).exists()


def test_unreachable_ray_address_fails_fast(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    import socket

    pytest.importorskip("ray", reason="ray is not installed (the ray backend is optional)")
    with socket.socket() as s:  # a port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    out = tmp_path / "o"
    argv = ["sweep", str(_file(tmp_path)), "--out", str(out), "--backend", "ray"]
    assert main([*argv, "--address", f"127.0.0.1:{port}"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "no Ray cluster answers there" in err
    assert main([*argv, "--address", "nonsense"]) == 2
    assert "expected auto or HOST:PORT" in capsys.readouterr().err
    assert not out.exists()
