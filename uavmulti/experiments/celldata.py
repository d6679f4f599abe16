"""What the figures and the reproduction read from a finished cell, in compact form.

:func:`load_cell_data` reads a cell folder's ``results.json`` and, for a trained policy, its
``learning_curve.csv``, and keeps only the per-episode distinct users and average delays and the
distinct users per training episode: a few kilobytes per cell, whatever the trajectories weigh.
Both results formats are read: format 1 (the per-episode lists inside the JSON: every cell up to
1,000 episodes, and every cell written before the episodes were streamed, which has no lines
file) and format 2 (longer cells: the episodes only in ``results.episodes.jsonl``, read line by
line with :func:`uavmulti.analysis.results.iter_episodes`, keeping only the fields above, so a
cell of many episodes never holds its curves or trajectories). Either way the file passes
:func:`uavmulti.analysis.results.check_results`. A file that cannot be read gives a one-line
ValueError naming the file and the field.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..analysis.results import load_results
from .cells import Cell
from .store import cell_dir

__all__ = ["CURVE_FILE", "CellData", "load_cell_data", "read_cell_results", "read_learning_curve"]

#: The learning curve a trained cell carries (one row per training episode).
CURVE_FILE = "learning_curve.csv"


@dataclass(frozen=True)
class CellData:
    """One finished cell: its definition and the numbers the aggregate step needs."""

    cell: Cell
    n_users: int
    """The scenario's users N; for a cell of a scenario family, the most users of its episodes
    (the extent of a users axis): each episode's own N is in :attr:`episode_n_users`."""
    slots: int | None
    distinct_users: np.ndarray
    """Distinct users covered per evaluation episode (int64)."""
    avg_delay: np.ndarray
    """Average first-coverage delay per evaluation episode (float64; NaN: undefined)."""
    curve: np.ndarray | None
    """Distinct users per training episode, in episode order (None: not trained)."""
    episode_n_users: np.ndarray | None = None
    """A family cell's users N per episode (each episode draws its own scenario); None for a
    scenario, whose every episode has :attr:`n_users`."""

    @property
    def covered_all(self) -> np.ndarray:
        """Per episode: whether it covered every one of its own users."""
        n = self.n_users if self.episode_n_users is None else self.episode_n_users
        return self.distinct_users == n

    @property
    def users_mean(self) -> float:
        return float(self.distinct_users.mean())

    @property
    def p_all(self) -> float:
        """Pr(U = N) over the cell's episodes (each against its own N)."""
        return float(self.covered_all.mean())

    @property
    def delay_mean(self) -> float:
        """Mean delay over the episodes where it is defined (NaN when none is)."""
        d = self.avg_delay[~np.isnan(self.avg_delay)]
        return float(d.mean()) if d.size else math.nan

    @property
    def max_users(self) -> float:
        """The most users any evaluation episode covered (covered with non-zero probability)."""
        return float(self.distinct_users.max())


def read_learning_curve(path: Path) -> np.ndarray:
    """Distinct users per training episode of a ``learning_curve.csv``, ordered by episode."""
    try:
        with open(path, encoding="utf-8", newline="") as fh:
            rows = list(csv.DictReader(fh))
    except OSError as exc:
        raise ValueError(f"{path}: cannot read ({exc.strerror or exc})") from None
    episodes, users = [], []
    for i, row in enumerate(rows, start=2):
        try:
            episodes.append(int(row["episode"]))
            users.append(float(row["distinct_users"]))
        except KeyError as exc:
            raise ValueError(f"{path}: missing column {exc.args[0]!r}") from None
        except (TypeError, ValueError):
            raise ValueError(
                f"{path}: line {i}: episode and distinct_users must be numbers"
            ) from None
    order = np.argsort(np.asarray(episodes, dtype=np.int64), kind="stable")
    return np.asarray(users, dtype=np.float64)[order]


#: The per-episode fields kept from a format-2 cell's lines (what the checks need; a family's
#: sizes per episode are kept too).
_KEEP = ("distinct_users", "avg_delay", "fairness")


def read_cell_results(path: Path) -> dict[str, Any]:
    """A cell's results file, checked, with ``per_episode`` (module docstring): format 1 as it
    is, format 2 with only distinct users, delays and fairness read from its lines."""
    return load_results(path, keep=_KEEP)


def load_cell_data(out: Path, cell: Cell) -> CellData:
    """The :class:`CellData` of the finished ``cell`` in the sweep folder ``out``."""
    folder = cell_dir(out, cell.id)
    res = read_cell_results(folder / "results.json")
    per = res["per_episode"]
    delays = [math.nan if d is None else float(d) for d in per["avg_delay"]]
    curve_path = folder / CURVE_FILE
    curve = read_learning_curve(curve_path) if curve_path.is_file() else None
    family = "family" in res
    slots = None if family else res.get("slots")
    episode_n = np.asarray(per["n_users"], dtype=np.int64) if family else None
    return CellData(
        cell=cell,
        n_users=int(episode_n.max()) if episode_n is not None else int(res["n_users"]),
        episode_n_users=episode_n,
        slots=int(slots) if isinstance(slots, int) else None,
        distinct_users=np.asarray(per["distinct_users"], dtype=np.int64),
        avg_delay=np.asarray(delays, dtype=np.float64),
        curve=curve,
    )
