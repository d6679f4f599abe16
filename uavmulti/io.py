"""Atomic writes: a temporary file in the same folder, fsync, then ``os.replace``.

An interrupted run never leaves a half-written results file, model, checkpoint or figure:
readers see either the old file or the new one. The temporary file is created with mode 0666,
which the kernel masks by the process umask, so the result has the usual mode of a new file;
the umask is never changed (changing it is process-wide and races with other threads).

Figures: :func:`new_figure` is the one way the package makes a matplotlib figure (a
:class:`matplotlib.figure.Figure` on the Agg canvas: no pyplot, no backend switch, no global
state), and :func:`save_figure` the one way it saves one (atomically, reproducible PNG bytes).
matplotlib is imported only when a figure is made.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import re
import secrets
import stat
from collections.abc import Iterator
from pathlib import Path
from typing import Any, BinaryIO

__all__ = [
    "atomic_path",
    "atomic_write_bytes",
    "remove_stale_temporaries",
    "atomic_write_text",
    "write_json",
    "read_json",
    "open_regular",
    "to_jsonable",
    "new_figure",
    "save_figure",
]

_TMP_FLAGS = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_BINARY", 0)

try:  # POSIX: a temporary's writer holds a lock on it, which the kernel drops when it dies
    import fcntl
except ImportError:  # pragma: no cover - Windows, where an open file cannot be removed anyway
    fcntl = None  # type: ignore[assignment]


def _create_temp(target: Path, suffix: str) -> Path:
    """Create a new empty file beside ``target`` with mode 0666 & ~umask; return its path."""
    for _ in range(100):
        tmp = target.parent / f".{target.name}.{secrets.token_hex(4)}.tmp{suffix}"
        try:
            fd = os.open(tmp, _TMP_FLAGS, 0o666)  # the kernel applies the umask
        except FileExistsError:
            continue
        os.close(fd)
        return tmp
    raise FileExistsError(f"{target}: cannot create a temporary file beside it")


@contextlib.contextmanager
def atomic_path(
    path: str | os.PathLike[str], suffix: str = "", lock: bool = False
) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; on success it is renamed onto ``path``.

    For writers that take a file name (``model.save(tmp)``, ``fig.savefig(tmp)``). ``suffix``
    keeps an extension that the writer insists on (``.zip``, ``.png``). ``lock``: hold a lock
    on the temporary while it is written, so that :func:`remove_stale_temporaries` of a later
    run leaves it alone while this one lives (POSIX; the kernel drops it when the process dies).
    """
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp_path = _create_temp(target, suffix)
    held = None
    try:
        if lock and fcntl is not None:
            held = open(tmp_path, "rb")  # noqa: SIM115 - closed below
            with contextlib.suppress(OSError):  # best effort (some network file systems)
                fcntl.flock(held.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        yield tmp_path
        with open(tmp_path, "rb") as fh:
            os.fsync(fh.fileno())
        os.replace(tmp_path, target)
    finally:
        with contextlib.suppress(FileNotFoundError):
            tmp_path.unlink()
        if held is not None:
            held.close()


def remove_stale_temporaries(path: str | os.PathLike[str], suffix: str = "") -> list[Path]:
    """Remove what killed writers of ``path`` left beside it: the files named like
    :func:`atomic_path`'s temporaries of that very target (``.<name>.<8 hex>.tmp<suffix>``),
    regular files only, and only those no living writer holds (those of ``lock=True`` writers
    that still run are kept; without POSIX locks a file still open cannot be removed and is
    kept too). Returns the files removed."""
    target = Path(path)
    pattern = re.compile(rf"\.{re.escape(target.name)}\.[0-9a-f]{{8}}\.tmp{re.escape(suffix)}")
    removed = []
    try:
        names = os.listdir(target.parent)
    except OSError:
        return removed
    for name in names:
        if not pattern.fullmatch(name):
            continue
        tmp = target.parent / name
        with contextlib.suppress(OSError):
            flags = os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_NONBLOCK", 0)
            fd = os.open(tmp, flags)
            try:
                if not os.path.isfile(tmp) or os.path.islink(tmp):
                    continue
                if fcntl is not None:
                    fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)  # held: BlockingIOError
                tmp.unlink()
                removed.append(tmp)
            finally:
                os.close(fd)
    return removed


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes) -> None:
    """Write ``data`` to ``path`` atomically."""
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)


def atomic_write_text(path: str | os.PathLike[str], text: str) -> None:
    """Write ``text`` as UTF-8 to ``path`` atomically."""
    atomic_write_bytes(path, text.encode("utf-8"))


def to_jsonable(obj: Any) -> Any:
    """numpy scalars/arrays -> Python; NaN/inf -> None (JSON has no NaN)."""
    import numpy as np

    if isinstance(obj, dict):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return to_jsonable(obj.tolist())
    if isinstance(obj, np.generic):
        return to_jsonable(obj.item())
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def write_json(path: str | os.PathLike[str], data: Any) -> None:
    """Write JSON atomically, keys in insertion order, NaN as null; same data -> same bytes."""
    atomic_write_text(path, json.dumps(to_jsonable(data), indent=1, allow_nan=False) + "\n")


def read_json(path: str | os.PathLike[str]) -> Any:
    """Read a JSON file."""
    with open(path, encoding="utf-8") as fh:
        return json.load(fh)


def open_regular(
    path: str | os.PathLike[str], what: str = "file", follow_symlinks: bool = True
) -> BinaryIO:
    """``path`` opened for reading (binary) if it is a regular file; a device (``/dev/zero``),
    a FIFO or a folder is a one-line ``ValueError`` naming it and ``what`` it should be,
    found without blocking on it (it is opened non-blocking, then checked). With
    ``follow_symlinks=False`` a symbolic link is refused too. ``FileNotFoundError`` when
    there is no such file."""
    p = Path(path)
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_BINARY", 0)
    if not follow_symlinks:
        if p.is_symlink():
            raise ValueError(f"{p}: a symbolic link (refused: the {what} must be a plain file)")
        flags |= getattr(os, "O_NOFOLLOW", 0)
    try:
        fd = os.open(p, flags)
    except FileNotFoundError:
        raise FileNotFoundError(f"{p}: no such {what}") from None
    except OSError as exc:
        raise ValueError(f"{p}: cannot read the {what} ({exc.__class__.__name__})") from None
    try:
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            raise ValueError(f"{p}: not a regular file (the {what} must be one)")
        if hasattr(os, "set_blocking"):
            os.set_blocking(fd, True)
        return os.fdopen(fd, "rb")
    except BaseException:
        os.close(fd)
        raise


def new_figure(
    width: float = 6.4, height: float = 4.4, dpi: float = 100, layout: str | None = None
) -> Any:
    """A :class:`matplotlib.figure.Figure` of ``width`` × ``height`` inches on the Agg canvas.

    No pyplot and no backend switch: the caller's matplotlib state is left alone, and the figure
    is freed like any object (nothing to close). ``layout`` is matplotlib's (``"constrained"``).
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height), dpi=dpi, layout=layout)
    FigureCanvasAgg(fig)
    return fig


def save_figure(fig: Any, path: str | os.PathLike[str], dpi: float | str = "figure") -> Path:
    """Save ``fig`` atomically to ``path``; returns ``path``.

    The format follows the extension where matplotlib knows it (``.pdf``, ``.svg``, ...), else
    PNG. A PNG carries no software version, so the same figure gives the same bytes on any
    matplotlib version. The figure is cleared afterwards (its memory freed). An interrupted
    save removes its temporary; one that a killed writer of the same file left (an empty
    ``.<name>.<8 hex>.tmp.png``) is removed first (:func:`remove_stale_temporaries`: the
    temporary of a save still running elsewhere is kept).
    """
    target = Path(path)
    fmt = target.suffix[1:].lower()
    if fmt not in fig.canvas.get_supported_filetypes():
        fmt = "png"
    metadata = {"Software": None} if fmt == "png" else None
    remove_stale_temporaries(target, suffix=f".{fmt}")  # what a killed writer of it left
    with atomic_path(target, suffix=f".{fmt}", lock=True) as tmp:
        fig.savefig(tmp, format=fmt, dpi=dpi, metadata=metadata)
    fig.clf()
    return target
