"""Golden results: results files of the command line on every bundled scenario, to compare two trees.

Run from the repository root::

    .venv/bin/python benchmarks/golden.py --out /tmp/golden-before            # this tree
    .venv/bin/python benchmarks/golden.py --out /tmp/golden-after --like /tmp/golden-before
    .venv/bin/python benchmarks/golden.py --compare /tmp/golden-before /tmp/golden-after

``--out DIR`` runs ``uavmulti evaluate`` (a fresh ``python -m uavmulti`` process per case, with
``--tree``'s package first on the path, by default the tree this script is in) on every scenario
``uavmulti validate --list`` names and on the bundled families: ``greedy``, ``greedy-seq`` and
``random`` with ``--episodes`` episodes, ``lookahead`` with ``--lookahead-episodes``, the
``oracle`` with ``--oracle-episodes`` (a case that runs longer than ``--oracle-limit`` seconds is
left out and listed as skipped), and a few runs with options: ``--gap``, ``--set`` scenario and
policy overrides, ``--n-uavs``, a capacity added to altitude levels. Each case writes
``DIR/<case>.json`` (and its streamed episodes, ``DIR/<case>.episodes.jsonl``); ``DIR/manifest.json`` lists every case with its command line and whether it
was written or skipped. ``--like OLD`` runs exactly the cases ``OLD/manifest.json`` wrote (no
time limit), so that two runs hold the same files; ``--only TEXT`` keeps the cases whose name
contains TEXT. ``--compare A B`` compares the two folders
file by file, byte for byte, prints every difference (a missing file, the first differing JSON
path) and exits 1 when there is any, 0 when there is none.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parents[1]
POLICIES_FULL = ("greedy", "greedy-seq", "random")
FAMILIES = ("families/mixed", "families/paper_like", "families/teams", "families/wide")
#: Bundled scenarios the oracle refuses (no-fly zones, SINR coverage): no oracle case.
NO_ORACLE = ("city/no_fly_5km_k8", "radio/sinr_k4_urban")
#: Runs with options: (case name, scenario, arguments after the scenario).
EXTRA: tuple[tuple[str, str, tuple[str, ...]], ...] = (
    ("gap_greedy_paper_large_var_k4", "paper/large_var_k4", ("--policy", "greedy", "--gap")),
    (
        "set_scenario_greedy-seq_mobile_k4",
        "paper/mobile_k4",
        ("--policy", "greedy-seq", "--set", "slots=30", "--set", "users__count=60"),
    ),
    (
        "set_policy_lookahead_k4_two_uavs",
        "multi/k4_two_uavs",
        ("--policy", "lookahead", "--set", "lookahead.horizon=3"),
    ),
    (
        "n_uavs_greedy-seq_paper_mobile_k8",
        "paper/mobile_k8",
        ("--policy", "greedy-seq", "--n-uavs", "3"),
    ),
    (
        "levels_capacity_greedy-seq_urban_levels",
        "radio/urban_levels",
        ("--policy", "greedy-seq", "--n-uavs", "3", "--set", "uavs__capacity=6"),
    ),
    (
        "levels_capacity_lookahead_urban_levels",
        "radio/urban_levels",
        ("--policy", "lookahead", "--n-uavs", "2", "--set", "uavs__capacity=6"),
    ),
    (
        "capacity_random_urban_capacity_k3",
        "radio/urban_capacity",
        ("--policy", "random", "--n-uavs", "3"),
    ),
)


def _env(tree: Path) -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(tree) + os.pathsep + env.get("PYTHONPATH", "")
    return env


def bundled(tree: Path) -> list[str]:
    """The bundled scenario names of ``uavmulti validate --list`` in ``tree``."""
    out = subprocess.run(
        [sys.executable, "-m", "uavmulti", "validate", "--list"],
        env=_env(tree),
        capture_output=True,
        text=True,
        check=True,
    )
    return [line.strip() for line in out.stdout.splitlines() if line.strip()]


def cases(tree: Path, args: argparse.Namespace) -> list[tuple[str, str, list[str], bool]]:
    """(case name, scenario, arguments, time-limited) for every case of a fresh run."""
    out: list[tuple[str, str, list[str], bool]] = []
    for scn in bundled(tree) + list(FAMILIES):
        stem = scn.replace("/", "_")
        for pol in POLICIES_FULL:
            out.append(
                (f"{pol}_{stem}", scn, ["--policy", pol, "--episodes", str(args.episodes)], False)
            )
        out.append(
            (
                f"lookahead_{stem}",
                scn,
                ["--policy", "lookahead", "--episodes", str(args.lookahead_episodes)],
                False,
            )
        )
        if not scn.startswith("families/") and scn not in NO_ORACLE:
            out.append(
                (
                    f"oracle_{stem}",
                    scn,
                    ["--policy", "oracle", "--episodes", str(args.oracle_episodes)],
                    True,
                )
            )
    for name, scn, extra in EXTRA:
        out.append((name, scn, [*extra, "--episodes", "2" if "--gap" in extra else "5"], False))
    return out


def run_case(
    tree: Path, out_dir: Path, name: str, scn: str, argv: list[str], limit: float | None
) -> dict[str, Any]:
    target = out_dir / f"{name}.json"
    cmd = [
        sys.executable,
        "-m",
        "uavmulti",
        "evaluate",
        scn,
        *argv,
        "--seed",
        "0",
        "--no-progress",
        "--out",
        str(target),
    ]
    t0 = time.perf_counter()
    try:
        proc = subprocess.run(cmd, env=_env(tree), capture_output=True, text=True, timeout=limit)
    except subprocess.TimeoutExpired:  # what the stopped case had written goes too
        for left in [target, out_dir / f"{name}.episodes.jsonl", *out_dir.glob(f".{name}.*")]:
            left.unlink(missing_ok=True)
        return {"scenario": scn, "args": argv, "status": f"skipped (over {limit:g} s)"}
    secs = time.perf_counter() - t0
    if proc.returncode != 0:
        return {
            "scenario": scn,
            "args": argv,
            "status": f"failed (exit {proc.returncode})",
            "stderr": proc.stderr[-2000:],
        }
    return {"scenario": scn, "args": argv, "status": "written", "seconds": round(secs, 1)}


def generate(args: argparse.Namespace) -> int:
    tree = Path(args.tree).resolve()
    out_dir = Path(args.out)
    out_dir.mkdir(parents=True, exist_ok=True)
    if args.like:
        old = json.loads((Path(args.like) / "manifest.json").read_text(encoding="utf-8"))
        todo = [
            (n, c["scenario"], list(c["args"]), None)
            for n, c in old.items()
            if c["status"] == "written"
        ]
    else:
        todo = [(n, s, a, args.oracle_limit if lim else None) for n, s, a, lim in cases(tree, args)]
    todo = [case for case in todo if args.only in case[0]]
    manifest: dict[str, Any] = {}
    failed = 0
    for i, (name, scn, argv, limit) in enumerate(todo, 1):
        rec = run_case(tree, out_dir, name, scn, argv, limit)
        manifest[name] = rec
        failed += rec["status"].startswith("failed")
        print(f"[{i}/{len(todo)}] {name}: {rec['status']} {rec.get('seconds', '')}", flush=True)
    (out_dir / "manifest.json").write_text(json.dumps(manifest, indent=1) + "\n", encoding="utf-8")
    print(f"{sum(r['status'] == 'written' for r in manifest.values())} written, {failed} failed")
    return 1 if failed else 0


def _first_difference(a: Any, b: Any, path: str = "") -> str:
    if type(a) is not type(b):
        return f"{path or '/'}: {type(a).__name__} vs {type(b).__name__}"
    if isinstance(a, dict):
        for k in sorted(set(a) | set(b)):
            if k not in a or k not in b:
                return f"{path}/{k}: only in {'B' if k not in a else 'A'}"
            if a[k] != b[k]:
                return _first_difference(a[k], b[k], f"{path}/{k}")
    if isinstance(a, list):
        if len(a) != len(b):
            return f"{path}: {len(a)} vs {len(b)} entries"
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            if x != y:
                return _first_difference(x, y, f"{path}/{i}")
    return f"{path or '/'}: {a!r} vs {b!r}"


def compare(a_dir: Path, b_dir: Path) -> int:
    names = sorted(
        ({p.name for p in a_dir.iterdir()} | {p.name for p in b_dir.iterdir()}) - {"manifest.json"}
    )
    diffs = 0
    for name in names:
        a, b = a_dir / name, b_dir / name
        if not a.exists() or not b.exists():
            print(f"DIFF {name}: only in {'B' if not a.exists() else 'A'}")
            diffs += 1
            continue
        ab, bb = a.read_bytes(), b.read_bytes()
        if ab != bb:
            diffs += 1
            try:
                where = _first_difference(json.loads(ab), json.loads(bb))
            except ValueError:  # the streamed episodes: one JSON document per line
                lines = zip(ab.splitlines(), bb.splitlines(), strict=False)
                where = next((f"line {i}" for i, (x, y) in enumerate(lines, 1) if x != y), "end")
            print(f"DIFF {name}: {where}")
    print(f"{len(names)} files compared, {diffs} differ")
    return 1 if diffs else 0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", help="folder to write the results files and manifest.json to")
    ap.add_argument(
        "--tree", default=str(HERE), help="repository whose package runs (default: this one)"
    )
    ap.add_argument("--like", help="run exactly the cases this earlier folder's manifest wrote")
    ap.add_argument(
        "--compare", nargs=2, metavar=("A", "B"), help="compare two folders byte for byte"
    )
    ap.add_argument(
        "--episodes", type=int, default=20, help="episodes of greedy, greedy-seq, random"
    )
    ap.add_argument("--lookahead-episodes", type=int, default=5)
    ap.add_argument("--oracle-episodes", type=int, default=2)
    ap.add_argument("--only", default="", help="run the cases whose name contains this text")
    ap.add_argument(
        "--oracle-limit", type=float, default=20.0, help="seconds before an oracle case is skipped"
    )
    args = ap.parse_args(argv)
    if args.compare:
        return compare(Path(args.compare[0]), Path(args.compare[1]))
    if not args.out:
        ap.error("--out DIR or --compare A B is required")
    if (
        min(args.episodes, args.lookahead_episodes, args.oracle_episodes) < 1
        or args.oracle_limit <= 0
    ):
        ap.error(
            "--episodes, --lookahead-episodes, --oracle-episodes and --oracle-limit must be positive"
        )
    return generate(args)


if __name__ == "__main__":
    raise SystemExit(main())
