"""Where cells run: ``local`` (a process pool on this machine) or ``ray`` (Ray core tasks).

Both take a list of cells and yield ``(cell, files, error)`` as cells finish, in whatever
order they finish: ``files`` the cell's files as bytes (:func:`.cells.run_cell`), or ``error``
a one-line message when the cell failed. A :class:`StopRequest` (set by the driver's signal
handler) is polled while they wait: the run then ends with :class:`KeyboardInterrupt` at a
point where no lock is held. The driver writes the files, so workers need no
shared disk. A cell's result does not depend on the backend or the number of workers: each
cell seeds everything it uses and runs torch on one thread.

- ``local``: :class:`concurrent.futures.ProcessPoolExecutor` with the ``spawn`` start method
  (no state inherited from the driver); each worker runs in its own session, so a Ctrl-C at
  the terminal reaches only the driver, which then stops the workers (the cells in flight are
  lost, the finished ones kept). A worker dies with its driver however the driver ends
  (SIGKILL, the OOM killer): on Linux the kernel sends it SIGKILL when the driver dies
  (``prctl(PR_SET_PDEATHSIG)``), and everywhere a watchdog thread ends it within a second
  of its parent process changing.
- ``ray``: one task per cell (``num_cpus=1``; ``num_gpus=1`` too for a cell whose DQN asks
  for ``cuda``, or ``auto`` on a cluster with GPUs), gathered with ``ray.wait``; ``address`` joins
  an existing cluster (``auto``: the one this machine belongs to), otherwise a local instance
  with ``workers`` CPUs is started and shut down afterwards. On a cluster every node needs
  the package (and any scenario file given by path) at the same place. Ray is an optional
  extra (``pip install "uavmulti[ray]"``). A task works in the driver's ``workdir`` (inside
  ``--out``), created on its node where that node does not share the driver's disk.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import importlib.util
import multiprocessing
import os
import signal
import socket
import sys
import threading
import time
from collections.abc import Iterator
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from typing import Any

from .cells import Cell, run_cell, wants_gpu

__all__ = ["BACKENDS", "RAY_MISSING", "StopRequest", "check_backend", "run_cells", "stop_pool"]

BACKENDS = ("local", "ray")
#: The error of ``--backend ray`` without Ray.
RAY_MISSING = '--backend ray needs Ray: pip install "uavmulti[ray]"'
#: Linux's ``prctl`` option that asks for a signal when the parent dies.
_PR_SET_PDEATHSIG = 1
#: How often (seconds) a waiting driver looks at its :class:`StopRequest`.
_POLL_S = 0.2

Outcome = tuple[Cell, dict[str, bytes] | None, str | None]


class StopRequest:
    """A stop asked for by a signal (Ctrl-C, SIGTERM), acted on at the next safe point.

    A signal handler that raises :class:`KeyboardInterrupt` can land anywhere, among other
    places inside :func:`concurrent.futures.wait` while it takes the futures' locks one by
    one; a lock left held then blocks the pool's manager thread for good, and the interpreter
    hangs at exit joining that thread. So the handler only calls :meth:`request`, and the
    loops that wait for cells call :meth:`check`, which raises there."""

    def __init__(self) -> None:
        self.signum: int | None = None

    @property
    def requested(self) -> bool:
        return self.signum is not None

    def request(self, signum: int) -> None:
        self.signum = signum

    def check(self) -> None:
        """Raise :class:`KeyboardInterrupt` if a stop was requested."""
        if self.signum is not None:
            raise KeyboardInterrupt


def _die_with_parent(parent: int) -> None:
    """End this process when the process ``parent`` ends: the kernel's parent-death signal on
    Linux, and a watchdog thread polling :func:`os.getppid` everywhere (it also covers a
    parent that died before the signal was asked for)."""
    if sys.platform.startswith("linux"):
        try:
            libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
            libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
        except (OSError, AttributeError):
            pass
    if os.getppid() != parent:
        os._exit(1)

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(0.5)
        os._exit(1)

    threading.Thread(target=watch, name="uavmulti-parent-watchdog", daemon=True).start()


def _init_worker(parent: int) -> None:
    """A local worker: dies with the driver ``parent``, its own session (no terminal Ctrl-C),
    one thread for BLAS and torch."""
    _die_with_parent(parent)
    try:
        os.setsid()
    except OSError:
        pass
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    for var in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
        os.environ[var] = "1"


def _message(exc: BaseException) -> str:
    return " ".join((str(exc) or exc.__class__.__name__).split())


def _local(
    cells: list[Cell], workers: int, workdir: str | None, stop: StopRequest
) -> Iterator[Outcome]:
    ctx = multiprocessing.get_context("spawn")
    pool = ProcessPoolExecutor(
        max_workers=workers, mp_context=ctx, initializer=_init_worker, initargs=(os.getpid(),)
    )
    clean = False
    try:
        pending: dict[Future[dict[str, bytes]], Cell] = {
            pool.submit(run_cell, c, workdir): c for c in cells
        }
        while pending:
            stop.check()
            done, _ = wait(pending, timeout=_POLL_S, return_when=FIRST_COMPLETED)
            for fut in sorted(done, key=lambda f: cells.index(pending[f])):
                cell = pending.pop(fut)
                try:
                    yield cell, fut.result(), None
                except Exception as exc:  # a failed cell: report it, keep the others going
                    yield cell, None, f"{exc.__class__.__name__}: {_message(exc)}"
        clean = True
    finally:
        if clean:
            pool.shutdown(wait=True)
        else:  # Ctrl-C or an error in the driver: stop the workers now
            stop_pool(pool)


def stop_pool(pool: ProcessPoolExecutor) -> None:
    """Stop ``pool`` now: cancel what has not started, terminate the workers, and let the
    pool's manager thread end (the interpreter's exit waits for it).

    A worker terminated while it sends a cell's result leaves half a message in the result
    pipe; the manager thread then waits in ``recv`` for the rest, and it never comes while the
    pipe has a writer, which the driver itself holds (CPython 3.11's ``ProcessPoolExecutor``):
    the driver would hang at exit. Closing the driver's writer once the workers are gone lets
    ``recv`` see the end of the pipe; the manager treats the pool as broken and ends."""
    procs = list((getattr(pool, "_processes", None) or {}).values())
    results = getattr(pool, "_result_queue", None)  # shutdown() forgets it: take it first
    pool.shutdown(wait=False, cancel_futures=True)
    for p in procs:
        if p.is_alive():
            p.terminate()
    for p in procs:
        p.join(timeout=10)
    writer = getattr(results, "_writer", None)
    if writer is not None and not any(p.is_alive() for p in procs):
        writer.close()


def _ray_cell(cell: Cell, workdir: str | None) -> dict[str, bytes]:
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    if workdir is not None:
        os.makedirs(workdir, exist_ok=True)  # a node without the driver's disk
    return run_cell(cell, workdir)


def _import_ray() -> Any:
    """The ``ray`` module; a one-line ValueError naming the extra when it is not installed."""
    try:
        import ray
    except ImportError:
        raise ValueError(RAY_MISSING) from None
    return ray


def _ray(
    cells: list[Cell], workers: int, address: str | None, workdir: str | None, stop: StopRequest
) -> Iterator[Outcome]:
    ray = _import_ray()
    started = not ray.is_initialized()
    if started:
        kwargs: dict[str, Any] = {"include_dashboard": False, "log_to_driver": False}
        if address:
            ray.init(address=address, **kwargs)
        else:
            ray.init(address="local", num_cpus=workers, **kwargs)  # never a running cluster
    try:
        task = ray.remote(num_cpus=1, max_retries=1)(_ray_cell)
        gpus = ray.cluster_resources().get("GPU", 0) > 0
        on_gpu = task.options(num_gpus=1)
        pending = {}
        for c in cells:  # a GPU only for a cell that will use one
            wants = wants_gpu(c)
            use = wants == "cuda" or (wants == "auto" and gpus)
            pending[(on_gpu if use else task).remote(c, workdir)] = c
        try:
            while pending:
                stop.check()
                done, _ = ray.wait(list(pending), num_returns=1, timeout=_POLL_S)
                for ref in done:
                    cell = pending.pop(ref)
                    try:
                        yield cell, ray.get(ref), None
                    except Exception as exc:
                        cause = getattr(exc, "cause", None) or exc
                        yield cell, None, f"{cause.__class__.__name__}: {_message(cause)}"
        finally:
            for ref in pending:
                ray.cancel(ref, force=True)
    finally:
        if started:
            ray.shutdown()


def run_cells(
    cells: list[Cell],
    backend: str = "local",
    workers: int = 1,
    address: str | None = None,
    workdir: str | None = None,
    stop: StopRequest | None = None,
) -> Iterator[Outcome]:
    """Run ``cells`` on ``backend`` with ``workers`` processes/CPUs; yield as they finish.
    Workers work in ``workdir`` (a stopped worker's leftovers stay there for the driver to
    remove; None: the system's temporary folder). ``stop``: polled while waiting
    (:class:`StopRequest`; None: only a KeyboardInterrupt stops the run)."""
    check_backend(backend, workers, address)
    if not cells:
        return iter(())
    stop = stop if stop is not None else StopRequest()
    if backend == "ray":
        return _ray(cells, workers, address, workdir, stop)
    return _local(cells, workers, workdir, stop)


def check_backend(backend: str, workers: int, address: str | None) -> None:
    """A one-line ValueError for an unknown backend, a bad worker count or a misplaced address."""
    if backend not in BACKENDS:
        raise ValueError(f"--backend: unknown backend {backend!r} (known: {', '.join(BACKENDS)})")
    if workers < 1:
        raise ValueError(f"--workers: expected a positive number, got {workers}")
    if address and backend != "ray":
        raise ValueError("--address is for --backend ray")
    if backend == "ray" and importlib.util.find_spec("ray") is None:
        raise ValueError(RAY_MISSING)
    if address and address != "auto":
        _probe(address)


def _probe(address: str, timeout: float = 5.0) -> None:
    """A one-line ValueError unless something listens at ``address`` (``[ray://]host:port``);
    Ray itself would retry for minutes."""
    hostport = address.split("://", 1)[-1]
    host, sep, port = hostport.rpartition(":")
    if not sep or not host or not port.isdigit():
        raise ValueError(f"--address {address}: expected auto or HOST:PORT")
    try:
        socket.create_connection((host, int(port)), timeout=timeout).close()
    except OSError as exc:
        raise ValueError(
            f"--address {address}: no Ray cluster answers there ({exc.strerror or exc})"
        ) from None
