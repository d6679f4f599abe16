"""The sweep's folder: one folder per finished cell, each written whole or not at all.

``<out>/cells/<id>/`` appears by one rename of a complete temporary folder
(``<out>/cells/.tmp-<id>-<random>/``), so a folder that exists is a finished cell: a rerun
skips it (:func:`finished`), and an interrupted run leaves at most temporary folders, which the
next run removes (:func:`clean_temporary`). A finished cell whose ``cell.json`` records another
definition than the sweep's (the sweep file changed under the same id) is an error, never
silently reused or overwritten.

:func:`write_cell` writes whatever files :func:`.cells.run_cell` returns: ``results.json``
and, beside it, its episodes ``results.episodes.jsonl`` (the name a format-2 ``results.json``
gives in ``episodes_file``); cells finished before the episodes were streamed have no lines
file and are read as they are.
"""

from __future__ import annotations

import json
import os
import secrets
import shutil
from pathlib import Path

from .cells import Cell

__all__ = ["CELLS", "cell_dir", "check_finished", "clean_temporary", "finished", "write_cell"]

#: Folder of the cell folders inside ``--out``.
CELLS = "cells"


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
    """Remove the temporary folders an interrupted run left; how many there were."""
    root = out / CELLS
    if not root.is_dir():
        return 0
    n = 0
    for p in root.glob(".tmp-*"):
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
    tmp = root / f".tmp-{cell_id}-{secrets.token_hex(4)}"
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
