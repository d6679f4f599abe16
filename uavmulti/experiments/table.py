"""``table.csv``: one row per finished cell, in the sweep's cell order, written atomically.

Columns (:data:`COLUMNS`): the cell (``cell``, ``scenario``, ``n_uavs``, ``n_users``,
``policy``, ``seed``, ``episodes``, ``eval_seed``), the means and 95 % half-widths (Student t)
of the distinct users, the delay and the fairness, Pr(U = N) with its 95 % Wilson interval,
the gap ratio to the oracle where the sweep asks for it (``evaluate: {gap: true}``; empty
otherwise), and the wall times. Wall times are only in the columns ending in ``_wall_s``: drop
those and the same sweep gives the same bytes on every backend and worker count. Numbers are
written with Python's shortest round-trip form; an undefined value is an empty field. A row
needs only the ``summary`` block of ``results.json``, which both results formats carry (a
format-2 cell's per-episode records stay in its lines file, unread here).
"""

from __future__ import annotations

import csv
import io
import json
import math
from pathlib import Path
from typing import Any

from ..analysis.metrics import wilson_ci95
from ..io import atomic_write_text
from .cells import Cell
from .store import cell_dir

__all__ = ["COLUMNS", "WALL_SUFFIX", "cell_row", "read_table", "write_table"]

WALL_SUFFIX = "_wall_s"
COLUMNS = (
    "cell",
    "scenario",
    "n_uavs",
    "n_users",
    "policy",
    "seed",
    "episodes",
    "eval_seed",
    "distinct_users_mean",
    "distinct_users_ci95",
    "p_all_users",
    "p_all_users_ci95_low",
    "p_all_users_ci95_high",
    "avg_delay_mean",
    "avg_delay_ci95",
    "avg_delay_undefined",
    "fairness_mean",
    "fairness_ci95",
    "gap_ratio_mean",
    "gap_ratio_ci95",
    "train_wall_s",
    "eval_wall_s",
)


def _fmt(v: Any) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return ""
    if isinstance(v, float):
        return repr(v)
    return str(v)


def _read_json(path: Path) -> dict[str, Any]:
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ValueError(f"{path}: no such file") from None
    except json.JSONDecodeError as exc:
        raise ValueError(
            f"{path}: not a JSON results file (line {exc.lineno}: {exc.msg})"
        ) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ValueError(f"{path}: cannot read ({exc.__class__.__name__})") from None
    if not isinstance(data, dict):
        raise ValueError(f"{path}: expected a JSON object")
    return data


def cell_row(out: Path, cell: Cell) -> dict[str, Any]:
    """The table row of the finished ``cell`` in ``out`` (read from its folder); a one-line
    ValueError naming the file and the field when a file is unreadable."""
    folder = cell_dir(out, cell.id)
    res = _read_json(folder / "results.json")
    rec = _read_json(folder / "cell.json")
    try:
        return _row(cell, res, rec)
    except (KeyError, TypeError) as exc:
        field = exc.args[0] if isinstance(exc, KeyError) else "summary"
        raise ValueError(f"{folder / 'results.json'}: missing field {field!r}") from None


def _row(cell: Cell, res: dict[str, Any], rec: dict[str, Any]) -> dict[str, Any]:
    s = res["summary"]
    # a family's cell: its largest N (each episode has its own; Pr(U = N) counts each against it)
    family = res.get("family")
    n_users = family["n_users"]["max"] if family else res["n_users"]
    episodes = res["episodes"]
    lo, hi = wilson_ci95(round(s["p_all_users"] * episodes), episodes)  # from the summary alone
    return {
        "cell": cell.id,
        "scenario": cell.scenario_name,
        "n_uavs": cell.n_uavs if family else res["n_uavs"],
        "n_users": n_users,
        "policy": cell.label,
        "seed": cell.seed,
        "episodes": res["episodes"],
        "eval_seed": cell.eval_seed,
        "distinct_users_mean": s["distinct_users_mean"],
        "distinct_users_ci95": s["distinct_users_ci95"],
        "p_all_users": s["p_all_users"],
        "p_all_users_ci95_low": lo,
        "p_all_users_ci95_high": hi,
        "avg_delay_mean": s["avg_delay_mean"],
        "avg_delay_ci95": s["avg_delay_ci95"],
        "avg_delay_undefined": s["avg_delay_undefined"],
        "fairness_mean": s["fairness_mean"],
        "fairness_ci95": s["fairness_ci95"],
        "gap_ratio_mean": s.get("gap_ratio_mean"),
        "gap_ratio_ci95": s.get("gap_ratio_ci95"),
        "train_wall_s": rec.get("train_wall_s"),
        "eval_wall_s": rec.get("eval_wall_s"),
    }


def write_table(path: Path, rows: list[dict[str, Any]]) -> None:
    """Write ``rows`` (:func:`cell_row`) as CSV to ``path`` atomically."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(COLUMNS)
    for r in rows:
        w.writerow([_fmt(r.get(c)) for c in COLUMNS])
    atomic_write_text(path, buf.getvalue())


def read_table(path: Path, drop_wall: bool = False) -> list[dict[str, str]]:
    """The rows of a ``table.csv`` as strings (``drop_wall``: without the ``*_wall_s`` columns)."""
    with open(path, encoding="utf-8", newline="") as fh:
        rows = list(csv.DictReader(fh))
    if drop_wall:
        rows = [{k: v for k, v in r.items() if not k.endswith(WALL_SUFFIX)} for r in rows]
    return rows
