"""N UAVs cooperating: train one DQN shared by all UAVs, evaluate it beside the baselines, report.

CleanRL-style single file, thin over :mod:`uavmulti.cli.train_args` and
:mod:`uavmulti.analysis.scaling` (the arguments are :class:`~uavmulti.cli.train_args.TrainArgs`
with several-UAV defaults, plus the fields below; ``--help`` lists them)::

    python train/multi_uav.py --scenario multi/k8_four_uavs --n-uavs 4            # one run + report
    python train/multi_uav.py --scenario paper/large_var_k8 --n-uavs 3 --obs map --net map
    python train/multi_uav.py --scaling 1,2,4,8 --scenario paper/large_var_k8      # users, delay vs N
    python train/multi_uav.py --scaling 1,2,4,8 --no-train                         # baselines only, seconds

A run writes ``runs/<scenario>__dqn-<net>__<seed>/`` (model.zip, learning curve, results of dqn,
greedy-seq, greedy, lookahead (h = 2) and random on the same seeds, figures, report.md).
``--scaling`` writes ``runs/scaling/<scenario>/`` (one folder per N, ``scaling.json``/``.md``
and the PNGs).
With the ``default`` preset, the several-UAV settings of
:data:`uavmulti.rl.config.MULTI_UAV_DEFAULTS` are added.
"""

from __future__ import annotations

import contextlib
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from uavmulti.cli.dataclass_cli import parse_dataclass
from uavmulti.cli.errors import EXIT_INTERRUPTED
from uavmulti.cli.train_args import (
    NET_CHOICES,
    TrainArgs,
    config_from_args,
    run_script,
    train_and_report,
)
from uavmulti.rl.config import multi_uav_defaults, preset

#: Policies evaluated beside the DQN.
BASELINES = ["greedy-seq", "greedy", "lookahead", "random"]


@dataclass
class Args(TrainArgs):
    scenario: str = "multi/k8_four_uavs"
    """bundled scenario name or YAML file"""
    n_uavs: int | None = None
    """number of UAVs (default: the scenario's uavs.count); ignored with --scaling"""
    obs: str | None = "team"
    """observation mode: paper, team (paper rows + the others' relative positions + the UAV's index) or map (grids)"""
    net: str | None = field(default="mlp", metadata={"choices": NET_CHOICES})
    """network: mlp, cnn, rnn, or map (a CNN over the map grids; use it with --obs map)"""
    episodes: int | None = 3000
    """training episodes per run (3000: with 4 UAVs 1000 were too few to beat greedy-seq)"""
    reward_mode: str | None = None
    """override reward.mode: individual (credit split among the UAVs covering a user) or team"""
    start: str | None = None
    """override uavs.start: center or random (a start list that does not fit N keeps its first point)"""
    slots: int | None = None
    """override uavs.slots (T, the battery)"""
    scaling: str | None = None
    """comma-separated UAV counts (1,2,4,8): train and evaluate each N, plot the metrics against N"""
    no_train: bool = False
    """with --scaling: evaluate the baselines only (greedy-seq, greedy, random); no DQN"""
    reuse: bool = False
    """with --scaling: keep models and results files that already exist in the study folder"""


def parse_args(argv: list[str] | None = None) -> Args:
    return parse_dataclass(Args, argv, description=__doc__.split("\n\n")[0])


def scenario_overrides(args: Args) -> dict[str, Any]:
    """Scenario overrides from the --reward-mode, --start and --slots arguments."""
    over: dict[str, Any] = {}
    if args.reward_mode is not None:
        over["reward_mode"] = args.reward_mode
    if args.start is not None:
        over["start"] = args.start
    if args.slots is not None:
        over["slots"] = args.slots
    return over


def run_one(args: Args) -> str:
    """Train, evaluate dqn beside greedy-seq, greedy, lookahead and random, write the report; the status."""
    cfg = config_from_args(
        args, scenario_overrides(args), baselines=BASELINES, **multi_uav_defaults(args.preset)
    )
    t0 = time.perf_counter()
    out = train_and_report(cfg, bundled_table=args.bundled_table)
    report = out.run / "report.md"
    where = report if report.is_file() else out.run
    print(
        f"{cfg.scenario} dqn-{cfg.net} seed {cfg.seed}: {time.perf_counter() - t0:.0f} s -> {where}"
    )
    return out.status


def run_scaling(args: Args) -> Path:
    """The scaling study over ``args.scaling``; returns the study folder."""
    from uavmulti.analysis.scaling import parse_ns, scaling_study
    from uavmulti.scenario import load_scenario, parse_overrides

    ns = parse_ns(args.scaling or "")
    options: dict[str, Any] = {
        "train": not args.no_train,
        "preset": args.preset,
        "obs": args.obs,
        "net": args.net,
        "seed": args.seed,
        "eval_episodes": 50 if args.eval_episodes is None else args.eval_episodes,
        "eval_seed": preset(
            args.preset, scenario=args.scenario, eval_seed=args.eval_seed
        ).eval_seed,
        "overrides": {**parse_overrides(args.set), **scenario_overrides(args)},
        "train_kwargs": {**multi_uav_defaults(args.preset), "device": args.device},
        "reuse": args.reuse,
        "progress": args.progress,
    }
    if args.episodes is not None:
        options["episodes"] = args.episodes
    out = args.out
    if out is None:
        out = Path(args.runs_dir) / "scaling" / load_scenario(args.scenario).name.replace("/", "_")
    with contextlib.ExitStack() as stack:
        if not args.no_train:
            from uavmulti.rl.device import torch_threads

            stack.enter_context(torch_threads(1))  # the training's thread count, evaluations too
        data = scaling_study(args.scenario, ns, out=out, **options)
    return Path(data["figures"][0]).parent


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)

    def body() -> int:
        if args.no_train and args.scaling is None:
            raise ValueError("--no-train: only with --scaling (the baselines-only study)")
        if args.scaling is not None:
            run_scaling(args)
            return 0
        return EXIT_INTERRUPTED if run_one(args) == "interrupted" else 0

    return run_script(body)


if __name__ == "__main__":
    sys.exit(main())
