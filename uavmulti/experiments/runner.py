"""Running a sweep: skip what is finished, run the rest, write the table and the summary.

:func:`run_sweep` checks the whole sweep first (:func:`.check.check_sweep`: nothing is
written before), locks ``out`` (:func:`.store.lock_out`: a second run into it is refused),
checks every finished cell against the sweep (:func:`.store.check_finished`),
removes what an interrupted run left, runs the remaining cells on the backend, writes each
cell's folder as it arrives and, at the end (also after Ctrl-C or failed cells), ``table.csv``
and the aggregate (``summary.md``, ``figures/``, ``reproduction.md``:
:func:`.aggregate.write_aggregate`) over the finished cells, and ``sweep.json`` (the cells'
definitions). Ctrl-C or SIGTERM (``timeout``, a batch scheduler) stops it: the finished cells
kept, the workers stopped, the temporaries removed, the aggregate written, then
:class:`KeyboardInterrupt`. While cells run, the signal only records the request
(:class:`.backends.StopRequest`) and the run stops at its next safe point, within a fraction
of a second (a second signal interrupts at once); a cell being written is written whole.
:func:`aggregate_sweep` rewrites the table and the aggregate alone (a signal stops it the same
way: once they are written; a second one at once, and no figure's temporary is left).
"""

from __future__ import annotations

import contextlib
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..io import write_json
from .aggregate import write_aggregate
from .backends import StopRequest, check_backend, run_cells
from .cells import Cell, expand
from .check import check_sweep
from .spec import Sweep
from .store import WORK, check_finished, clean_temporary, finished, lock_out, work_dir, write_cell
from .table import cell_row, write_table

__all__ = ["SweepOutcome", "aggregate_sweep", "progress", "run_sweep"]


@dataclass
class SweepOutcome:
    """What :func:`run_sweep` did: cells computed now, skipped (finished before) and failed."""

    total: int
    computed: list[str] = field(default_factory=list)
    skipped: list[str] = field(default_factory=list)
    failed: dict[str, str] = field(default_factory=dict)

    @property
    def complete(self) -> bool:
        return len(self.computed) + len(self.skipped) == self.total


def progress(msg: str) -> None:
    """Print a progress line on stderr (what ``uavmulti sweep`` passes as ``log``)."""
    print(msg, file=sys.stderr, flush=True)


def _finish(out: Path, sweep: Sweep, cells: list[Cell]) -> None:
    rows = [cell_row(out, c) for c in cells if finished(out, c)]
    write_table(out / "table.csv", rows)
    write_aggregate(out, sweep.name, cells, rows)


def aggregate_sweep(sweep: Sweep, out: str | Path) -> int:
    """Rewrite the table, summary, figures and reproduction of ``sweep`` in ``out`` from its
    finished cells, running none; how many cells are finished."""
    out = Path(out)
    if not out.is_dir():
        raise ValueError(f"--out {out}: no such sweep folder")
    cells = expand(sweep)
    done = [c for c in cells if finished(out, c)]
    for c in done:
        check_finished(out, c)
    with _stop_on_signals() as stop:  # as in a sweep: no figure left half written
        _finish(out, sweep, cells)
        stop.check()
    return len(done)


@contextlib.contextmanager
def _stop_on_signals() -> Iterator[StopRequest]:
    """While the block runs (in the main thread only), the first Ctrl-C or SIGTERM records a
    stop request instead of raising at an arbitrary point; a second one raises
    :class:`KeyboardInterrupt` at once. A SIGINT ignored from the start (``nohup``) stays
    ignored."""
    stop = StopRequest()
    if threading.current_thread() is not threading.main_thread():
        yield stop
        return

    def handler(signum: int, frame: Any) -> None:
        if stop.requested:
            raise KeyboardInterrupt
        stop.request(signum)

    signums = [signal.SIGTERM]
    if signal.getsignal(signal.SIGINT) is not signal.SIG_IGN:
        signums.append(signal.SIGINT)
    previous = {s: signal.signal(s, handler) for s in signums}
    try:
        yield stop
    finally:
        for s, h in previous.items():
            signal.signal(s, h)


def run_sweep(
    sweep: Sweep,
    out: str | Path,
    backend: str = "local",
    workers: int = 1,
    address: str | None = None,
    log: Callable[[str], None] | None = None,
    allow_large: bool = False,
) -> SweepOutcome:
    """Run every unfinished cell of ``sweep`` into ``out`` (module docstring); ``log`` gets one
    line per finished cell (e.g. :func:`progress`; None: quiet). ``allow_large`` lets a sweep
    past the bound on its episode files run (:func:`.check.check_sweep`)."""
    say = log or (lambda _msg: None)
    check_backend(backend, workers, address)
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out {out}: exists and is not a folder")
    estimate = check_sweep(sweep, allow_large=allow_large)
    out.mkdir(parents=True, exist_ok=True)
    with lock_out(out), _stop_on_signals() as stop:
        say(estimate)
        outcome = _run(sweep, out, backend, workers, address, say, stop)
        stop.check()  # asked for while the last cell or the aggregate was written
        return outcome


def _run(
    sweep: Sweep,
    out: Path,
    backend: str,
    workers: int,
    address: str | None,
    say: Callable[[str], None],
    stop: StopRequest,
) -> SweepOutcome:
    cells = expand(sweep)
    done = [c for c in cells if finished(out, c)]
    for c in done:
        check_finished(out, c)
    todo = [c for c in cells if not finished(out, c)]
    if clean_temporary(out):
        say("removed the unfinished cells of an interrupted run")
    write_json(
        out / "sweep.json",
        {"name": sweep.name, "source": sweep.source, "cells": [c.definition() for c in cells]},
    )
    result = SweepOutcome(total=len(cells), skipped=[c.id for c in done])
    if done:
        say(f"{len(done)} of {len(cells)} cells already finished in {out}: not recomputed")
    t0 = time.perf_counter()
    n = len(done)
    work = work_dir(out).resolve()
    outcomes = run_cells(todo, backend, workers, address, str(work), stop)
    try:
        for cell, files, error in outcomes:
            if error is not None or files is None:
                result.failed[cell.id] = error or "no result"
                say(f"[{n}/{len(cells)}] {cell.id}: FAILED: {error}")
                continue
            write_cell(out, cell.id, files)
            n += 1
            result.computed.append(cell.id)
            row = cell_row(out, cell)
            say(
                f"[{n}/{len(cells)}] {cell.id}: {row['distinct_users_mean']:.2f} users "
                f"({time.perf_counter() - t0:.1f} s)"
            )
    finally:
        close = getattr(outcomes, "close", None)
        if close is not None:
            close()  # stops the workers of an unfinished run (Ctrl-C, an error)
        clean_temporary(out)
        with contextlib.suppress(OSError):
            (out / WORK).rmdir()  # only when empty
        _finish(out, sweep, cells)
    return result
