"""City worlds: the planners (and optionally a learned model) on the bundled ``city/`` scenarios.

Every policy plays the same E episodes of every world (seeds ``--seed`` .. ``--seed + E − 1``;
the default first seed, 920 000, is used by no other benchmark or test), through
:func:`uavmulti.analysis.evaluation.evaluate`. It writes one Markdown table per run: mean
distinct users ± 95 % CI (Student t over the episodes), the ratio of each policy to
``lookahead`` h = 2, to ``greedy-seq`` and (when it is run) to ``coordinated`` in mean users,
how the team moved (``points / slot``: the distinct hover points its UAVs stand on after a
slot, on average; ``reversals``: the share of moves that undo the UAV's move before, such as N
after S) and CPU milliseconds per UAV decision
(``time.process_time`` of the whole evaluation divided by episodes · slots · UAVs: on a shared
machine the wall clock measures the other jobs; one untimed episode of each policy but the
oracle runs first, so that no row carries the process's one-off costs: torch's first calls,
imports, caches). ``--model`` adds ``dqn`` with that model; a
model that cannot run a world says why in one line and that row is left out;
``--team-decode argmax,distinct`` runs it once per decoding of the team's Q-values (the
``dqn`` policy's ``team_decode``; rows ``dqn`` and ``dqn-distinct``); ``--no-back`` runs each
once more with the policy's ``no_back`` rule (no UAV undoes its last move; rows
``dqn-no-back``, ``dqn-distinct-no-back``). ``--oracle`` adds
the oracle's plan (``--policy oracle``, with ``--oracle-time-limit`` seconds per episode; minutes
per episode on these worlds, so it is off by default) and a ``× oracle`` column. No asserts: it
measures.

``--allow-other-scenario`` lets the model run on worlds outside the family it was trained on
(the paper's six 1 km scenarios for a city model; otherwise those rows are left out).
``--held-out`` plays, instead of the bundled worlds, worlds drawn from ``families/city`` with
family seeds from 930 000 (no training run, probe or evaluation draws them: training resets its
copies with small seeds and continues their generators, probes start at 10 000, evaluations at 0
or 7 000 000), each with one thing fixed and the rest the family's draw (:data:`HELD_OUT`):
8 UAVs; 16 UAVs from the corners with the family's shortest battery (40 slots); 24 UAVs with
every cluster moving; 32 UAVs. Default 20 episodes each; ``--worlds`` picks some of them.

    python benchmarks/city.py                                      # 3 episodes, every city world
    python benchmarks/city.py --episodes 1 --worlds city/corners_4km_k8 --policies coordinated
    python benchmarks/city.py --paper     # the paper's six 1 km scenarios instead (coordinated vs lookahead)
    python benchmarks/city.py --held-out --model runs/city/model.zip   # drawn worlds, 20 episodes
    python benchmarks/city.py --paper --model runs/city/model.zip --allow-other-scenario

The table goes to ``--out`` (default ``benchmarks/measured/city/city.md``, or ``paper.md`` with
``--paper``) and the figures beside it as JSON (atomic writes).
"""

from __future__ import annotations

import argparse
import contextlib
import io
import math
import shlex
import sys
import time
from pathlib import Path
from typing import Any

from uavmulti import Scenario, ScenarioError, bundled_scenarios, load_scenario
from uavmulti.analysis.evaluation import evaluate
from uavmulti.io import atomic_write_text, write_json
from uavmulti.rl.greedy import TEAM_DECODES

POLICIES = ("greedy-seq", "lookahead", "coordinated")
#: The row label of the model under each decoding.
DQN_ROW = {"argmax": "dqn", "distinct": "dqn-distinct"}
#: The row suffix of a dqn row run with the policy's ``no_back`` rule (``--no-back``).
NO_BACK = "-no-back"
DEFAULT_SEED = 920_000
HERE = Path(__file__).resolve().parent / "measured" / "city"
HELD_OUT_SEED = 930_000
HELD_OUT_EPISODES = 20
#: The held-out draws: name -> (family seed, overrides of families/city).
HELD_OUT: dict[str, tuple[int, dict[str, Any]]] = {
    "held-out/k8": (HELD_OUT_SEED + 1, {"n_uavs": 8}),
    "held-out/k16_corners_short": (
        HELD_OUT_SEED + 2,
        {"n_uavs": 16, "start": "corners", "slots": 40},
    ),
    "held-out/k24_moving": (HELD_OUT_SEED + 3, {"n_uavs": 24, "family__mobility__p_moving": 1.0}),
    "held-out/k32": (HELD_OUT_SEED + 4, {"n_uavs": 32}),
}


def held_out_worlds() -> dict[str, Scenario]:
    """The held-out worlds (:data:`HELD_OUT`), drawn from ``families/city``."""
    fam = load_scenario("families/city")
    return {
        name: fam.replace(**over).draw(seed, name=name) for name, (seed, over) in HELD_OUT.items()
    }


def _csv(text: str) -> list[str]:
    return [x.strip() for x in text.split(",") if x.strip()]


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument(
        "--episodes",
        type=int,
        default=None,
        help=f"episodes per policy and world (default 3; {HELD_OUT_EPISODES} with --held-out)",
    )
    p.add_argument("--seed", type=int, default=DEFAULT_SEED, help="first episode seed")
    p.add_argument("--worlds", default=None, help="comma-separated scenarios (default: city/*)")
    p.add_argument("--paper", action="store_true", help="the paper's six scenarios instead")
    p.add_argument(
        "--held-out", action="store_true", help="worlds drawn from families/city instead"
    )
    p.add_argument("--oracle", action="store_true", help="also the oracle's plan (slow)")
    p.add_argument(
        "--oracle-time-limit", type=float, default=None, help="the oracle's seconds per episode"
    )
    p.add_argument("--policies", default=",".join(POLICIES), help="comma-separated policies")
    p.add_argument("--model", default=None, help="also evaluate dqn with this model")
    p.add_argument(
        "--team-decode",
        default="argmax",
        help="comma-separated decodings of the model's Q-values (argmax, distinct; default argmax)",
    )
    p.add_argument(
        "--no-back",
        action="store_true",
        help="also run each decoding with the dqn policy's no_back rule (rows ...-no-back)",
    )
    p.add_argument(
        "--allow-other-scenario",
        action="store_true",
        help="run the model on worlds outside its family too (the paper's six for a city model)",
    )
    p.add_argument("--out", default=None, help="the Markdown table (JSON beside it)")
    args = p.parse_args(argv)
    if args.episodes is None:
        args.episodes = HELD_OUT_EPISODES if args.held_out else 3
    if args.episodes < 1:
        p.error(f"--episodes: expected a positive number, got {args.episodes}")
    if args.oracle_time_limit is not None and not 0 < args.oracle_time_limit < math.inf:
        p.error(f"--oracle-time-limit: expected a positive number, got {args.oracle_time_limit}")
    if args.paper and (args.worlds or args.held_out):
        p.error("--paper: not with --worlds or --held-out")
    args.scenarios = {}
    if args.held_out:
        args.scenarios = held_out_worlds()
        chosen = _csv(args.worlds) if args.worlds else list(args.scenarios)
        if not chosen or set(chosen) - set(args.scenarios):
            p.error(f"--worlds with --held-out: expected some of {', '.join(args.scenarios)}")
        args.worlds = chosen
    elif args.worlds:
        args.worlds = _csv(args.worlds)
    else:
        prefix = "paper/" if args.paper else "city/"
        args.worlds = [n for n in bundled_scenarios() if n.startswith(prefix)]
    for name in args.worlds:  # a bad name or file fails before any work
        if name in args.scenarios:
            continue
        try:
            load_scenario(name)
        except ScenarioError as exc:
            p.error(f"--worlds: {exc}")
    args.policies = _csv(args.policies)
    if args.model is not None:
        if not Path(args.model).is_file():
            p.error(f"--model: {args.model}: no such file")
        decodes = _csv(args.team_decode)
        if not decodes or set(decodes) - set(TEAM_DECODES):
            p.error(f"--team-decode: expected some of {', '.join(TEAM_DECODES)}")
        args.policies += [DQN_ROW[d] for d in decodes]
        if args.no_back:
            args.policies += [DQN_ROW[d] + NO_BACK for d in decodes]
    if args.oracle:
        args.policies.append("oracle")
    if args.out is None:
        stem = "paper" if args.paper else "city_held_out" if args.held_out else "city"
        args.out = str(HERE / f"{stem}.md")
    return args


def run_one(world: str, policy: str, args: argparse.Namespace) -> dict[str, Any] | None:
    kwargs: dict[str, Any] = {}
    label = policy
    if (row := policy.removesuffix(NO_BACK)) in DQN_ROW.values():
        decode = next(d for d, r in DQN_ROW.items() if r == row)
        kwargs = {"model": args.model, "allow_other_scenario": args.allow_other_scenario}
        kwargs["team_decode"] = decode  # always said: a model may record another as its own
        kwargs["no_back"] = policy.endswith(NO_BACK)
        policy = "dqn"
    elif policy == "oracle" and args.oracle_time_limit is not None:
        kwargs = {"time_limit": args.oracle_time_limit}
    scenario = args.scenarios.get(world, world)
    moves: list[tuple[float, float]] = []
    t0 = time.process_time()
    try:
        res = evaluate(
            scenario,
            policy,
            episodes=args.episodes,
            seed=args.seed,
            policy_kwargs=kwargs,
            on_episode=lambda _, r: moves.append(how_it_moved(r.trajectory)),
        )
    except ValueError as exc:  # a model that does not fit the world: say so, go on
        print(f"  {world} {label}: not run: {exc}", file=sys.stderr)
        return None
    cpu = time.process_time() - t0
    s = res["summary"]
    decisions = args.episodes * res["slots"] * res["n_uavs"]
    return {
        "world": world,
        "policy": label,
        "n_uavs": res["n_uavs"],
        "n_users": res["n_users"],
        "users": s["distinct_users_mean"],
        "users_ci95": s["distinct_users_ci95"],
        "ms_per_uav_decision": cpu / decisions * 1000.0,
        "points_per_slot": sum(m[0] for m in moves) / len(moves),
        "reversals": sum(m[1] for m in moves) / len(moves),
        "per_episode": res.get("per_episode", {}).get("distinct_users"),
    }


def how_it_moved(trajectory: list[list[tuple[int, int]]]) -> tuple[float, float]:
    """Of one episode's hover points (start, then each slot's, per UAV): the mean number of
    distinct points the team stands on after each slot, and the share of UAV moves after the
    first that undo the move before (a displacement the opposite of the previous one)."""
    slots = trajectory[1:]
    points = sum(len(set(p)) for p in slots) / max(len(slots), 1)
    back = total = 0
    for a, b, c in zip(trajectory, trajectory[1:], trajectory[2:], strict=False):
        for (ax, ay), (bx, by), (cx, cy) in zip(a, b, c, strict=True):
            total += 1
            back += (cx - bx, cy - by) == (ax - bx, ay - by) != (0, 0)
    return points, back / max(total, 1)


def _num(x: float | None, digits: int = 1) -> str:
    return "n/a" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.{digits}f}"


def table(rows: list[dict[str, Any]]) -> str:
    ref = {(r["world"], r["policy"]): r["users"] for r in rows}
    coord = any(r["policy"] == "coordinated" for r in rows)
    oracle = any(r["policy"] == "oracle" for r in rows)
    head = "| world | K | N | policy | users ± 95 % CI | × lookahead | × greedy-seq |"
    head += " × coordinated |" if coord else ""
    head += " × oracle |" if oracle else ""
    lines = [
        head + " points / slot | reversals | ms / UAV decision |",
        "|---|---:|---:|---|---:|---:|---:|" + "---:|" * (3 + coord + oracle),
    ]
    for r in rows:
        la, gs = ref.get((r["world"], "lookahead")), ref.get((r["world"], "greedy-seq"))
        line = (
            f"| {r['world']} | {r['n_uavs']} | {r['n_users']} | {r['policy']} | "
            f"{_num(r['users'])} ± {_num(r['users_ci95'])} | "
            f"{_num(r['users'] / la if la else math.nan, 3)} | "
            f"{_num(r['users'] / gs if gs else math.nan, 3)} |"
        )
        if coord:
            co = ref.get((r["world"], "coordinated"))
            line += f" {_num(r['users'] / co if co else math.nan, 3)} |"
        if oracle:
            orc = ref.get((r["world"], "oracle"))
            line += f" {_num(r['users'] / orc if orc else math.nan, 3)} |"
        lines.append(
            f"{line} {_num(r['points_per_slot'])} | {_num(r['reversals'], 3)} | "
            f"{_num(r['ms_per_uav_decision'], 3)} |"
        )
    return "\n".join(lines)


#: The bundled worlds drawn to reproduce the settings the planner's targets were set on (the
#: other six were the first ones bundled); their summary lines are given apart.
DRAWN = "city/drawn_"


def _groups(worlds: list[str]) -> dict[str, list[str]]:
    drawn = [w for w in worlds if w.startswith(DRAWN)]
    first = [w for w in worlds if not w.startswith(DRAWN)]
    if not drawn or not first:
        return {"": worlds}
    return {" (first six)": first, f" ({DRAWN}*)": drawn, " (all)": worlds}


def _ratios(rows: list[dict[str, Any]], pol: str, ref_pol: str, worlds: list[str]) -> list[float]:
    ref = {(r["world"], r["policy"]): r["users"] for r in rows}
    return [
        r["users"] / ref[(r["world"], ref_pol)]
        for r in rows
        if r["policy"] == pol and r["world"] in worlds and ref.get((r["world"], ref_pol))
    ]


def summary(rows: list[dict[str, Any]]) -> str:
    """Each policy's mean ratio to lookahead, its worst ratio to greedy-seq, its mean and worst
    ratio to coordinated and its mean ratio to the oracle's plan (those that were run) over the
    worlds; the drawn worlds and the first six apart, and together."""
    out = []
    worlds = list(dict.fromkeys(r["world"] for r in rows))
    for pol in dict.fromkeys(r["policy"] for r in rows):
        for label, group in _groups(worlds).items():
            la = _ratios(rows, pol, "lookahead", group)
            gs = _ratios(rows, pol, "greedy-seq", group)
            co = _ratios(rows, pol, "coordinated", group)
            orc = _ratios(rows, pol, "oracle", group)
            parts = [f"{pol}{label}:"]
            if la:
                parts.append(f"mean × lookahead {sum(la) / len(la):.3f} over {len(la)} worlds")
            if gs:
                parts.append(f"worst × greedy-seq {min(gs):.3f}")
            if co and pol != "coordinated":
                parts.append(f"mean × coordinated {sum(co) / len(co):.3f} worst {min(co):.3f}")
            if orc:
                parts.append(f"mean × oracle {sum(orc) / len(orc):.3f} over {len(orc)} worlds")
            out.append(" ".join(parts))
    return "\n".join(out)


def warm_up(args: argparse.Namespace) -> None:
    """One untimed episode of each policy but the oracle (minutes an episode) on the first
    world, its messages dropped: the process's one-off costs (torch's first calls, imports,
    caches) would otherwise land in the first row's CPU time (5 ms per decision instead of 0.6
    for one UAV on the 1 km world). Episodes are seeded, so the rows after it are unchanged."""
    once = argparse.Namespace(**{**vars(args), "episodes": 1})
    with contextlib.redirect_stderr(io.StringIO()):
        for pol in args.policies:
            if pol != "oracle":
                run_one(args.worlds[0], pol, once)


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    command = shlex.join(
        ["python", "benchmarks/city.py", *(sys.argv[1:] if argv is None else argv)]
    )
    warm_up(args)
    rows = []
    for world in args.worlds:
        for pol in args.policies:
            row = run_one(world, pol, args)
            if row is not None:
                rows.append(row)
                print(f"  {world} {pol}: {row['users']:.1f}", file=sys.stderr, flush=True)
    last = args.seed + args.episodes - 1
    text = (
        f"`{command}`\n\n{args.episodes} episodes per row, seeds {args.seed}..{last}; CPU time per UAV "
        f"decision (the whole evaluation, env steps included)\n\n{table(rows)}\n\n{summary(rows)}\n"
    )
    print(text)
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(args.out, text)
    write_json(
        Path(args.out).with_suffix(".json"),
        {"command": command, "episodes": args.episodes, "seed": args.seed, "rows": rows},
    )
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
