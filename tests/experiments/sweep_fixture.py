"""Synthetic finished sweeps for the aggregate tests: cell folders written without running a cell.

:func:`fake_sweep` loads a sweep file (checked as usual) and writes every cell's folder as a
finished run would: ``results.json`` (format 1, the summary by the package's own ``summarize``),
``cell.json`` (with made-up wall times) and, for a trained policy, ``learning_curve.csv``. The
numbers are drawn from a generator seeded by the cell id around a level per policy label
(:data:`LEVELS`), so the same call writes the same bytes.
"""

from __future__ import annotations

import csv
import io
import json
import zlib
from pathlib import Path

import numpy as np

from uavmulti.analysis.results import summarize
from uavmulti.experiments.cells import Cell, cell_json, expand
from uavmulti.experiments.spec import Sweep, load_sweep
from uavmulti.experiments.store import write_cell

#: Mean distinct users of 100 per label (the rest: 50).
LEVELS = {
    "dqn-paper": 72.0,
    "dqn-default": 90.0,
    "dqn-rnn": 92.0,
    "greedy": 60.0,
    "random": 14.0,
    "oracle": 100.0,
}

PAPER = """\
name: paper
scenarios: [paper/large_var_k4, paper/small_var_k4, paper/mobile_k4]
seeds: [0, 1]
policies:
  - {policy: dqn, label: dqn-paper, train: {preset: paper}}
  - {policy: dqn, label: dqn-default, train: {preset: default}}
  - {policy: dqn, label: dqn-rnn, train: {preset: default, net: rnn}, scenarios: [paper/mobile_k4]}
  - greedy
  - random
  - oracle
evaluate: {episodes: 6, seed: 0}
"""


def sweep_file(tmp: Path, text: str = PAPER, name: str = "sweep.yaml") -> Sweep:
    p = tmp / name
    p.write_text(text, encoding="utf-8")
    return load_sweep(p)


def _users(cell: Cell, rng: np.random.Generator, n: int) -> list[int]:
    level = LEVELS.get(cell.label, 50.0) * (1 + 0.25 * (cell.n_uavs - 1))
    u = np.clip(np.rint(rng.normal(level, 6.0, size=cell.episodes)), 0, n)
    return [int(x) for x in u]


def fake_files(cell: Cell, n_users: int = 100, slots: int = 67) -> dict[str, bytes]:
    """The files of ``cell`` as a finished run writes them (module docstring)."""
    rng = np.random.default_rng(zlib.crc32(cell.id.encode()))
    users = _users(cell, rng, n_users)
    delays = [None if u == 0 else float(np.round(rng.uniform(5, 30), 3)) for u in users]
    fairness = [u / n_users for u in users]
    per = {
        "seed": [cell.eval_seed + i for i in range(cell.episodes)],
        "distinct_users": users,
        "avg_delay": delays,
        "fairness": fairness,
    }
    results = {
        "format": 1,
        "scenario": cell.scenario_name,
        "policy": cell.policy,
        "n_uavs": cell.n_uavs,
        "n_users": n_users,
        "slots": slots,
        "episodes": cell.episodes,
        "seed": cell.eval_seed,
        "per_episode": per,
        "summary": summarize(per, n_users),
    }
    files = {"results.json": json.dumps(results, indent=1).encode()}
    train = None
    if cell.train is not None:
        train = round(float(rng.uniform(200, 400)), 3)
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(("episode", "timesteps", "distinct_users", "avg_delay", "fairness", "epsilon"))
        target = LEVELS.get(cell.label, 50.0)
        for ep in range(1, 61):
            u = int(np.clip(target * min(1.0, ep / 40) + rng.normal(0, 4), 0, n_users))
            w.writerow((ep, ep * slots, u, 10.0, u / n_users, max(0.05, 1 - ep / 50)))
        files["learning_curve.csv"] = buf.getvalue().encode()
    evaluation = round(float(rng.uniform(1, 20 if cell.policy == "oracle" else 5)), 3)
    files["cell.json"] = json.dumps(cell_json(cell, train, evaluation), indent=1).encode()
    return files


def fake_sweep(sweep: Sweep, out: Path, skip: set[str] | None = None) -> list[Cell]:
    """Write every cell of ``sweep`` (but the ids in ``skip``) into ``out``; the cells."""
    cells = expand(sweep)
    for c in cells:
        if skip is None or c.id not in skip:
            write_cell(out, c.id, fake_files(c))
    return cells


#: A 1 × 1 PNG: the fixture's figures stand in for real ones (the README block only links them).
TINY_PNG = bytes.fromhex(
    "89504e470d0a1a0a0000000d49484452000000010000000108060000001f15c489"
    "0000000b49444154789c6360000200000500017a5eab3f0000000049454e44ae426082"
)
RESULTS_FIXTURE = Path(__file__).parent / "data" / "paper_results"
README_FIXTURE = Path(__file__).parent / "data" / "README_fixture.md"


def write_results_fixture(tmp: Path, results: Path = RESULTS_FIXTURE) -> None:
    """Rebuild the committed results fixture: the aggregate of :data:`PAPER`'s fake cells,
    collected as ``uavmulti sweep-readme --from`` does, figures replaced by :data:`TINY_PNG`.
    ``python tests/experiments/sweep_fixture.py`` runs it (then regenerate the fixture README's
    block with ``uavmulti sweep-readme``)."""
    from uavmulti.experiments.readme import collect
    from uavmulti.experiments.runner import aggregate_sweep

    sweep = sweep_file(tmp, PAPER)
    fake_sweep(sweep, tmp / "run")
    aggregate_sweep(sweep, tmp / "run")
    for png in collect(tmp / "run", results):
        if png.suffix == ".png":
            png.write_bytes(TINY_PNG)


if __name__ == "__main__":
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        write_results_fixture(Path(tmp))
    print(f"wrote {RESULTS_FIXTURE}")
