"""The sweep's folder: one folder per finished cell, each written whole or not at all.

``<out>/cells/<id>/`` appears by one rename of a complete temporary folder
(``<out>/.sweep-work/stage-<random>/``), so a folder that exists is a finished cell: a rerun
skips it (:func:`finished`), and an interrupted run leaves at most temporary folders, which the
next run removes (:func:`clean_temporary`). Temporaries live only in :data:`WORK`, beside
``cells/`` and never inside it, so no cell id can name one, and the clean-up removes only the
names this module and :func:`.cells.run_cell` give there (``stage-<hex>``,
``uavmulti-cell-*``).

:func:`lock_out` holds ``<out>/.sweep.lock`` (an exclusive ``flock``) for the length of a run,
so a second run into the same folder is refused at once; the kernel drops the lock when its
process ends, however it ends, so a killed run never blocks the next. A finished cell whose ``cell.json`` records another
definition than the sweep's (the sweep file changed under the same id) is an error, never
silently reused or overwritten.

:func:`write_cell` writes whatever files :func:`.cells.run_cell` returns: ``results.json``
and, beside it, its episodes ``results.episodes.jsonl`` (the name a format-2 ``results.json``
gives in ``episodes_file``); cells finished before the episodes were streamed have no lines
file and are read as they are.
"""

from __future__ import annotations

import contextlib
import json
import os
import re
import secrets
import shutil
from collections.abc import Iterator
from pathlib import Path

from .cells import Cell

__all__ = [
    "CELLS",
    "LOCK",
    "WORK",
    "cell_dir",
    "check_finished",
    "clean_temporary",
    "finished",
    "lock_out",
    "work_dir",
    "write_cell",
]

#: Folder of the cell folders inside ``--out``.
CELLS = "cells"
#: Folder of the temporaries inside ``--out`` (cells being written, the workers' folders).
WORK = ".sweep-work"
#: The lock file inside ``--out``.
LOCK = ".sweep.lock"
#: The names of temporaries in :data:`WORK`, the only ones :func:`clean_temporary` removes.
_TEMPORARY = re.compile(r"^(stage-[0-9a-f]{16}|uavmulti-cell-[A-Za-z0-9_]+)$")


def _work(out: Path) -> Path:
    path = out / WORK
    if path.is_symlink() or (path.exists() and not path.is_dir()):
        raise ValueError(f"{path}: expected the sweep's own folder of temporaries; remove it")
    return path


def work_dir(out: Path) -> Path:
    """The folder of the sweep's temporaries (created); a one-line ValueError when something
    else (a link, a file) has its name."""
    path = _work(out)
    path.mkdir(parents=True, exist_ok=True)
    return path


@contextlib.contextmanager
def lock_out(out: Path) -> Iterator[None]:
    """Hold the lock of the sweep folder ``out`` while the block runs; a one-line ValueError
    when another process holds it (module docstring). Where ``fcntl`` is missing (Windows)
    nothing is locked."""
    try:
        import fcntl
    except ImportError:  # pragma: no cover - not on POSIX
        yield
        return
    path = out / LOCK
    fd = os.open(path, os.O_RDWR | os.O_CREAT | getattr(os, "O_NOFOLLOW", 0), 0o644)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            holder = os.pread(fd, 32, 0).decode("ascii", "replace").strip()
            who = f" (process {holder})" if holder.isdigit() else ""
            raise ValueError(
                f"--out {out}: another sweep is running into this folder{who}; wait for it "
                "to end or use another --out"
            ) from None
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode("ascii"), 0)
        yield
    finally:
        os.close(fd)  # releases the lock


def cell_dir(out: Path, cell_id: str) -> Path:
    return out / CELLS / cell_id


def finished(out: Path, cell: Cell) -> bool:
    """Whether ``cell`` is done in ``out`` (its folder exists; see :func:`check_finished`)."""
    return cell_dir(out, cell.id).is_dir()


def check_finished(out: Path, cell: Cell) -> None:
    """A ValueError when the finished ``cell`` in ``out`` was computed with another definition."""
    path = cell_dir(out, cell.id) / "cell.json"
    try:
        stored = json.loads(path.read_text(encoding="utf-8"))["cell"]
    except (OSError, ValueError, KeyError, TypeError):
        raise ValueError(f"{path}: not a readable cell record; delete the cell folder") from None
    mine = json.loads(json.dumps(cell.definition()))
    if stored != mine:
        diff = sorted(k for k in set(stored) | set(mine) if stored.get(k) != mine.get(k))
        raise ValueError(
            f"{path.parent}: computed with other settings ({', '.join(diff)}) than this sweep; "
            "use another --out or delete that cell folder"
        )


def clean_temporary(out: Path) -> int:
    """Remove the temporaries an interrupted run left in :data:`WORK` (only the names a sweep
    gives there); how many there were. Call it holding :func:`lock_out`."""
    root = _work(out)
    if not root.is_dir():
        return 0
    n = 0
    for p in root.iterdir():
        if _TEMPORARY.match(p.name) and p.is_dir() and not p.is_symlink():
            shutil.rmtree(p, ignore_errors=True)
            n += 1
    return n


def _fsync_dir(path: Path) -> None:
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def write_cell(out: Path, cell_id: str, files: dict[str, bytes]) -> Path:
    """Write a cell's ``files`` to ``<out>/cells/<cell_id>/`` atomically; its path."""
    root = out / CELLS
    root.mkdir(parents=True, exist_ok=True)
    target = root / cell_id
    tmp = work_dir(out) / f"stage-{secrets.token_hex(8)}"
    tmp.mkdir()
    try:
        for name, data in sorted(files.items()):
            if "/" in name or name.startswith("."):
                raise ValueError(f"{cell_id}: unexpected file name {name!r}")
            with open(tmp / name, "wb") as fh:
                fh.write(data)
                fh.flush()
                os.fsync(fh.fileno())
        _fsync_dir(tmp)
        if target.exists():  # another run finished it meanwhile: keep the first
            return target
        os.rename(tmp, target)
        _fsync_dir(root)
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)
    return target
