"""Sweep speed: a 16-cell sweep on 1 and 2 local workers and on local Ray, and how a sweep scales.

The sweep: ``paper/large_var_k4`` and ``paper/mobile_k4`` × greedy, random, the look-ahead planner
(h = 1) and a tiny DQN (``--dqn-episodes`` training episodes) × seeds 0 and 1, ``--episodes``
evaluation episodes per cell: 16 cheap cells. Each backend (``--backends``: ``w1``, ``w2``: the
local process pool with 1 / 2 workers; ``ray``: a local Ray instance with 2 CPUs) runs it
``--repeats`` times into a fresh folder, in turn, so that the ratios come from the same run;
the table gives medians. *cells* is the time until the last cell is written (the pool's or
Ray's start included), *aggregate* the rest (table, summary, figures); *work* is the sum of the
cells' own wall times (``cell.json``). Ray's overhead per cell is (Ray − local, both on 2 CPUs) /
16. The tables of every run must be equal (wall times aside): the script says so.

``--from DIR`` analyses a finished (or partly finished) sweep instead of, or besides, running one:
its cells' wall times (``DIR/cells/*/cell.json``, else the columns of ``DIR/table.csv``) give the
total work W and the longest cell L; for P = 1..64 CPUs the sweep takes at least max(W / P, L),
the local pool's first-in-first-out order gives the "in order" time, longest-first the "LPT"
time, and the speed-up stops once P passes W / L (the longest cell is the critical path);
``--serial-s S`` adds the driver's serial time (the aggregate) to every row, Amdahl's serial part.
The speed-up column is (W + S) / the longest-first time.

    python benchmarks/sweep_speed.py                           # 3 repeats, every backend
    python benchmarks/sweep_speed.py --from sweeps/paper_run   # the scaling analysis alone: --repeats 0
    python benchmarks/sweep_speed.py --repeats 1 --episodes 1 --dqn-episodes 1 --backends w1,w2

No asserts: it measures. ``--out`` also writes the figures as JSON (atomic write).
"""

from __future__ import annotations

import argparse
import csv
import heapq
import json
import statistics
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from uavmulti.experiments.runner import run_sweep
from uavmulti.experiments.spec import parse_sweep
from uavmulti.experiments.table import read_table
from uavmulti.io import write_json

BACKENDS = {"w1": ("local", 1), "w2": ("local", 2), "ray": ("ray", 2)}
CPUS = (1, 2, 4, 8, 16, 32, 64)


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--repeats", type=int, default=3, help="runs per backend (0: none)")
    p.add_argument("--episodes", type=int, default=10, help="evaluation episodes per cell")
    p.add_argument("--dqn-episodes", type=int, default=3, help="training episodes of the DQN")
    p.add_argument("--backends", default="w1,w2,ray", help="comma-separated: w1, w2, ray")
    p.add_argument("--from", dest="source", default=None, metavar="DIR", help="a sweep to analyse")
    p.add_argument(
        "--serial-s",
        type=float,
        default=0.0,
        help="with --from: the driver's serial time S (the aggregate) added to every P",
    )
    p.add_argument("--out", default=None, help="also write the figures to this JSON file")
    args = p.parse_args(argv)
    if not args.serial_s >= 0:
        p.error(f"--serial-s: expected a number >= 0, got {args.serial_s}")
    for name in ("repeats", "episodes", "dqn_episodes"):
        low = 0 if name == "repeats" else 1
        if getattr(args, name) < low:
            p.error(f"--{name.replace('_', '-')}: expected at least {low}")
    args.backends = [b.strip() for b in args.backends.split(",") if b.strip()]
    bad = [b for b in args.backends if b not in BACKENDS]
    if bad or not args.backends:
        p.error(f"--backends: expected some of {', '.join(BACKENDS)}, got {bad or 'none'}")
    if args.source is not None and not Path(args.source).is_dir():
        p.error(f"--from {args.source}: no such folder")
    if args.repeats == 0 and args.source is None:
        p.error("--repeats 0 needs --from DIR (nothing to measure otherwise)")
    return args


def the_sweep(episodes: int, dqn_episodes: int, where: Path):
    data = {
        "name": "speed",
        "scenarios": ["paper/large_var_k4", "paper/mobile_k4"],
        "seeds": [0, 1],
        "policies": [
            "greedy",
            "random",
            {"policy": "lookahead", "options": {"horizon": 1}},
            {"policy": "dqn", "train": {"episodes": dqn_episodes, "eval_every": 0}},
        ],
        "evaluate": {"episodes": episodes, "seed": 0},
    }
    return parse_sweep(data, "sweep_speed", where)


def cell_walls(out: Path) -> dict[str, float]:
    """Cell id -> its own wall time (training + evaluation), from cell.json or table.csv."""
    walls: dict[str, float] = {}
    cells = out / "cells"
    if cells.is_dir():
        for rec in sorted(cells.glob("*/cell.json")):
            data = json.loads(rec.read_text(encoding="utf-8"))
            walls[rec.parent.name] = (data.get("train_wall_s") or 0.0) + data["eval_wall_s"]
        return walls
    with open(out / "table.csv", encoding="utf-8", newline="") as fh:
        for row in csv.DictReader(fh):
            walls[row["cell"]] = float(row["train_wall_s"] or 0) + float(row["eval_wall_s"])
    return walls


def run_once(sweep: Any, name: str, out: Path) -> dict[str, float]:
    backend, workers = BACKENDS[name]
    stamps: list[float] = []
    t0 = time.perf_counter()
    outcome = run_sweep(
        sweep, out, backend, workers, log=lambda _m: stamps.append(time.perf_counter())
    )
    end = time.perf_counter()
    if not outcome.complete:
        raise SystemExit(f"{name}: cells failed: {outcome.failed}")
    cells = (stamps[-1] if stamps else end) - t0
    return {
        "wall": end - t0,
        "cells": cells,
        "aggregate": end - t0 - cells,
        "work": sum(cell_walls(out).values()),
    }


def measure(args: argparse.Namespace) -> dict[str, dict[str, float]]:
    runs: dict[str, list[dict[str, float]]] = {b: [] for b in args.backends}
    tables: list[list[dict[str, str]]] = []
    with tempfile.TemporaryDirectory(prefix="sweep-speed-") as tmp:
        sweep = the_sweep(args.episodes, args.dqn_episodes, Path(tmp))
        for r in range(args.repeats):
            for b in args.backends:
                out = Path(tmp) / f"{b}-{r}"
                runs[b].append(run_once(sweep, b, out))
                tables.append(read_table(out / "table.csv", drop_wall=True))
                print(f"  repeat {r + 1}, {b}: {runs[b][-1]['wall']:.1f} s", file=sys.stderr)
    same = all(t == tables[0] for t in tables)
    print(
        f"tables of all {len(tables)} runs identical (wall times aside): {'yes' if same else 'NO'}"
    )
    return {b: {k: statistics.median(x[k] for x in rs) for k in rs[0]} for b, rs in runs.items()}


def speed_table(med: dict[str, dict[str, float]], n_cells: int, repeats: int) -> str:
    lines = [
        f"{n_cells} cells, medians over {repeats} repeat(s)",
        "",
        "| backend | CPUs | wall s | cells s | aggregate s | work s | cells: × 1 worker |",
        "|---|---:|---:|---:|---:|---:|---:|",
    ]
    base = med.get("w1", {}).get("cells")
    for b, m in med.items():
        ratio = f"{base / m['cells']:.2f}" if base else "n/a"
        lines.append(
            f"| {b} | {BACKENDS[b][1]} | {m['wall']:.2f} | {m['cells']:.2f} | "
            f"{m['aggregate']:.2f} | {m['work']:.2f} | {ratio} |"
        )
    if "ray" in med and "w2" in med:
        per = (med["ray"]["cells"] - med["w2"]["cells"]) / n_cells
        lines += ["", f"Ray overhead per cell (Ray − 2 local workers, cells phase): {per:+.3f} s"]
    if "ray" in med and "w1" in med:
        per = (med["ray"]["cells"] - med["w1"]["cells"]) / n_cells
        lines.append(f"Ray − 1 local worker, per cell: {per:+.3f} s")
    return "\n".join(lines)


def schedule(walls: list[float], cpus: int) -> float:
    """Makespan of list scheduling: each task, in the given order, on the CPU free first."""
    free = [0.0] * min(cpus, max(1, len(walls)))
    for w in walls:
        heapq.heapreplace(free, free[0] + w)
    return max(free)


def scaling(
    walls: dict[str, float], total: int | None, serial: float = 0.0
) -> tuple[str, list[dict[str, float]]]:
    order = list(walls.values())
    work, longest = sum(order), max(order)
    top = sorted(walls.items(), key=lambda kv: -kv[1])[:5]
    by_label: dict[str, float] = {}
    for cid, w in walls.items():
        parts = cid.split("__")
        label = parts[2] if len(parts) == 4 else cid
        by_label[label] = by_label.get(label, 0.0) + w
    knee = work / longest
    lines = [
        f"{len(walls)} cells"
        + (f" of {total}" if total and total != len(walls) else "")
        + f": total work W = {work:.1f} s ({work / 3600:.2f} CPU-hours), longest cell "
        f"L = {longest:.1f} s ({top[0][0]})",
        "work by policy: "
        + ", ".join(
            f"{k} {v / work:.0%}" for k, v in sorted(by_label.items(), key=lambda kv: -kv[1])
        ),
        "longest cells: " + ", ".join(f"{cid} {w:.0f} s" for cid, w in top),
        "",
        f"S = {serial:.1f} s of serial driver time is added to every row (Amdahl's serial part).",
        "",
        "| CPUs | bound S + max(W/P, L) s | in order s | longest first s | speed-up |",
        "|---:|---:|---:|---:|---:|",
    ]
    rows = []
    lpt = sorted(order, reverse=True)
    for p in CPUS:
        bound = serial + max(work / p, longest)
        fifo, best = serial + schedule(order, p), serial + schedule(lpt, p)
        rows.append({"cpus": p, "bound": bound, "in_order": fifo, "lpt": best})
        speedup = (work + serial) / best
        lines.append(f"| {p} | {bound:.0f} | {fifo:.0f} | {best:.0f} | {speedup:.2f} |")
    lines += [
        "",
        f"The speed-up stops near P = W / L = {knee:.1f} CPUs: beyond it the longest cell "
        f"({longest:.0f} s) is the whole wall time, whatever the CPUs; below it the sweep takes "
        "about W / P. In order: the sweep file's order, which the local pool and Ray keep; "
        "longest first: what a scheduler that knew the wall times would do.",
    ]
    return "\n".join(lines), rows


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    result: dict[str, Any] = {}
    if args.repeats:
        med = measure(args)
        print(speed_table(med, 16, args.repeats))
        result["speed"] = med
    if args.source:
        src = Path(args.source)
        walls = cell_walls(src)
        if not walls:
            raise SystemExit(f"--from {src}: no finished cell")
        total = None
        if (src / "sweep.json").is_file():
            total = len(json.loads((src / "sweep.json").read_text(encoding="utf-8"))["cells"])
        text, rows = scaling(walls, total, args.serial_s)
        print(f"\n## Scaling of {src} with the number of CPUs\n")
        print(text)
        result["scaling"] = {"cells": len(walls), "rows": rows}
    if args.out:
        write_json(args.out, result)
        print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
