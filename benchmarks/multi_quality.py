"""Multi-UAV quality: one DQN shared by the UAVs vs greedy-seq vs greedy vs random.

For each start (the scenario's own ``uavs.start``, ``center``, ``random`` or ``quadrants``) it
evaluates the baselines (``greedy-seq``, ``greedy``, ``random``) on the same episode seeds, trains
one DQN shared by the UAVs per (observation mode, seed) with :func:`uavmulti.rl.train.train`
(the ``default`` preset plus :func:`uavmulti.rl.config.multi_uav_defaults`, as
``train/multi_uav.py`` does), evaluates each
deterministically with ``make_policy("dqn", model=...)`` on the same seeds, and prints the table
(mean distinct users ± 95 % CI, Pr(U = N_users), mean delay, fairness, training wall time)::

    python benchmarks/multi_quality.py                                   # k8_four_uavs_tight, N = 4
    python benchmarks/multi_quality.py --starts center,quadrants --obs team,paper --seeds 0,1
    python benchmarks/multi_quality.py --scenario multi/k8_four_uavs --no-train

Run folders: ``<out>/<start>/<obs>_s<seed>/`` (model.zip, learning curve, train_info.json) and
results files ``<out>/<start>/results_<policy>.json``; the table goes to ``<out>/quality.md`` and
every figure to ``<out>/quality.json`` (atomic writes). No asserts: it measures and reports.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path
from typing import Any

import _timing

BASELINES = ("greedy-seq", "greedy", "random")


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--scenario", default="multi/k8_four_uavs_tight", help="bundled name or YAML")
    p.add_argument("--n-uavs", type=int, default=None, help="UAVs (default: the scenario's)")
    p.add_argument(
        "--starts",
        default="scenario,quadrants",
        help="comma-separated: scenario (its uavs.start), center, random, quadrants "
        "(the four quadrant centres; 4 UAVs)",
    )
    p.add_argument(
        "--obs", default="team,paper", help="comma-separated observation modes for the DQN"
    )
    p.add_argument("--net", default="mlp", help="network of the DQN")
    p.add_argument("--seeds", default="0", help="comma-separated training seeds")
    p.add_argument("--episodes", type=int, default=1000, help="training episodes per run")
    p.add_argument("--eval-episodes", type=int, default=200, help="evaluation episodes per policy")
    p.add_argument("--eval-seed", type=int, default=0, help="first evaluation seed")
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="FIELD=VALUE",
        help="extra TrainConfig field (Python literal), e.g. --set lr=5e-4; repeatable",
    )
    p.add_argument("--no-train", action="store_true", help="baselines only")
    p.add_argument("--reuse", action="store_true", help="keep models and results already in --out")
    p.add_argument("--out", default="runs/multi_quality", help="output folder")
    _timing.add_threads_argument(p)
    args = p.parse_args(argv)
    _timing.require_positive(p, threads=args.threads)
    return args


def _csv(text: str) -> list[str]:
    return [x.strip() for x in text.split(",") if x.strip()]


def _literal(text: str) -> Any:
    import ast

    try:
        return ast.literal_eval(text)
    except (ValueError, SyntaxError):
        return text


def start_override(start: str, side: float, n_uavs: int) -> dict[str, Any]:
    """The scenario override of a ``--starts`` entry (``{}`` for ``scenario``)."""
    if start == "scenario":
        return {}
    if start == "quadrants":
        if n_uavs != 4:
            raise ValueError(f"--starts quadrants: needs 4 UAVs, got {n_uavs}")
        a, b = side / 4, 3 * side / 4
        return {"start": [[a, a], [b, a], [a, b], [b, b]]}
    if start in ("center", "random"):
        return {"start": start}
    raise ValueError(f"--starts: unknown start {start!r} (scenario, center, random, quadrants)")


def _row(res: dict[str, Any], wall: float | None = None) -> dict[str, Any]:
    s = res["summary"]
    return {
        "distinct_users": s["distinct_users_mean"],
        "ci95": s["distinct_users_ci95"],
        "p_all_users": s["p_all_users"],
        "avg_delay": s["avg_delay_mean"],
        "fairness": s["fairness_mean"],
        "train_s": wall,
    }


def _evaluate(path: Path, reuse: bool, **kw: Any) -> dict[str, Any]:
    from uavmulti.analysis.evaluation import evaluate
    from uavmulti.io import read_json

    if reuse and path.is_file():
        return read_json(path)
    return evaluate(out=path, **kw)


def _train(
    args: argparse.Namespace,
    scenario: str,
    over: dict[str, Any],
    obs: str,
    seed: int,
    run: Path,
    extra: dict[str, Any],
) -> tuple[Path, float]:
    from uavmulti.rl.config import multi_uav_defaults, preset
    from uavmulti.rl.train import train

    model = run / "model.zip"
    if args.reuse and model.is_file():
        return model, math.nan
    cfg = preset(
        "default",
        scenario=scenario,
        n_uavs=args.n_uavs,
        obs=obs,
        net=args.net,
        seed=seed,
        episodes=args.episodes,
        eval_episodes=0,
        out=str(run),
        overrides=over or None,
        progress=False,
        tensorboard=False,
        **{**multi_uav_defaults("default"), **extra},
    )
    t0 = time.perf_counter()
    train(cfg)
    return model, time.perf_counter() - t0


def _scenario_for(
    scn: Any, name: str, over: dict[str, Any], folder: Path
) -> tuple[str, dict[str, Any]]:
    """(scenario, overrides) for a start: a start *list* goes into ``folder/scenario.yaml``
    (training probes other team sizes, for which a list override of K points is invalid, while a
    scenario file's list shrinks to its first point)."""
    if not isinstance(over.get("start"), list):
        return name, over
    import yaml

    from uavmulti.io import atomic_write_text

    data = scn.replace(**over).model_dump(mode="json")
    data["description"] = f"{data['description']}; start overridden by benchmarks/multi_quality.py"
    path = folder / "scenario.yaml"
    atomic_write_text(path, yaml.safe_dump(data, sort_keys=False, allow_unicode=True))
    rest = {k: v for k, v in over.items() if k != "start"}
    return str(path), rest


def _line(name: str, row: dict[str, Any]) -> str:
    return f"{name:<16} {row['distinct_users']:6.1f} ± {row['ci95']:.1f}"


def markdown(data: dict[str, Any]) -> str:
    """The table of :func:`main`'s figures."""
    lines = [
        f"# Multi-UAV quality: {data['scenario']}, N = {data['n_uavs']}, T = {data['slots']}",
        "",
        f"{data['eval_episodes']} evaluation episodes (seeds {data['eval_seed']}..), "
        "the same for every "
        f"policy; DQN: {data['episodes']} training episodes, net {data['net']}, deterministic; "
        f"extra settings {data['extra'] or '{}'}.",
        "",
        "| start | policy | distinct users ± 95 % CI | Pr(U = N_users) | mean delay | fairness "
        "| train s |",
        "|---|---|---|---|---|---|---|",
    ]
    for start, rows in data["results"].items():
        for name, r in rows.items():
            wall = (
                "—" if r["train_s"] is None or math.isnan(r["train_s"]) else f"{r['train_s']:.0f}"
            )
            delay = "—" if r["avg_delay"] is None else f"{r['avg_delay']:.2f}"
            lines.append(
                f"| {start} | {name} | {r['distinct_users']:.1f} ± {r['ci95']:.1f} | "
                f"{r['p_all_users']:.2f} | "
                f"{delay} | {r['fairness']:.3f} | {wall} |"
            )
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    from uavmulti.rl.device import torch_threads

    with torch_threads(args.threads):
        return _run(args)


def _run(args: argparse.Namespace) -> int:
    """The work of :func:`main` (torch's thread count already set)."""
    from uavmulti import load_scenario
    from uavmulti.io import atomic_write_text, write_json

    try:
        scn = load_scenario(args.scenario)
        extra = dict(kv.split("=", 1) for kv in args.set)
        n_uavs = args.n_uavs or scn.uavs.count
        overs = {s: start_override(s, float(scn.area.side), n_uavs) for s in _csv(args.starts)}
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    extra = {k: _literal(v) for k, v in extra.items()}
    out = Path(args.out)
    data: dict[str, Any] = {
        "scenario": scn.name,
        "n_uavs": n_uavs,
        "slots": scn.uavs.slots,
        "net": args.net,
        "episodes": args.episodes,
        "eval_episodes": args.eval_episodes,
        "eval_seed": args.eval_seed,
        "extra": extra,
        "results": {},
        "runs": {},
    }
    for start, over in overs.items():
        folder = out / start
        folder.mkdir(parents=True, exist_ok=True)
        scenario, over = _scenario_for(scn, args.scenario, over, folder)
        rows: dict[str, Any] = {}
        common = {
            "scenario": scenario,
            "episodes": args.eval_episodes,
            "seed": args.eval_seed,
            "n_uavs": n_uavs,
        }
        for pol in BASELINES:
            res = _evaluate(
                folder / f"results_{pol}.json",
                args.reuse,
                policy=pol,
                overrides=over or None,
                **common,
            )
            rows[pol] = _row(res)
            print(f"{start:<9} {_line(pol, rows[pol])}", flush=True)
        if not args.no_train:
            for obs in _csv(args.obs):
                for seed in (int(s) for s in _csv(args.seeds)):
                    run = folder / f"{obs}_s{seed}"
                    model, wall = _train(args, scenario, over, obs, seed, run, extra)
                    res = _evaluate(
                        folder / f"results_dqn_{obs}_s{seed}.json",
                        args.reuse,
                        policy="dqn",
                        policy_kwargs={"model": str(model)},
                        overrides={**over, "obs": obs},
                        **common,
                    )
                    name = f"dqn {obs} s{seed}"
                    rows[name] = _row(res, wall)
                    data["runs"][f"{start}/{name}"] = str(run)
                    print(
                        f"{start:<9} {_line(name, rows[name])}  (train {wall:.0f} s, {run})",
                        flush=True,
                    )
        data["results"][start] = rows
        write_json(out / "quality.json", data)
    text = markdown(data)
    atomic_write_text(out / "quality.md", text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
