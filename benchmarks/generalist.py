"""Generalist benchmark: one model against greedy, greedy-seq, lookahead and the oracle, on every
bundled scenario and on scenarios held out from training, with the targets as PASS/MISS lines.

Two tables by :func:`uavmulti.analysis.across.evaluate_across` (E episodes per policy and
scenario, seeds ``--seed`` .. ``--seed + E − 1``, the same for every policy; the oracle on the
first ``--oracle-episodes`` of them): (1) every bundled scenario (``paper/``, ``paper_wide/``,
``multi/``), (2) the held-out scenarios of ``benchmarks/unseen/`` (the paper's 1 km area and
10 × 10 lattice, inside the ranges of ``families/mixed``, unlike any bundled scenario). Each
table is written into ``--out``/bundled and ``--out``/unseen (``across.md``, ``.csv``,
``.json``, figures), printed, and checked against the targets:

- every ``paper/`` scenario: ≥ 97 users on average, Pr(U = N) ≥ 0.8, mean delay ≤ 1.3 × the
  oracle's (on the oracle's episodes);
- every ``paper_wide/`` scenario: ≥ 1.15 × greedy's users;
- ``multi/k8_four_uavs``: ≥ 1.1 × greedy-seq's users;
- every held-out scenario: ≥ greedy's users, and ≥ 1.1 × greedy on average over them;
- on average over the bundled scenarios, at least the users of lookahead with h = 2;
- the model's training wall time (``train_info.json`` beside the model) ≤ 30 minutes.

    python benchmarks/generalist.py --model runs/gen/model.zip                 # 200 episodes
    python benchmarks/generalist.py --model m.zip --allow-other-scenario   # outside its family too
    python benchmarks/generalist.py --no-model --episodes 2 --oracle-episodes 0 \\
        --scenarios paper/large_var_k4                                           # smoke run

The first seed, 7 000 000, is used by no training run, probe or other benchmark.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from uavmulti import ScenarioError, bundled_scenarios, load_scenario
from uavmulti.analysis.across import evaluate_across, generalist_specs
from uavmulti.analysis.across_files import across_markdown, write_across

UNSEEN_DIR = Path(__file__).resolve().parent / "unseen"
DEFAULT_SEED = 7_000_000
GROUPS = ("paper/", "paper_wide/", "multi/")
TRAIN_LIMIT_S = 30 * 60


def unseen_scenarios(folder: Path = UNSEEN_DIR) -> dict[str, Path]:
    """The held-out scenarios: name (``unseen/<stem>``) -> YAML file."""
    return {f"unseen/{p.stem}": p for p in sorted(folder.glob("*.yaml"))}


def parse_args(argv: Sequence[str] | None = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    who = p.add_mutually_exclusive_group(required=True)
    who.add_argument("--model", help="the generalist's model.zip")
    who.add_argument("--no-model", action="store_true", help="run the baselines only")
    p.add_argument("--episodes", type=int, default=200, help="episodes per policy and scenario")
    p.add_argument("--seed", type=int, default=DEFAULT_SEED, help="first episode seed")
    p.add_argument("--oracle-episodes", type=int, default=20, help="oracle episodes (first seeds)")
    p.add_argument("--horizon", type=int, default=2, help="the lookahead baseline's horizon")
    p.add_argument(
        "--allow-other-scenario",
        action="store_true",
        help="run the DQN on scenarios outside its training family too (labelled 'any scenario')",
    )
    p.add_argument(
        "--scenarios",
        nargs="+",
        default=None,
        help="bundled or unseen/<name> scenarios (default: every bundled one and every unseen one)",
    )
    p.add_argument("--out", default="runs/generalist_bench", help="folder for the tables")
    args = p.parse_args(argv)
    if args.episodes < 1:
        p.error(f"--episodes: expected a positive number, got {args.episodes}")
    if not 0 <= args.oracle_episodes <= args.episodes:
        p.error(f"--oracle-episodes: expected 0 to --episodes ({args.episodes})")
    if args.model is not None and not Path(args.model).is_file():
        p.error(f"--model {args.model}: no such file")
    bundled = [s for s in bundled_scenarios() if s.startswith(GROUPS)]
    unseen = unseen_scenarios()
    names = [n for item in args.scenarios for n in item.split(",") if n] if args.scenarios else None
    for n in names or []:
        if n not in bundled and n not in unseen:
            p.error(f"--scenarios {n}: neither a bundled scenario nor one of {sorted(unseen)}")
    args.bundled = [s for s in bundled if names is None or s in names]
    args.unseen = [unseen[s] for s in unseen if names is None or s in names]
    return args


# ----------------------------------------------------------------------------- checks
def _fmt(x: float | None, digits: int = 3) -> str:
    return "n/a" if x is None or math.isnan(x) else f"{x:.{digits}f}"


def _nan(v: float | None) -> bool:
    return v is None or math.isnan(v)


def _row(table: Mapping[str, Any], scenario: str, label: str) -> dict[str, Any] | None:
    return next(
        (r for r in table["rows"] if r["scenario"] == scenario and r["policy"] == label), None
    )


class Checks:
    """Collects PASS / MISS / n/a lines."""

    def __init__(self) -> None:
        self.lines: list[str] = []
        self.counts = {"PASS": 0, "MISS": 0, "n/a": 0}

    def add(self, ok: bool | None, text: str) -> None:
        tag = "n/a" if ok is None else "PASS" if ok else "MISS"
        self.counts[tag] += 1
        self.lines.append(f"{tag:<4}  {text}")

    def value(
        self,
        row: dict[str, Any] | None,
        scenario: str,
        key: str,
        what: str,
        limit: float,
        upper: bool = False,
        digits: int = 3,
    ) -> float | None:
        """Check ``row[key]`` ≥ ``limit`` (≤ with ``upper``); return the value."""
        if row is None:
            return None
        if row.get("refused"):
            self.add(False, f"{scenario}: {what}: refused ({row['refused']})")
            return None
        v = row.get(key)
        if key == "delay_vs_oracle" and row.get("oracle_episodes") and _nan(v):
            self.add(
                False, f"{scenario}: {what}: undefined (no user covered on the oracle's episodes)"
            )
            return None
        if _nan(v):
            self.add(None, f"{scenario}: {what}: not measured")
            return None
        ok = v <= limit if upper else v >= limit
        sign = ("≤" if ok else ">") if upper else ("≥" if ok else "<")
        short = "" if ok else f" (off by {abs(v - limit):.{digits}f})"
        self.add(ok, f"{scenario}: {what} {v:.{digits}f} {sign} {limit:g}{short}")
        return v


def check_targets(
    bundled: Mapping[str, Any] | None, unseen: Mapping[str, Any] | None, label: str
) -> Checks:
    """The targets (module docstring) for the policy labelled ``label``."""
    c = Checks()
    if bundled is not None:
        for s in bundled["scenarios"]:
            row = _row(bundled, s, label)
            if s.startswith("paper/"):
                c.value(row, s, "users_mean", "users", 97.0, digits=2)
                c.value(row, s, "p_all", "Pr(U = N)", 0.8)
                c.value(row, s, "delay_vs_oracle", "delay / oracle's", 1.3, upper=True)
            elif s.startswith("paper_wide/"):
                c.value(row, s, "x_greedy", "users / greedy", 1.15)
            elif s == "multi/k8_four_uavs":
                c.value(row, s, "x_greedy_seq", "users / greedy-seq", 1.1)
        _average(c, bundled, label, "x_lookahead", "bundled", "users / lookahead", 1.0)
    if unseen is not None:
        for s in unseen["scenarios"]:
            c.value(_row(unseen, s, label), s, "x_greedy", "users / greedy", 1.0)
        _average(c, unseen, label, "x_greedy", "unseen", "users / greedy", 1.1)
    return c


def _average(
    c: Checks, table: Mapping[str, Any], label: str, key: str, where: str, what: str, limit: float
) -> None:
    """Mean of ``key`` over the table's scenarios (a refused scenario is a MISS)."""
    rows = [_row(table, s, label) for s in table["scenarios"]]
    if not rows:
        return
    refused = [r["scenario"] for r in rows if r is not None and r.get("refused")]
    vals = [r.get(key) for r in rows if r is not None and not r.get("refused")]
    if refused:
        c.add(False, f"{where} average: {what}: refused on {', '.join(refused)}")
    elif not vals or any(_nan(v) for v in vals):
        c.add(None, f"{where} average: {what}: not measured")
    else:
        mean = sum(vals) / len(vals)
        ok = mean >= limit
        short = "" if ok else f" (off by {limit - mean:.3f})"
        c.add(
            ok,
            f"{where} average over {len(vals)} scenarios: {what} {mean:.3f} "
            f"{'≥' if ok else '<'} {limit:g}{short}",
        )


def training_time(model: str | None, c: Checks | None = None) -> str:
    """The model's training wall time from ``train_info.json`` beside it (a line)."""
    if model is None:
        return "training wall time: no model"
    info = Path(model).parent / "train_info.json"
    try:
        data = json.loads(info.read_text(encoding="utf-8"))
        wall = float(data["train_wall_s"])
    except (OSError, ValueError, KeyError, TypeError):
        return f"training wall time: not recorded ({info} has no train_wall_s)"
    device = data.get("train_device", "?")
    demo = data.get("demonstrations") or {}
    steps = (("collect_s", "collecting demonstrations"), ("pretrain_s", "pre-training"))
    parts = [f"{demo[k]:.0f} s {what}" for k, what in steps if k in demo]
    share = f" (of which {', '.join(parts)})" if parts else ""
    line = f"training wall time: {wall:.0f} s ({wall / 60:.1f} min) on {device}{share}"
    if c is not None:
        c.add(wall <= TRAIN_LIMIT_S, f"{line} ≤ {TRAIN_LIMIT_S // 60} min")
    return line


# ----------------------------------------------------------------------------- run
def _one(
    title: str,
    scenarios: Sequence[Any],
    specs: list[tuple[str, dict[str, Any]]],
    args: argparse.Namespace,
    folder: Path,
    log: Callable[[str], None],
) -> dict[str, Any] | None:
    if not scenarios:
        print(f"## {title}\n\n(no scenarios selected)\n")
        return None
    table = evaluate_across(
        scenarios,
        specs,
        episodes=args.episodes,
        seed=args.seed,
        oracle_episodes=args.oracle_episodes,
        log=log,
    )
    write_across(table, folder, title)
    print(across_markdown(table, title, level=2))
    print(f"wrote {folder}/across.md (.csv, .json, across_users.png, across_delay.png)\n")
    return table


def main(argv: Sequence[str] | None = None) -> int:
    args = parse_args(argv)
    try:
        for path in args.unseen:  # a bad held-out file fails before any work
            load_scenario(path)
        specs = generalist_specs(args.model, args.horizon, args.allow_other_scenario)
        log = lambda line: print(line, file=sys.stderr, flush=True)  # noqa: E731
        out = Path(args.out)
        bundled = _one("Bundled scenarios", args.bundled, specs, args, out / "bundled", log)
        unseen = _one("Held-out scenarios", args.unseen, specs, args, out / "unseen", log)
    except (ValueError, ScenarioError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print("## Targets\n")
    if args.no_model:
        print("targets: no model (--no-model), nothing to check")
        print(training_time(None))
        return 0
    tables = [t for t in (bundled, unseen) if t is not None]
    label = next(p["label"] for p in tables[0]["policies"] if p["name"] == "dqn")
    checks = check_targets(bundled, unseen, label)
    training_time(args.model, checks)
    print("\n".join(checks.lines))
    n = checks.counts
    print(f"\ntargets ({label}): {n['PASS']} PASS, {n['MISS']} MISS, {n['n/a']} not measured")
    return 0


if __name__ == "__main__":
    sys.exit(main())
