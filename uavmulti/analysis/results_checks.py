"""What a results file may hold and make its reader do: field types and ranges, and the
episodes file it names, confined and bounded.

A results file may come from someone else (a sweep folder sent along, a file from a paper's
repository), and reading it must cost what its contents are worth. So, before anything is
drawn or tabulated:

- the fields the readers use have their types: ``scenario`` and ``policy`` strings, ``n_uavs``,
  ``n_users``, ``slots``, ``episodes`` and ``seed`` integers, ``overrides`` and ``summary``
  objects;
- ``n_users``, ``slots`` and ``n_uavs`` are at most what a scenario can have under the memory
  budget of one episode (:mod:`uavmulti.scenario.limits`): every scenario pays at least
  150 + 16 bytes per user (the *users* part and the per-user part of the *episode record*)
  and (T + 1)·(160 + 64·K) bytes for the record of its slots, so a file claiming more was
  made by no scenario the limits admit (:func:`size_limits`);
- the per-episode values lie in their ranges: ``distinct_users`` integers from 0 to N,
  ``avg_delay`` finite numbers from 0 to T (or ``null``), ``fairness`` from 0 to 1,
  ``coverage_curve`` lists of integers from 0 to N, ``gap_ratio`` finite and non-negative;
- a format-2 file's ``episodes_file`` is a plain file name in the results file's own folder
  (no folder part, no ``..``, no absolute path; a symbolic link only to a file in that same
  folder), a regular file (not a device, a FIFO or a folder), of at most ``episodes`` lines
  of at most :func:`line_limit` bytes each (:func:`episodes_file_of`).

Every refusal is a ``ValueError`` of one line naming the file and the field.
"""

from __future__ import annotations

import math
import stat
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from ..scenario.limits import memory_budget

__all__ = [
    "check_header",
    "check_per_episode",
    "episodes_file_of",
    "line_limit",
    "size_limits",
]

# bytes every scenario needs per user, and per slot (plus per UAV and slot), in the estimate
# of uavmulti.scenario.limits ("users" 150·N, "episode record" 16·N + (T+1)·(160 + 64·K))
_BYTES_PER_USER = 150 + 16
_BYTES_PER_SLOT, _BYTES_PER_UAV_SLOT = 160, 64
# the most bytes an episode line may take per slot and UAV (a hover point, an altitude and the
# coverage curve's entry take under 40), and besides (seed, metrics, the policy's extras)
_LINE_BYTES_PER_SLOT_UAV, _LINE_BYTES = 128, 64 << 10
# float rounding of Jain's index may land a hair above 1
_FAIRNESS_SLACK = 1e-9


def size_limits() -> tuple[int, int]:
    """(most users, most (T + 1)·(160 + 64·K) bytes of slots) a scenario can have under the
    memory budget of one episode (``UAVMULTI_MEMORY_BUDGET_MB``, docs/scenarios.md)."""
    budget = memory_budget()
    return budget // _BYTES_PER_USER, budget


def _int(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _show(v: Any) -> str:
    text = repr(v)
    return text if len(text) <= 60 else text[:57] + "..."


def check_header(data: Mapping[str, Any], source: str) -> None:
    """The types and ranges of the fields of a results file other than its episodes."""

    def bad(field: str, expected: str) -> ValueError:
        return ValueError(f"{source}: {field}: expected {expected}, got {_show(data[field])}")

    for field in ("scenario", "policy"):
        if field in data and (not isinstance(data[field], str) or not data[field]):
            raise bad(field, "a name (a string)")
    for field in ("n_uavs", "episodes"):
        if field in data and (not _int(data[field]) or data[field] < 1):
            raise bad(field, "a positive integer")
    for field in ("n_users", "slots"):
        if data.get(field) is not None and (not _int(data[field]) or data[field] < 1):
            raise bad(field, "a positive integer")
    if "seed" in data and not _int(data["seed"]):
        raise bad("seed", "an integer")
    for field in ("overrides", "summary"):
        if field in data and not isinstance(data[field], Mapping):
            raise bad(field, "an object")
    max_users, slot_bytes = size_limits()
    n = data.get("n_users")
    if _int(n) and n > max_users:
        raise ValueError(
            f"{source}: n_users: {n} users, more than any scenario can have under the memory "
            f"budget of one episode ({max_users}; UAVMULTI_MEMORY_BUDGET_MB raises it)"
        )
    t, k = data.get("slots"), data.get("n_uavs")
    if _int(t) and _int(k) and (t + 1) * (_BYTES_PER_SLOT + _BYTES_PER_UAV_SLOT * k) > slot_bytes:
        raise ValueError(
            f"{source}: slots, n_uavs: {t} slots of {k} UAV(s), more than any scenario can "
            "have under the memory budget of one episode (UAVMULTI_MEMORY_BUDGET_MB raises it)"
        )
    counts = data.get("distinct_users_counts")
    if counts is not None and _int(n):
        ok = isinstance(counts, list) and len(counts) == n + 1
        ok = ok and all(_int(c) and c >= 0 for c in counts)
        if not ok or ("episodes" in data and sum(counts) != data["episodes"]):
            raise ValueError(
                f"{source}: distinct_users_counts: expected {n + 1} counts (n = 0..N) of "
                "episodes, summing to episodes"
            )


def _finite(v: Any, low: float, high: float) -> bool:
    return (
        isinstance(v, int | float)
        and not isinstance(v, bool)
        and math.isfinite(v)
        and low <= v <= high
    )


def check_per_episode(per: Mapping[str, Any], n_users: int, slots: Any, source: str) -> None:
    """The values of the per-episode lists the figures and tables read (lengths are checked
    by the caller)."""
    t_max = slots if _int(slots) else math.inf
    where = f"{source}: per_episode"
    if not all(_int(u) and 0 <= u <= n_users for u in per["distinct_users"]):
        raise ValueError(f"{where}.distinct_users: expected integers from 0 to N = {n_users}")
    if not all(d is None or _finite(d, 0.0, t_max) for d in per["avg_delay"]):
        raise ValueError(f"{where}.avg_delay: expected numbers from 0 to T = {t_max} (or null)")
    if not all(_finite(f, 0.0, 1.0 + _FAIRNESS_SLACK) for f in per["fairness"]):
        raise ValueError(f"{where}.fairness: expected numbers from 0 to 1")
    for key in ("gap_ratio", "gap_ratio_lb"):
        if key in per and not all(g is None or _finite(g, 0.0, math.inf) for g in per[key]):
            raise ValueError(f"{where}.{key}: expected numbers of at least 0 (or null)")
    curves = per.get("coverage_curve")
    if curves is not None:
        for c in curves:
            if not isinstance(c, list) or not all(_int(u) and 0 <= u <= n_users for u in c):
                raise ValueError(
                    f"{where}.coverage_curve: expected per episode a list of integers from 0 "
                    f"to N = {n_users}"
                )


def line_limit(data: Mapping[str, Any]) -> int:
    """The most bytes one episode line of ``data``'s episodes file may take."""
    t, k = data.get("slots"), data.get("n_uavs")
    t = t if _int(t) else 1
    k = k if _int(k) else 1
    return _LINE_BYTES + _LINE_BYTES_PER_SLOT_UAV * (t + 1) * (k + 1)


def episodes_file_of(results_path: Path, data: Mapping[str, Any]) -> Path:
    """The episodes file a format-2 results file names, confined to its folder (module
    docstring), with its size within ``episodes`` lines of :func:`line_limit` bytes."""
    name = data.get("episodes_file")
    where = f"{results_path}: episodes_file"
    if not isinstance(name, str) or not name:
        raise ValueError(f"{results_path}: missing field 'episodes_file'")
    if (
        name in (".", "..")
        or "/" in name
        or "\\" in name
        or "\x00" in name
        or Path(name).is_absolute()
        or Path(name).name != name
    ):
        raise ValueError(f"{where}: {_show(name)} is not a file name in the results file's folder")
    folder = results_path.parent
    lines = folder / name
    try:
        real = lines.resolve(strict=True)
    except FileNotFoundError:
        raise ValueError(f"{where}: no such file {str(lines)!r}") from None
    except (OSError, RuntimeError) as exc:  # RuntimeError: a symlink loop (Python < 3.13)
        raise ValueError(
            f"{where}: cannot resolve {str(lines)!r} ({exc.__class__.__name__})"
        ) from None
    if real.parent != folder.resolve():
        raise ValueError(f"{where}: {name!r} links outside the results file's folder")
    st = real.stat()
    if not stat.S_ISREG(st.st_mode):
        raise ValueError(f"{where}: {name!r} is not a regular file (a device, a FIFO, a folder)")
    episodes = data.get("episodes")
    if _int(episodes) and episodes >= 1:
        size = st.st_size
        most = episodes * line_limit(data)
        if size > most:
            raise ValueError(
                f"{where}: {name!r} has {size} bytes, more than {episodes} episode lines "
                f"may take ({most})"
            )
    return lines
