"""Reproduce the paper with DQN: train one UAV, evaluate it beside greedy and random, report.

CleanRL-style single file, thin over :mod:`uavmulti.cli.train_args` (the arguments are
:class:`~uavmulti.cli.train_args.TrainArgs` plus ``--paper``; ``--help`` lists them)::

    python train/single_uav.py                                  # paper/large_var_k4, our default preset
    python train/single_uav.py --scenario paper/mobile_k4 --net rnn --seed 3
    python train/single_uav.py --preset paper                   # the paper's CNN, lr 1e-4, 500 episodes
    python train/single_uav.py --paper                          # all six paper scenarios (CNN and RNN on the mobile ones)

Each run writes ``runs/<scenario>__dqn-<net>__<seed>/`` (model.zip, checkpoints/, learning curve,
results_*.json, figures/, report.md, tb/) and prints where the report is.
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass, replace
from pathlib import Path

from uavmulti.cli.dataclass_cli import parse_dataclass
from uavmulti.cli.errors import EXIT_INTERRUPTED
from uavmulti.cli.train_args import (
    TrainArgs,
    config_from_args,
    run_script,
    train_and_report,
)

#: The paper's six scenarios: (scenario, nets) — the mobile ones with both CNN and RNN (Figs. 7-8).
PAPER_RUNS: list[tuple[str, tuple[str | None, ...]]] = [
    ("paper/large_var_k4", (None,)),
    ("paper/large_var_k8", (None,)),
    ("paper/small_var_k4", (None,)),
    ("paper/small_var_k8", (None,)),
    ("paper/mobile_k4", ("cnn", "rnn")),
    ("paper/mobile_k8", ("cnn", "rnn")),
]


@dataclass
class Args(TrainArgs):
    paper: bool = False
    """run all six paper scenarios (CNN and RNN on the mobile ones) and write runs_dir/paper_summary.md"""


def parse_args(argv: list[str] | None = None) -> Args:
    return parse_dataclass(Args, argv, description=__doc__.split("\n\n")[0])


def _table_of(report: Path) -> str:
    """The results table of a report."""
    lines = report.read_text(encoding="utf-8").splitlines()
    first = next((i for i, ln in enumerate(lines) if ln.startswith("|")), len(lines))
    end = next((i for i in range(first, len(lines)) if not lines[i].startswith("|")), len(lines))
    return "\n".join(lines[first:end])


def run_one(args: Args) -> tuple[Path, str]:
    """Train, evaluate beside greedy and random, report; (run folder, status)."""
    cfg = config_from_args(args)
    t0 = time.perf_counter()
    out = train_and_report(cfg, bundled_table=args.bundled_table)
    report = out.run / "report.md"
    if report.is_file():  # the results table of the report, then where everything is
        print(_table_of(report), flush=True)
        figures = sorted((out.run / "figures").glob("*.png"))
        if figures:
            print(f"figures: {', '.join(str(f) for f in figures)}")
    where = report if report.is_file() else out.run
    print(
        f"{cfg.scenario} dqn-{cfg.net} seed {cfg.seed}: {time.perf_counter() - t0:.0f} s -> {where}"
    )
    return out.run, out.status


def _paper_summary(args: Args, runs: list[Path]) -> Path:
    """One table over the paper runs: distinct users and Pr(U = N) of dqn, greedy, random."""
    import json

    from uavmulti.io import atomic_write_text

    rows = [
        "| scenario | net | dqn users | greedy | random | dqn Pr(U=N) | greedy Pr(U=N) | dqn delay | greedy delay |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    nan = float("nan")
    for run in runs:
        res = {
            p: json.loads((run / f"results_{p}.json").read_text())
            for p in ("dqn", "greedy", "random")
            if (run / f"results_{p}.json").is_file()
        }
        if "dqn" not in res:
            continue
        s = {p: r["summary"] for p, r in res.items()}
        g, r = s.get("greedy", {}), s.get("random", {})
        rows.append(
            f"| {res['dqn']['scenario']} | {res['dqn']['policy_info'].get('net')} | "
            f"{s['dqn']['distinct_users_mean']:.1f} | {g.get('distinct_users_mean', nan):.1f} | "
            f"{r.get('distinct_users_mean', nan):.1f} | {s['dqn']['p_all_users']:.2f} | "
            f"{g.get('p_all_users', nan):.2f} | {s['dqn']['avg_delay_mean'] or nan:.1f} | "
            f"{g.get('avg_delay_mean') or nan:.1f} |"
        )
    path = Path(args.runs_dir) / "paper_summary.md"
    head = f"# The paper's six scenarios (preset {args.preset}, seed {args.seed})\n\n"
    atomic_write_text(path, head + "\n".join(rows) + "\n")
    return path


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)

    def body() -> int:
        if not args.paper:
            return EXIT_INTERRUPTED if run_one(args)[1] == "interrupted" else 0
        runs = []
        for scenario, nets in PAPER_RUNS:
            for net in nets:
                run, status = run_one(
                    replace(args, scenario=scenario, net=net or args.net, out=None)
                )
                if status == "interrupted":
                    return EXIT_INTERRUPTED
                runs.append(run)
        print(f"summary: {_paper_summary(args, runs)}")
        return 0

    return run_script(body)


if __name__ == "__main__":
    sys.exit(main())
