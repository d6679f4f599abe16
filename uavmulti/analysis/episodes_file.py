"""The episodes file beside a results file (``r.episodes.jsonl``): its name, and reading it
line by line, bounded by what the results file's header allows.

- :func:`episodes_path`: the name beside a results file;
- :func:`iter_episodes` / :func:`read_episodes`: its records one at a time / as per-episode lists;
- :func:`read_streamed_episodes`: the one way to get a format-2 file's ``per_episode`` lists
  (the header checked, the file found and confined, its lines bounded and counted).
"""

from __future__ import annotations

import json
import os
from collections.abc import Collection, Iterator, Mapping
from pathlib import Path
from typing import Any

from ..io import open_regular
from .results_checks import SIZE_FIELDS, check_header, episodes_file_of, line_limit

__all__ = ["episodes_path", "iter_episodes", "read_episodes", "read_streamed_episodes"]


def episodes_path(results_path: str | os.PathLike[str]) -> Path:
    """The JSON Lines file beside a results file: ``r.json`` → ``r.episodes.jsonl``."""
    p = Path(results_path)
    stem = p.stem if p.suffix.lower() == ".json" else p.name
    return p.with_name(f"{stem}.episodes.jsonl")


def iter_episodes(
    path: str | os.PathLike[str],
    *,
    max_lines: int | None = None,
    max_line_bytes: int | None = None,
) -> Iterator[dict[str, Any]]:
    """The episode records of a JSON Lines file, one dict at a time (constant memory);
    ``ValueError`` naming the file and the line for anything but one JSON object per line,
    for a file that is not a regular file, for more than ``max_lines`` lines or a line of more
    than ``max_line_bytes`` bytes."""
    p = Path(path)
    fh = open_regular(p, "episodes file")
    with fh:
        n = 0
        while True:
            raw = fh.readline(-1 if max_line_bytes is None else max_line_bytes + 1)
            if not raw:
                return
            n += 1
            if max_line_bytes is not None and len(raw) > max_line_bytes:
                raise ValueError(
                    f"{p}: line {n}: longer than the {max_line_bytes} bytes an episode line "
                    "of this results file may take"
                )
            if max_lines is not None and n > max_lines:
                raise ValueError(f"{p}: line {n}: more lines than the {max_lines} episodes")
            try:
                rec = json.loads(raw.decode("utf-8"))
            except (ValueError, UnicodeDecodeError, RecursionError) as exc:
                what = " ".join(str(exc).split())[:200] or exc.__class__.__name__
                raise ValueError(f"{p}: line {n}: not a JSON episode record ({what})") from None
            if not isinstance(rec, dict):
                raise ValueError(f"{p}: line {n}: expected a JSON object")
            yield rec


def read_episodes(
    path: str | os.PathLike[str],
    skip: Collection[str] = ("trajectory", "altitudes"),
    keep: Collection[str] | None = None,
    **bounds: int | None,
) -> dict[str, list[Any]]:
    """A JSON Lines file as per-episode lists (the format-1 ``per_episode`` block), leaving out
    the fields in ``skip`` (by default the trajectories and altitudes, which no figure needs),
    and with ``keep`` every field not in it; ``bounds``: :func:`iter_episodes`' ``max_lines`` and
    ``max_line_bytes``. Every line must have the fields the first one has."""
    per: dict[str, list[Any]] = {}
    for i, rec in enumerate(iter_episodes(path, **bounds)):
        got = 0
        for k, v in rec.items():
            if k in skip or (keep is not None and k not in keep):
                continue
            col = per.get(k)
            if col is None:
                if i:
                    raise ValueError(f"{path}: line {i + 1}: field {k!r} missing from line 1")
                col = per[k] = []
            col.append(v)
            got += 1
        if got != len(per):
            k = next(k for k, col in per.items() if len(col) <= i)
            raise ValueError(f"{path}: line {i + 1}: missing field {k!r} (line 1 has it)")
    return per


def read_streamed_episodes(
    path: Path,
    data: Mapping[str, Any],
    skip: Collection[str] = ("trajectory", "altitudes"),
    keep: Collection[str] | None = None,
) -> dict[str, list[Any]]:
    """The ``per_episode`` lists of the format-2 results file ``path`` (its JSON ``data``): the
    header checked first, for the bounds of the lines come from it; the episodes file found
    and confined (:func:`~.results_checks.episodes_file_of`), read line by line within those
    bounds (:func:`read_episodes` with ``skip`` and ``keep``; a family's per-episode sizes are
    always kept), and holding exactly ``episodes`` lines. ``ValueError`` naming the file and
    the field otherwise."""
    check_header(data, str(path))
    lines = episodes_file_of(path, data)
    bounds = {"max_lines": data.get("episodes"), "max_line_bytes": line_limit(data)}
    if keep is not None and "family" in data:
        keep = {*keep, *SIZE_FIELDS}
    try:
        per = read_episodes(lines, skip=skip, keep=keep, **bounds)
    except FileNotFoundError:
        raise ValueError(f"{path}: episodes_file: no such file {str(lines)!r}") from None
    got = len(per.get("distinct_users", []))
    if data.get("episodes") != got:
        raise ValueError(
            f"{path}: episodes_file: {got} episode lines, the file says {data.get('episodes')!r}"
        )
    return per
