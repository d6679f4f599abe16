"""The demonstrations of a run, kept in its folder: ``<run>/demonstrations.npz``.

A run that learns from a planner (:mod:`uavmulti.rl.pretraining`) writes the demonstrations it
ended its pre-training and DAgger rounds with, once, before its own training starts; a resumed
run reads them back instead of collecting them again (minutes of planning, and with DAgger a
replay of the pre-training on a scratch model).

The file is a numpy ``.npz`` archive (``np.savez_compressed``: lossless, the demand
observations' many zeros compress well) of the six arrays of
:class:`~uavmulti.rl.demonstrations.Demonstrations` and ``header``, a JSON text as bytes: the
format, the run's settings (:class:`~uavmulti.rl.config.TrainConfig` but for the fields a resume
may change), ``episodes``, ``users``, what the collection did (for ``train_info.json``) and every
array's dtype, shape and sha256. It is read with ``allow_pickle=False`` (nothing is unpickled)
and used only when all of that matches: the arrays equal, bit for bit, the ones written. A file
that does not (damaged, of another run or of other settings) is refused in one line
(:class:`DemonstrationFileError`), and the caller collects the demonstrations again.
"""

from __future__ import annotations

import hashlib
import json
import zipfile
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np

from ..io import atomic_path, to_jsonable
from .checkpoints import RESUMABLE_CHANGES
from .config import TrainConfig
from .demonstrations import Demonstrations

__all__ = [
    "DEMOS_NAME",
    "DemonstrationFileError",
    "demo_settings",
    "load_demonstrations",
    "save_demonstrations",
]

#: The file's name in the run folder.
DEMOS_NAME = "demonstrations.npz"
#: The format tag; a new one whenever what collection makes (or the file) changes.
FORMAT = "uavmulti-demonstrations/1"
#: The arrays and their dtypes.
_ARRAYS = {
    "obs": np.dtype(np.float32),
    "actions": np.dtype(np.int64),
    "expert": np.dtype(np.int64),
    "returns": np.dtype(np.float32),
    "next_index": np.dtype(np.int64),
    "discounts": np.dtype(np.float32),
}


class DemonstrationFileError(ValueError):
    """A demonstrations file that cannot be used (one line, naming the file)."""


def demo_settings(cfg: TrainConfig) -> dict[str, Any]:
    """The settings a demonstrations file belongs to: ``cfg`` as JSON but for
    :data:`~uavmulti.rl.checkpoints.RESUMABLE_CHANGES`."""
    return {k: v for k, v in to_jsonable(asdict(cfg)).items() if k not in RESUMABLE_CHANGES}


def _sha(a: np.ndarray) -> str:
    return hashlib.sha256(np.ascontiguousarray(a).data).hexdigest()


def save_demonstrations(
    folder: Path, demos: Demonstrations, info: dict[str, Any] | None, cfg: TrainConfig
) -> Path:
    """Write ``demos`` (and ``info``, what collecting them did) to ``folder/demonstrations.npz``
    atomically; the path."""
    arrays = {name: np.asarray(getattr(demos, name)) for name in _ARRAYS}
    header = {
        "format": FORMAT,
        "settings": demo_settings(cfg),
        "episodes": demos.episodes,
        "users": None if np.isnan(demos.users) else demos.users,
        "info": info,
        "arrays": {
            name: {"dtype": a.dtype.str, "shape": list(a.shape), "sha256": _sha(a)}
            for name, a in arrays.items()
        },
    }
    raw = np.frombuffer(json.dumps(to_jsonable(header)).encode(), dtype=np.uint8)
    path = Path(folder) / DEMOS_NAME
    with atomic_path(path, suffix=".npz") as tmp, open(tmp, "wb") as fh:
        np.savez_compressed(fh, header=raw, **arrays)
    return path


def _header(data: Any, path: Path) -> dict[str, Any]:
    if "header" not in data.files:
        raise DemonstrationFileError(f"{path}: not a demonstrations file (no header)")
    raw = data["header"]
    if raw.dtype != np.uint8 or raw.ndim != 1:
        raise DemonstrationFileError(f"{path}: header: expected bytes")
    try:
        header = json.loads(raw.tobytes().decode())
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise DemonstrationFileError(f"{path}: header: not JSON ({exc})") from None
    if not isinstance(header, dict) or header.get("format") != FORMAT:
        raise DemonstrationFileError(f"{path}: not a demonstrations file of format {FORMAT}")
    return header


def _array(data: Any, name: str, want: Any, path: Path) -> np.ndarray:
    if name not in data.files or not isinstance(want, dict):
        raise DemonstrationFileError(f"{path}: {name}: missing")
    a = data[name]
    dtype = _ARRAYS[name]
    if a.dtype != dtype or a.dtype.str != want.get("dtype"):
        raise DemonstrationFileError(f"{path}: {name}: expected dtype {dtype}, got {a.dtype}")
    if list(a.shape) != want.get("shape") or a.ndim != (2 if name == "obs" else 1):
        raise DemonstrationFileError(f"{path}: {name}: shape {list(a.shape)} is not the header's")
    if _sha(a) != want.get("sha256"):
        raise DemonstrationFileError(f"{path}: {name}: its sha256 is not the header's (damaged)")
    return a


def load_demonstrations(
    folder: Path, cfg: TrainConfig
) -> tuple[Demonstrations, dict[str, Any] | None] | None:
    """The demonstrations of ``folder/demonstrations.npz`` and what collecting them did, when
    the file was written by a run of ``cfg``'s settings; None when there is no file; a one-line
    :class:`DemonstrationFileError` for a file that cannot be used (module docstring)."""
    path = Path(folder) / DEMOS_NAME
    if not path.is_file():
        return None
    try:
        with np.load(path, allow_pickle=False) as data:
            header = _header(data, path)
            if header.get("settings") != demo_settings(cfg):
                raise DemonstrationFileError(f"{path}: written by a run of other settings")
            want = header.get("arrays")
            if not isinstance(want, dict):
                raise DemonstrationFileError(f"{path}: header: no arrays")
            arrays = {name: _array(data, name, want.get(name), path) for name in _ARRAYS}
    except (OSError, zipfile.BadZipFile, EOFError) as exc:
        raise DemonstrationFileError(f"{path}: unreadable ({exc})") from None
    except ValueError as exc:
        if isinstance(exc, DemonstrationFileError):
            raise
        raise DemonstrationFileError(f"{path}: unreadable ({exc})") from None
    m = arrays["actions"].shape[0]
    nxt = arrays["next_index"]
    same_rows = all(a.shape[0] == m for a in arrays.values())
    if not same_rows or (m and (nxt.min() < 0 or nxt.max() >= m)):
        raise DemonstrationFileError(f"{path}: the arrays do not hold the same rows")
    episodes, users = header.get("episodes"), header.get("users")
    if type(episodes) is not int or not (users is None or isinstance(users, (int, float))):
        raise DemonstrationFileError(f"{path}: header: episodes or users of the wrong type")
    demos = Demonstrations(
        **arrays, episodes=episodes, users=float("nan") if users is None else float(users)
    )
    info = header.get("info")
    return demos, info if isinstance(info, dict) else None
