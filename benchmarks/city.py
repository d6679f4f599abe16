"""City worlds: the planners (and optionally a learned model) on the bundled ``city/`` scenarios.

Every policy plays the same E episodes of every world (seeds ``--seed`` .. ``--seed + E − 1``;
the default first seed, 920 000, is used by no other benchmark or test), through
:func:`uavmulti.analysis.evaluation.evaluate`. It writes one Markdown table per run: mean
distinct users ± 95 % CI (Student t over the episodes), the ratio of each policy to
``lookahead`` h = 2 and to ``greedy-seq`` in mean users, and CPU milliseconds per UAV decision
(``time.process_time`` of the whole evaluation divided by episodes · slots · UAVs: on a shared
machine the wall clock measures the other jobs). ``--model`` adds ``dqn`` with that model; a
model that cannot run a world says why in one line and that row is left out. No asserts: it
measures. The oracle is not run (minutes per episode on these worlds).

    python benchmarks/city.py                                      # 3 episodes, every city world
    python benchmarks/city.py --episodes 1 --worlds city/corners_4km_k8 --policies coordinated
    python benchmarks/city.py --paper     # the paper's six 1 km scenarios instead (coordinated vs lookahead)
    python benchmarks/city.py --model runs/city/model.zip

The table goes to ``--out`` (default ``benchmarks/measured/city/city.md``, or ``paper.md`` with
``--paper``) and the figures beside it as JSON (atomic writes).
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path
from typing import Any

from uavmulti import ScenarioError, bundled_scenarios, load_scenario
from uavmulti.analysis.evaluation import evaluate
from uavmulti.io import atomic_write_text, write_json

POLICIES = ("greedy-seq", "lookahead", "coordinated")
DEFAULT_SEED = 920_000
HERE = Path(__file__).resolve().parent / "measured" / "city"


def _csv(text: str) -> list[str]:
    return [x.strip() for x in text.split(",") if x.strip()]


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--episodes", type=int, default=3, help="episodes per policy and world")
    p.add_argument("--seed", type=int, default=DEFAULT_SEED, help="first episode seed")
    p.add_argument("--worlds", default=None, help="comma-separated scenarios (default: city/*)")
    p.add_argument("--paper", action="store_true", help="the paper's six scenarios instead")
    p.add_argument("--policies", default=",".join(POLICIES), help="comma-separated policies")
    p.add_argument("--model", default=None, help="also evaluate dqn with this model")
    p.add_argument("--out", default=None, help="the Markdown table (JSON beside it)")
    args = p.parse_args(argv)
    if args.episodes < 1:
        p.error(f"--episodes: expected a positive number, got {args.episodes}")
    if args.worlds:
        args.worlds = _csv(args.worlds)
    else:
        prefix = "paper/" if args.paper else "city/"
        args.worlds = [n for n in bundled_scenarios() if n.startswith(prefix)]
    for name in args.worlds:  # a bad name or file fails before any work
        try:
            load_scenario(name)
        except ScenarioError as exc:
            p.error(f"--worlds: {exc}")
    args.policies = _csv(args.policies)
    if args.model is not None:
        if not Path(args.model).is_file():
            p.error(f"--model: {args.model}: no such file")
        args.policies.append("dqn")
    if args.out is None:
        args.out = str(HERE / ("paper.md" if args.paper else "city.md"))
    return args


def run_one(world: str, policy: str, args: argparse.Namespace) -> dict[str, Any] | None:
    kwargs = {"model": args.model} if policy == "dqn" else {}
    t0 = time.process_time()
    try:
        res = evaluate(world, policy, episodes=args.episodes, seed=args.seed, policy_kwargs=kwargs)
    except ValueError as exc:  # a model that does not fit the world: say so, go on
        print(f"  {world} {policy}: not run: {exc}", file=sys.stderr)
        return None
    cpu = time.process_time() - t0
    s = res["summary"]
    decisions = args.episodes * res["slots"] * res["n_uavs"]
    return {
        "world": world,
        "policy": policy,
        "n_uavs": res["n_uavs"],
        "n_users": res["n_users"],
        "users": s["distinct_users_mean"],
        "users_ci95": s["distinct_users_ci95"],
        "ms_per_uav_decision": cpu / decisions * 1000.0,
        "per_episode": res.get("per_episode", {}).get("distinct_users"),
    }


def _num(x: float | None, digits: int = 1) -> str:
    return "n/a" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.{digits}f}"


def table(rows: list[dict[str, Any]]) -> str:
    ref = {(r["world"], r["policy"]): r["users"] for r in rows}
    head = "| world | K | N | policy | users ± 95 % CI | × lookahead | × greedy-seq | ms / UAV decision |"
    lines = [head, "|---|---:|---:|---|---:|---:|---:|---:|"]
    for r in rows:
        la, gs = ref.get((r["world"], "lookahead")), ref.get((r["world"], "greedy-seq"))
        lines.append(
            f"| {r['world']} | {r['n_uavs']} | {r['n_users']} | {r['policy']} | "
            f"{_num(r['users'])} ± {_num(r['users_ci95'])} | "
            f"{_num(r['users'] / la if la else math.nan, 3)} | "
            f"{_num(r['users'] / gs if gs else math.nan, 3)} | "
            f"{_num(r['ms_per_uav_decision'], 3)} |"
        )
    return "\n".join(lines)


def summary(rows: list[dict[str, Any]]) -> str:
    """Each policy's mean ratio to lookahead and its worst ratio to greedy-seq over the worlds."""
    ref = {(r["world"], r["policy"]): r["users"] for r in rows}
    out = []
    for pol in dict.fromkeys(r["policy"] for r in rows):
        mine = [r for r in rows if r["policy"] == pol]
        la = [
            r["users"] / ref[(r["world"], "lookahead")]
            for r in mine
            if ref.get((r["world"], "lookahead"))
        ]
        gs = [
            r["users"] / ref[(r["world"], "greedy-seq")]
            for r in mine
            if ref.get((r["world"], "greedy-seq"))
        ]
        parts = [f"{pol}:"]
        if la:
            parts.append(f"mean × lookahead {sum(la) / len(la):.3f} over {len(la)} worlds")
        if gs:
            parts.append(f"worst × greedy-seq {min(gs):.3f}")
        out.append(" ".join(parts))
    return "\n".join(out)


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    rows = []
    for world in args.worlds:
        for pol in args.policies:
            row = run_one(world, pol, args)
            if row is not None:
                rows.append(row)
                print(f"  {world} {pol}: {row['users']:.1f}", file=sys.stderr, flush=True)
    last = args.seed + args.episodes - 1
    text = (
        f"{args.episodes} episodes per row, seeds {args.seed}..{last}; CPU time per UAV "
        f"decision (the whole evaluation, env steps included)\n\n{table(rows)}\n\n{summary(rows)}\n"
    )
    print(text)
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(args.out, text)
    write_json(
        Path(args.out).with_suffix(".json"),
        {"episodes": args.episodes, "seed": args.seed, "rows": rows},
    )
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
