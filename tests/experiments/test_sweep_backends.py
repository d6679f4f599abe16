"""Backends: workers die with their driver, SIGTERM acts as Ctrl-C, Ray is optional, a cell's
temporaries stay under --out."""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from sweep_driver import rest_of_stderr

from uavmulti.cli.app import main
from uavmulti.experiments import backends, cells, runner
from uavmulti.experiments.cells import expand
from uavmulti.experiments.spec import load_sweep
from uavmulti.experiments.store import CELLS, WORK
from uavmulti.experiments.table import read_table

LONG = """\
name: long
scenarios: [paper/large_var_k4, paper/mobile_k4]
seeds: [0, 1, 2, 3]
policies: [greedy, random]
evaluate: {episodes: 60, seed: 1000}
"""


def _children(pid: int) -> set[int]:
    """The processes whose parent is ``pid`` (from /proc)."""
    kids = set()
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                stat = (entry / "stat").read_text()
            except OSError:
                continue
            if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
                kids.add(int(entry.name))
    return kids


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def _workers_gone(pids: set[int], within: float = 10.0) -> bool:
    end = time.monotonic() + within
    while time.monotonic() < end:
        if not any(_alive(p) for p in pids):
            return True
        time.sleep(0.1)
    return False


def _start(tmp_path: Path, prefix: str) -> tuple[subprocess.Popen[str], list[str], Path, set[int]]:
    """A sweep on 2 workers, once it has printed a line starting with ``prefix``: the driver,
    its command, its --out and its pool's worker processes."""
    path = tmp_path / "long.yaml"
    path.write_text(LONG, encoding="utf-8")
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "uavmulti", "sweep", str(path), "--out", str(out)]
    proc = subprocess.Popen([*cmd, "--workers", "2"], stderr=subprocess.PIPE, text=True)
    assert proc.stderr is not None
    for line in proc.stderr:
        if line.startswith(prefix):
            break
    else:
        raise AssertionError(f"the sweep ended before {prefix!r}")
    # the pool's workers, not the resource tracker (which ends on its own once the pipe closes)
    workers = {
        k
        for k in _children(proc.pid)
        if "spawn_main" in Path(f"/proc/{k}/cmdline").read_text(errors="replace")
    }
    assert len(workers) == 2
    return proc, cmd, out, workers


def _resume(cmd: list[str], out: Path, done: int) -> None:
    again = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert again.returncode == 0, again.stderr
    assert f"{done} of 16 cells already finished" in again.stderr
    assert len(read_table(out / "table.csv")) == 16
    assert not (out / WORK).exists()


@pytest.mark.slow
@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc")
def test_workers_die_with_a_killed_driver_and_a_rerun_resumes(tmp_path: Path) -> None:
    proc, cmd, out, workers = _start(tmp_path, "[1/")
    proc.kill()  # SIGKILL: the OOM killer, `timeout -s KILL`
    proc.wait(timeout=30)
    assert _workers_gone(workers), "workers outlived their driver"
    done = list((out / CELLS).iterdir())
    assert 1 <= len(done) < 16
    _resume(cmd, out, len(done))


@pytest.mark.slow
@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc")
def test_sigterm_stops_like_ctrl_c(tmp_path: Path) -> None:
    proc, cmd, out, workers = _start(tmp_path, "[2/")
    proc.send_signal(signal.SIGTERM)  # `timeout`, a batch scheduler
    assert proc.stderr is not None
    rest = rest_of_stderr(proc)
    assert proc.wait(timeout=60) == 130, rest
    assert "uavmulti: interrupted" in rest
    assert _workers_gone(workers)
    done = list((out / CELLS).iterdir())
    assert 2 <= len(done) < 16
    assert len(read_table(out / "table.csv")) == len(done)  # what finished, in the table
    assert not (out / WORK).exists()  # the stopped workers' folders removed
    _resume(cmd, out, len(done))


@pytest.mark.slow
def test_a_worker_whose_driver_is_already_gone_ends() -> None:
    code = (
        "import os, time\n"
        "from uavmulti.experiments.backends import _die_with_parent\n"
        "_die_with_parent(os.getppid() + 1)  # not its parent: as if the driver had died\n"
        "time.sleep(30)\n"
    )
    r = subprocess.run([sys.executable, "-c", code], timeout=60, cwd=Path.cwd())
    assert r.returncode == 1


def test_ray_backend_without_ray_names_the_extra(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setitem(sys.modules, "ray", None)  # import ray fails as if not installed
    path = tmp_path / "t.yaml"
    path.write_text(LONG, encoding="utf-8")
    out = tmp_path / "out"
    assert main(["sweep", str(path), "--out", str(out), "--backend", "ray"]) == 2
    err = capsys.readouterr().err
    assert err == 'uavmulti: error: --backend ray needs Ray: pip install "uavmulti[ray]"\n'
    assert not out.exists()
    with pytest.raises(ValueError, match=r"needs Ray: pip install"):
        next(backends._ray(expand(load_sweep(path)), 1, None, None, backends.StopRequest()))


def test_a_ray_task_works_under_the_given_folder(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    seen: list[str | None] = []
    real = cells.tempfile.TemporaryDirectory

    def spy(*args: object, dir: str | None = None, **kw: object):  # noqa: A002 - tempfile's name
        seen.append(dir)
        return real(*args, dir=dir, **kw)  # type: ignore[call-overload]

    monkeypatch.setattr(cells.tempfile, "TemporaryDirectory", spy)
    monkeypatch.setenv("OMP_NUM_THREADS", "1")  # what the task sets, put back afterwards
    path = tmp_path / "t.yaml"
    path.write_text(LONG.replace("episodes: 150", "episodes: 1"), encoding="utf-8")
    work = tmp_path / "out" / WORK
    files = backends._ray_cell(expand(load_sweep(path))[0], str(work))
    assert seen == [str(work)] and "results.json" in files
    assert work.is_dir() and not any(work.iterdir())


def test_a_stop_request_raises_only_when_checked() -> None:
    stop = backends.StopRequest()
    stop.check()  # nothing asked: nothing raised
    stop.request(signal.SIGINT)
    assert stop.requested and stop.signum == signal.SIGINT
    with pytest.raises(KeyboardInterrupt):
        stop.check()


@pytest.fixture
def live_sigint():
    """SIGINT as an interactive Python has it (KeyboardInterrupt), whatever the suite inherited:
    a shell that starts a job in the background without job control ignores SIGINT in it, and
    the stop handlers keep an ignored SIGINT ignored (below)."""
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def test_the_first_signal_is_recorded_the_second_interrupts_and_handlers_come_back(
    live_sigint,
) -> None:
    """While a sweep runs, Ctrl-C or SIGTERM must not raise at an arbitrary point (inside the
    futures' locks, the pool's manager thread would block for good and the driver hang at
    exit): the first only records the stop, a second raises at once."""
    import os

    before = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    for signum in (signal.SIGINT, signal.SIGTERM):
        with runner._stop_on_signals() as stop:
            os.kill(os.getpid(), signum)  # delivered before kill returns to Python code
            assert stop.requested and stop.signum == signum
            with pytest.raises(KeyboardInterrupt):
                os.kill(os.getpid(), signum)
                time.sleep(1)  # not reached
        assert {s: signal.getsignal(s) for s in before} == before


def test_an_ignored_sigint_stays_ignored() -> None:
    """A driver started with SIGINT ignored (``nohup``) keeps ignoring it; SIGTERM still stops."""
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        with runner._stop_on_signals() as stop:
            assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN
            assert signal.getsignal(signal.SIGTERM) is not signal.SIG_DFL
        assert not stop.requested
        assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN
    finally:
        signal.signal(signal.SIGINT, previous)


@pytest.mark.slow
def test_a_signal_while_cells_run_stops_at_the_next_poll(tmp_path: Path, live_sigint) -> None:
    """In process, on the real pool: a SIGINT raised while the second cell is being written
    leaves that cell whole, stops the run with KeyboardInterrupt soon after, and a rerun
    resumes from what was kept."""
    import os

    from uavmulti.experiments.runner import run_sweep

    path = tmp_path / "long.yaml"
    path.write_text(LONG, encoding="utf-8")
    out = tmp_path / "out"
    lines: list[str] = []

    def log(msg: str) -> None:
        lines.append(msg)
        if msg.startswith("[2/"):
            os.kill(os.getpid(), signal.SIGINT)  # recorded, not raised here
            lines.append("after the signal")

    t0 = time.monotonic()
    with pytest.raises(KeyboardInterrupt):
        run_sweep(load_sweep(path), out, workers=2, log=log)
    assert time.monotonic() - t0 < 120
    at = lines.index("after the signal")  # the handler did not raise inside the log call
    assert lines[at - 1].startswith("[2/")
    assert len([m for m in lines[at + 1 :] if m.startswith("[")]) <= 2  # at most the in-flight
    done = list((out / CELLS).iterdir())
    assert 2 <= len(done) < 16
    assert len(read_table(out / "table.csv")) == len(done)
    assert not (out / WORK).exists()
    again = run_sweep(load_sweep(path), out, workers=2, log=None)
    assert again.complete and sorted(again.skipped) == sorted(p.name for p in done)


def _big_result(_: int) -> bytes:
    return b"x" * 50_000_000  # sent through the result pipe in many writes


@pytest.mark.slow
def test_a_pool_stopped_while_a_result_is_sent_lets_its_manager_thread_end() -> None:
    """Workers terminated mid-send leave half a result in the pipe; the pool's manager thread
    must still end (the interpreter's exit joins it: before the fix the driver hung there)."""
    import multiprocessing
    import threading
    from concurrent.futures import ProcessPoolExecutor
    from concurrent.futures.process import _ExecutorManagerThread

    pool = ProcessPoolExecutor(max_workers=2, mp_context=multiprocessing.get_context("spawn"))
    futures = [pool.submit(_big_result, i) for i in range(40)]
    futures[0].result(timeout=120)  # results are flowing: the next ones are being sent
    time.sleep(0.3)
    backends.stop_pool(pool)
    managers = [t for t in threading.enumerate() if isinstance(t, _ExecutorManagerThread)]
    assert managers
    for t in managers:
        t.join(timeout=30)
    assert not any(t.is_alive() for t in managers)
