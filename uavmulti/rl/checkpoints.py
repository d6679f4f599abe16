"""Checkpoints of a training run, and resuming from them exactly.

A run folder's ``checkpoints/`` holds one checkpoint: the model (``model_<tag>.zip``: weights,
optimizer state, SB3's counters and schedules), the replay buffer (``replay_<tag>.pkl``), the
best probe's weights (``best_<tag>.pth``), the learning curve so far (``curve_<tag>.csv``) and
``state.json``, written last and atomically, which names them with their sizes and SHA-256
digests and holds the rest: episodes and transitions done, probes, the callback's next probe and
checkpoint, the configuration, and every random generator the run draws from (Python's,
numpy's global one, torch's, the action space's, how each env copy's last reset started and
the actions it took since).
Older checkpoint files are removed once ``state.json`` names the new ones.

Checkpoints are taken at clean points only (see :mod:`uavmulti.rl.callbacks`), so a run killed at
any moment and resumed from its last checkpoint (on the same machine and library build) gives
the same model, bit for bit, as a run that was never stopped.

**Resume folders are trusted input.** The replay buffer is a pickle and the checkpointed model
is read with SB3's own loader, which unpickles parts of the zip: loading a checkpoint can run
code from it. Resume only folders that you (or someone you trust) wrote. ``state.json``'s digests
catch truncated, swapped or mixed-up files (:func:`load_checkpoint` refuses a folder whose files
do not match it, in one line); they are no defence against someone who can write the folder.
"""

from __future__ import annotations

import base64
import contextlib
import hashlib
import math
import random
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np
import torch

from ..io import atomic_path, read_json, to_jsonable, write_json
from .artifacts import save_model
from .callbacks import read_curve, write_curve
from .config import TrainConfig
from .vec_env import replay_resets, reset_records

__all__ = [
    "CHECKPOINT_FORMAT",
    "STATE_NAME",
    "RESUMABLE_CHANGES",
    "capture_rng",
    "restore_rng",
    "global_rng_state",
    "set_global_rng_state",
    "save_checkpoint",
    "load_checkpoint",
    "check_resume_config",
]

#: Layout version of ``state.json``.
CHECKPOINT_FORMAT = 2
#: The file that names a complete checkpoint.
STATE_NAME = "state.json"
#: Fields of :class:`TrainConfig` a resumed run may change (they do not touch training).
RESUMABLE_CHANGES = frozenset(
    {
        "progress",
        "resume",
        "out",
        "runs_dir",
        "tensorboard",
        "threads",
        "eval_episodes",
        "eval_seed",
        "baselines",
        "device",
    }
)


# ---------------------------------------------------------------------------- random generators
def global_rng_state() -> dict[str, Any]:
    """Python's, numpy's global and torch's generator states (JSON-able)."""
    name, keys, pos, has_gauss, gauss = np.random.get_state()  # noqa: NPY002 - SB3 draws from it
    version, internal, gauss_next = random.getstate()
    return {
        "python": [version, list(internal), gauss_next],
        "numpy": [name, keys.tolist(), int(pos), int(has_gauss), float(gauss)],
        "torch": base64.b64encode(torch.get_rng_state().numpy().tobytes()).decode("ascii"),
    }


def set_global_rng_state(state: dict[str, Any]) -> None:
    """Restore what :func:`global_rng_state` returned."""
    version, internal, gauss_next = state["python"]
    random.setstate((version, tuple(internal), gauss_next))
    name, keys, pos, has_gauss, gauss = state["numpy"]
    np.random.set_state((name, np.array(keys, dtype=np.uint32), pos, has_gauss, gauss))  # noqa: NPY002
    raw = bytearray(base64.b64decode(state["torch"]))
    torch.set_rng_state(torch.frombuffer(raw, dtype=torch.uint8).clone())


def capture_rng(model: Any) -> dict[str, Any]:
    """Every generator a training run draws from, at a clean point (JSON-able)."""
    return {
        **global_rng_state(),
        "action_space": model.action_space.np_random.bit_generator.state,
        "env_copies": reset_records(model.get_env()),
    }


def restore_rng(model: Any, state: dict[str, Any]) -> None:
    """Restore :func:`capture_rng`'s state into a loaded model and its vector env; the copies'
    next reset (the one SB3 makes when learning starts) redraws the checkpoint's episodes."""
    set_global_rng_state(state)
    model.action_space.np_random.bit_generator.state = state["action_space"]
    replay_resets(model.get_env(), state["env_copies"])


# ---------------------------------------------------------------------------- files
def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _entry(path: Path) -> dict[str, Any]:
    return {"name": path.name, "size": path.stat().st_size, "sha256": _sha256(path)}


def save_checkpoint(cfg: TrainConfig, run: Path, model: Any, meta: dict[str, Any], cb: Any) -> Path:
    """Write a checkpoint of ``model`` and the callback ``cb`` into ``run/checkpoints``; return
    the model file. Call it at a clean point only (see the module docstring)."""
    ck = run / "checkpoints"
    ck.mkdir(parents=True, exist_ok=True)
    tag = f"{len(cb.curve):06d}_{model.num_timesteps:09d}"
    paths: dict[str, Path] = {"model": ck / f"model_{tag}.zip"}
    save_model(model, paths["model"], {**meta, "checkpoint": True})
    if cfg.save_replay_buffer and model.replay_buffer is not None:
        paths["replay_buffer"] = ck / f"replay_{tag}.pkl"
        with atomic_path(paths["replay_buffer"], suffix=".pkl") as tmp:
            model.save_replay_buffer(tmp)
    if cb.best_state is not None:
        paths["best"] = ck / f"best_{tag}.pth"
        with atomic_path(paths["best"], suffix=".pth") as tmp:
            torch.save(cb.best_state, tmp)
    paths["curve"] = ck / f"curve_{tag}.csv"
    write_curve(paths["curve"], cb.curve)
    write_curve(run / "learning_curve.csv", cb.curve)
    write_json(
        ck / STATE_NAME,
        {
            "format": CHECKPOINT_FORMAT,
            "episodes_done": len(cb.curve),
            "num_timesteps": int(model.num_timesteps),
            "files": {role: _entry(p) for role, p in paths.items()},
            "best": cb.best if cb.best_state is not None else None,
            "probes": cb.probes,
            "next_probe": cb.next_probe,
            "next_ckpt": cb.next_ckpt,
            "rng": capture_rng(model),
            "config": asdict(cfg),
        },
    )
    keep = {p.name for p in paths.values()} | {STATE_NAME}
    for p in ck.iterdir():
        if p.is_file() and p.name not in keep and not p.name.startswith("."):
            with contextlib.suppress(OSError):
                p.unlink()
    return paths["model"]


def _refuse(where: Path, why: str) -> ValueError:
    return ValueError(f"resume: {where}: {why}; not resuming (resume folders are trusted input)")


def _verified(ck: Path, files: Any) -> dict[str, Path]:
    """The checkpoint's files, each checked against ``state.json``'s size and digest."""
    where = ck / STATE_NAME
    if not isinstance(files, dict) or "model" not in files or "curve" not in files:
        raise _refuse(where, "'files' does not name a model and a learning curve")
    out: dict[str, Path] = {}
    for role, entry in files.items():
        if not isinstance(entry, dict) or not {"name", "size", "sha256"} <= set(entry):
            raise _refuse(where, f"files.{role} lacks its name, size or sha256")
        name = entry["name"]
        if not isinstance(name, str) or Path(name).name != name or name in ("", ".", ".."):
            raise _refuse(where, f"files.{role}: {name!r} is not a file name in the folder")
        path = ck / name
        if not path.is_file():
            raise _refuse(where, f"files.{role}: {name} is missing")
        if path.stat().st_size != entry["size"]:
            raise _refuse(
                where,
                f"files.{role}: {name} has {path.stat().st_size} bytes, "
                f"state.json says {entry['size']}",
            )
        if _sha256(path) != entry["sha256"]:
            raise _refuse(where, f"files.{role}: {name} does not match its sha256")
        out[role] = path
    return out


def _is_int(v: Any, low: int = 0) -> bool:
    return isinstance(v, int) and not isinstance(v, bool) and v >= low


def _is_number(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)


def _is_probe(row: Any) -> bool:
    """A probe's record: numbers (``null`` for an undefined delay), ``distinct_users`` among them."""
    return (
        isinstance(row, dict)
        and _is_number(row.get("distinct_users"))
        and all(isinstance(k, str) and (v is None or _is_number(v)) for k, v in row.items())
    )


# what a library raises on a generator state of the wrong shape (tried on a fresh generator)
_STATE_ERRORS = (TypeError, ValueError, OverflowError, IndexError, KeyError, RuntimeError)


def _bit_generator_ok(state: Any) -> bool:
    """Whether ``state`` is a state numpy accepts for the bit generator it names (tried on a
    fresh generator of that kind: nothing of the process changes)."""
    name = state.get("bit_generator") if isinstance(state, dict) else None
    cls = getattr(np.random, name, None) if isinstance(name, str) else None
    if not (isinstance(cls, type) and issubclass(cls, np.random.BitGenerator)):
        return False
    try:
        cls().state = state
    except _STATE_ERRORS:
        return False
    return True


def _check_rng(rng: Any) -> str | None:
    """What is wrong with a checkpoint's ``rng`` (:func:`capture_rng`'s layout), or None; each
    generator's state is tried on a fresh generator of its kind."""
    if not isinstance(rng, dict) or not {"python", "numpy", "torch"} <= set(rng):
        return "expected an object with python, numpy, torch, action_space and env_copies"
    try:
        version, internal, gauss_next = rng["python"]
        random.Random().setstate((version, tuple(internal), gauss_next))
    except _STATE_ERRORS:
        return "python: not a state of Python's generator"
    try:
        name, keys, pos, has_gauss, gauss = rng["numpy"]
        keys = np.array(keys, dtype=np.uint32) if isinstance(keys, list) else None
        np.random.RandomState().set_state((name, keys, pos, has_gauss, gauss))
    except _STATE_ERRORS:
        return "numpy: not a state of numpy's global generator"
    try:
        raw = bytearray(base64.b64decode(rng["torch"], validate=True))
        torch.Generator().set_state(torch.frombuffer(raw, dtype=torch.uint8).clone())
    except _STATE_ERRORS:
        return "torch: not a state of torch's generator (base64)"
    if "action_space" in rng and not _bit_generator_ok(rng["action_space"]):
        return "action_space: not a numpy bit generator's state"
    copies = rng.get("env_copies", [])
    if not isinstance(copies, list):
        return "env_copies: expected a list, one record per env copy"
    for i, rec in enumerate(copies):
        if not isinstance(rec, dict):
            return f"env_copies[{i}]: expected an object"
        if "seed" in rec:
            ok = _is_int(rec["seed"])
        else:
            gens = rec.get("rng")
            gens = {"_rng": gens} if isinstance(gens, dict) and "bit_generator" in gens else gens
            ok = isinstance(gens, dict) and all(
                isinstance(k, str) and k.startswith("_") and _bit_generator_ok(v)
                for k, v in gens.items()
            )
        acts = rec.get("actions", [])
        ok = ok and isinstance(acts, list)
        ok = ok and all(isinstance(a, list) and all(_is_int(x) for x in a) for a in acts)
        if not ok:
            return f"env_copies[{i}]: expected a seed or generator states, and lists of actions"
    return None


def _check_state(st: dict[str, Any], where: Path) -> None:
    """The types of every field of ``state.json`` that resuming uses (one-line refusals)."""
    for key in ("episodes_done", "num_timesteps"):
        if not _is_int(st[key]):
            raise _refuse(where, f"{key}: expected a non-negative integer, got {st[key]!r:.60}")
    for key in ("next_probe", "next_ckpt"):
        v = st.get(key)
        if v is not None and not (_is_number(v) and v >= 0):
            raise _refuse(where, f"{key}: expected a number of steps or episodes, got {v!r:.60}")
    probes = st.get("probes")
    if probes is not None and not (isinstance(probes, list) and all(map(_is_probe, probes))):
        raise _refuse(where, "probes: expected a list of probe records (objects of numbers)")
    best = st.get("best")
    if best is not None and not _is_probe(best):
        raise _refuse(where, "best: expected a probe record (an object of numbers) or null")
    if not isinstance(st["config"], dict):
        raise _refuse(where, "config: expected an object (the run's settings)")
    why = _check_rng(st["rng"])
    if why is not None:
        raise _refuse(where, f"rng: {why}")


def _nan_delays(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """JSON keeps no NaN: probes that covered nobody read back with ``avg_delay`` NaN again."""
    return [
        {**r, "avg_delay": math.nan if r.get("avg_delay") is None else r["avg_delay"]} for r in rows
    ]


def load_checkpoint(run: Path) -> dict[str, Any] | None:
    """The checkpoint of ``run`` (None when there is none), its files verified against
    ``state.json``; a one-line ValueError when they disagree or the layout is unknown."""
    ck = Path(run) / "checkpoints"
    where = ck / STATE_NAME
    if not where.is_file():
        return None
    try:
        st = read_json(where)
    except (OSError, ValueError) as exc:
        raise _refuse(where, f"unreadable ({' '.join(str(exc).split())})") from None
    if not isinstance(st, dict):
        raise _refuse(where, "not a JSON object")
    if st.get("format") != CHECKPOINT_FORMAT:
        raise _refuse(
            where,
            f"checkpoint format {st.get('format')!r}, this version resumes format "
            f"{CHECKPOINT_FORMAT} only (start the run afresh)",
        )
    for key in ("episodes_done", "num_timesteps", "rng", "config"):
        if key not in st:
            raise _refuse(where, f"no {key!r}")
    _check_state(st, where)
    files = _verified(ck, st.get("files"))
    state: dict[str, Any] = {
        "model": files["model"],
        "replay_buffer": files.get("replay_buffer"),
        "curve": read_curve(files["curve"]),
        "probes": _nan_delays(st.get("probes") or []),
        "episodes_done": int(st["episodes_done"]),
        "num_timesteps": int(st["num_timesteps"]),
        "next_probe": st.get("next_probe"),
        "next_ckpt": st.get("next_ckpt"),
        "rng": st["rng"],
        "config": st["config"],
    }
    if st.get("best") and "best" in files:
        state["best"] = _nan_delays([st["best"]])[0]
        # onto the CPU: a run checkpointed on a GPU resumes on any device
        state["best_state"] = torch.load(files["best"], map_location="cpu", weights_only=True)
    return state


def check_resume_config(saved: dict[str, Any], cfg: TrainConfig, run: Path) -> None:
    """Refuse, in one line, a resume whose settings differ from the checkpoint's (other than
    :data:`RESUMABLE_CHANGES`): the continued run would not be the run that was started.

    A setting the checkpoint does not record (one added to :class:`TrainConfig` after it was
    written) must have its default value: the behaviour of the version that wrote it."""
    now = to_jsonable(asdict(cfg))
    defaults = to_jsonable(asdict(TrainConfig()))
    for key, value in now.items():
        if key in RESUMABLE_CHANGES:
            continue
        if key not in saved:
            if value == defaults.get(key):
                continue
            raise ValueError(
                f"resume: {run}: the checkpoint does not record {key!r} (written before it "
                f"existed), so {key} must keep its default {defaults.get(key)!r}"
            )
        if to_jsonable(saved[key]) != value:
            raise ValueError(
                f"resume: {key} is {value!r} here but {saved[key]!r} in the checkpoint of {run}; "
                "resume with the run's settings"
            )
