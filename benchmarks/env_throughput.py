"""Env throughput: steps/s through the PettingZoo parallel API, greedy episodes/s, MPE2 reference.

Run from the repository root::

    .venv/bin/python benchmarks/env_throughput.py --repeats 5 --steps 20000

Everything is measured in ONE run, so the ratios against MPE2's ``simple_spread`` (3 agents,
discrete random actions; :data:`MPE2_ENV`) are comparable even on a busy machine: each repeat
times MPE2 and then every configuration, and the ratios are medians of the per-repeat ratios;
rates are medians over ``--repeats``. ``--clock cpu`` times with the process's CPU time instead of
the wall clock, which a machine shared with other jobs disturbs much less. Random actions are
drawn up front from a seeded generator (their cost is not timed); finished episodes are reset
inside the timed loop (a loop that does not reset would time no-op steps). Prints a table, the
ratios and pass/fail against the project's speed targets: ≥ 20× MPE2 for N = 1, ≥ 10× for N = 4,
greedy ≥ 500 episodes/s for N = 1. No asserts.

``--markdown FILE`` also writes the table as Markdown (the command, the machine, the date), the
file that README.md's speed block is generated from; ``--readme README.md --from FILE`` puts a
committed file's table into the README between its ``<!-- sweep:speed:begin -->`` and
``<!-- sweep:speed:end -->`` lines (the README block code of :mod:`uavmulti.experiments.readme`)
without measuring anything::

    python benchmarks/env_throughput.py --repeats 5 --steps 20000 --clock cpu \
        --machine "a shared 2-core box" --markdown benchmarks/measured/env_throughput.md
    python benchmarks/env_throughput.py --readme README.md --from benchmarks/measured/env_throughput.md
"""

from __future__ import annotations

import argparse
import datetime
import os
import platform
import shlex
import statistics
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import _timing
import numpy as np

from uavmulti.analysis.evaluation import run_episode
from uavmulti.envs.coverage import CoverageParallelEnv
from uavmulti.experiments.readme import replace_block
from uavmulti.io import atomic_write_text
from uavmulti.policies import make_policy

SCENARIOS = ("paper/large_var_k4", "paper/mobile_k4")
N_VALUES = (1, 4, 16)
TARGET_N1, TARGET_N4, TARGET_GREEDY = 20.0, 10.0, 500.0
#: The MPE2 reference env (``mpe2 >= 1.2`` ships ``simple_spread_v4``; earlier releases had v3,
#: whose default dynamics are the same: v4 adds optional partial observability and changes only
#: whether success on the last cycle counts as termination or truncation).
MPE2_ENV = "simple_spread_v4"
#: The name of README.md's block (``<!-- sweep:speed:begin -->`` .. ``end``).
README_BLOCK = "speed"


#: A clock (a value of :data:`_timing.CLOCKS`).
Clock = Callable[[], float]


def uav_steps_per_s(
    scenario: str, n_uavs: int, steps: int, seed: int = 0, clock: Clock = time.perf_counter
) -> float:
    """Our env's steps/s (:func:`_timing.random_steps_per_s`)."""
    env = CoverageParallelEnv(scenario, n_uavs=n_uavs)
    return _timing.random_steps_per_s(env, steps, seed=seed, clock=clock)


def greedy_episodes_per_s(
    scenario: str, episodes: int, seed: int = 0, clock: Clock = time.perf_counter
) -> float:
    """Greedy episodes/s for one UAV through :func:`uavmulti.analysis.evaluation.run_episode`."""
    env = CoverageParallelEnv(scenario, n_uavs=1)
    pol = make_policy("greedy")
    t0 = clock()
    for i in range(episodes):
        run_episode(env, pol, seed + i)
    return episodes / (clock() - t0)


def mpe2_steps_per_s(steps: int, seed: int = 0, clock: Clock = time.perf_counter) -> float:
    """MPE2 :data:`MPE2_ENV` (3 agents, parallel API), random actions, resets included."""
    from mpe2 import simple_spread_v4

    env = simple_spread_v4.parallel_env(N=3, continuous_actions=False)
    env.reset(seed=seed)  # the spaces are there after a reset
    rate = _timing.random_steps_per_s(env, steps, seed=seed, clock=clock)
    env.close()
    return rate


@dataclass
class Measured:
    """Medians of one run: steps/s and the ratio to MPE2 per (scenario, N), greedy episodes/s
    per scenario, MPE2's steps/s."""

    steps: dict[tuple[str, int], float]
    ratios: dict[tuple[str, int], float]
    greedy: dict[str, float]
    mpe: float


def measure(
    repeats: int,
    steps: int,
    mpe_steps: int,
    greedy_episodes: int,
    clock: Clock = time.perf_counter,
) -> Measured:
    """Each repeat measures everything once, MPE2 first, so that a ratio compares figures taken
    minutes apart at most; medians of the rates and of the per-repeat ratios, all timed with
    ``clock``."""
    configs = [(scn, n) for scn in SCENARIOS for n in N_VALUES]
    mpe_runs: list[float] = []
    step_runs: dict[tuple[str, int], list[float]] = {c: [] for c in configs}
    ratio_runs: dict[tuple[str, int], list[float]] = {c: [] for c in configs}
    greedy_runs: dict[str, list[float]] = {scn: [] for scn in SCENARIOS}
    for _ in range(repeats):
        mpe_r = mpe2_steps_per_s(mpe_steps, clock=clock)
        mpe_runs.append(mpe_r)
        for scn, n in configs:
            rate = uav_steps_per_s(scn, n, steps, clock=clock)
            step_runs[(scn, n)].append(rate)
            ratio_runs[(scn, n)].append(rate / mpe_r)
        for scn in SCENARIOS:
            greedy_runs[scn].append(greedy_episodes_per_s(scn, greedy_episodes, clock=clock))
    med = statistics.median
    return Measured(
        steps={c: med(v) for c, v in step_runs.items()},
        ratios={c: med(v) for c, v in ratio_runs.items()},
        greedy={scn: med(v) for scn, v in greedy_runs.items()},
        mpe=med(mpe_runs),
    )


def table_rows(m: Measured) -> list[tuple[str, str, str, str, str]]:
    """(scenario, what, median, unit, ratio to MPE2) per row, formatted."""
    rows = [
        (scn, f"random, N={n}", f"{rate:,.0f}", "steps/s", f"{m.ratios[(scn, n)]:.1f}x")
        for (scn, n), rate in m.steps.items()
    ]
    rows += [(scn, "greedy, N=1", f"{g:,.0f}", "episodes/s", "") for scn, g in m.greedy.items()]
    rows.append((f"mpe2 {MPE2_ENV}", "random, 3 agents", f"{m.mpe:,.0f}", "steps/s", "1.0x"))
    return rows


def print_table(m: Measured) -> None:
    print(f"| {'scenario':<24} | {'what':<17} | {'median':>10} | {'unit':<10} | {'vs MPE2':>8} |")
    print(f"|{'-' * 26}|{'-' * 19}|{'-' * 12}|{'-' * 12}|{'-' * 10}|")
    for scn, what, rate, unit, ratio in table_rows(m):
        print(f"| {scn:<24} | {what:<17} | {rate:>10} | {unit:<10} | {ratio:>8} |")


def checks(m: Measured) -> list[tuple[str, bool]]:
    """(label with the figure, whether it meets the target) per speed target."""
    out = []
    for scn in SCENARIOS:
        for n, target in ((1, TARGET_N1), (4, TARGET_N4)):
            r = m.ratios[(scn, n)]
            out.append((f"{scn} N={n} >= {target:g}x MPE2: {r:,.1f}x", r >= target))
        g = m.greedy[scn]
        label = f"{scn} greedy N=1 >= {TARGET_GREEDY:g} eps/s: {g:,.1f} eps/s"
        out.append((label, g >= TARGET_GREEDY))
    return out


def markdown(m: Measured, command: str, machine: str, repeats: int, clock: str) -> str:
    """The Markdown table of a run, with the command, the machine and the date."""
    when = datetime.date.today().isoformat()
    libs = f"Python {platform.python_version()}, numpy {np.__version__}, {platform.machine()}"
    timed = "the process's CPU time" if clock == "cpu" else "the wall clock"
    lines = [
        f"Measured {when} on {machine}, {libs}, by `{command}`: medians over {repeats} repeats, "
        f"timed with {timed}. Each ratio is the median of the per-repeat ratios to MPE2's "
        f"`{MPE2_ENV}` (3 agents, random actions) timed in the same repeat, so the ratios carry "
        "over to other machines better than the rates do.",
        "",
        "| scenario | what | median | unit | vs MPE2 |",
        "|---|---|---:|---|---:|",
    ]
    lines += [f"| {' | '.join(row)} |" for row in table_rows(m)]
    lines += [
        "",
        "Targets: " + "; ".join(f"{lab} {'pass' if ok else 'FAIL'}" for lab, ok in checks(m)) + ".",
    ]
    return "\n".join(lines) + "\n"


def readme_block(measured: Path, readme: Path) -> str:
    """README.md's speed block: the committed Markdown file of a run, under a generated line."""
    rel = os.path.relpath(measured.resolve(), readme.resolve().parent)
    command = f"python benchmarks/env_throughput.py --readme {readme.name} --from {rel}"
    head = f"<!-- generated from {rel} by `{command}`; do not edit by hand -->"
    return head + "\n" + measured.read_text(encoding="utf-8").rstrip("\n")


def update_readme(measured: Path, readme: Path) -> bool:
    """Put the block of ``measured`` into ``readme`` (atomically); whether it changed."""
    text = readme.read_text(encoding="utf-8")
    new = replace_block(text, README_BLOCK, readme_block(measured, readme), readme)
    if new != text:
        atomic_write_text(readme, new)
    return new != text


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    _timing.add_timing_arguments(ap, steps=20000, steps_help="env steps per repeat (ours)")
    ap.add_argument(
        "--mpe-steps", type=int, default=None, help="MPE2 steps per repeat (default steps/10)"
    )
    ap.add_argument("--greedy-episodes", type=int, default=200, help="greedy episodes per repeat")
    _timing.add_clock_argument(ap)
    ap.add_argument("--markdown", type=Path, help="also write the table as Markdown to this file")
    ap.add_argument(
        "--machine",
        default=f"a {os.cpu_count()}-core {platform.machine()} machine",
        help="how --markdown describes the machine (e.g. 'a shared 2-core box')",
    )
    ap.add_argument(
        "--readme", type=Path, help="put the table of --from into this README's speed block"
    )
    ap.add_argument("--from", dest="source", type=Path, help="the Markdown file for --readme")
    args = ap.parse_args(argv)
    if (args.readme is None) != (args.source is None):
        ap.error("--readme and --from go together")
    if args.readme is not None:
        try:
            changed = update_readme(args.source, args.readme)
        except (OSError, ValueError) as exc:
            ap.error(str(exc))
        print(f"{args.readme}: speed block {'updated' if changed else 'unchanged'}")
        return
    _timing.require_positive(
        ap, repeats=args.repeats, steps=args.steps, greedy_episodes=args.greedy_episodes
    )
    mpe_steps = args.mpe_steps or max(1000, args.steps // 10)
    print(
        f"{_timing.versions()}; "
        f"repeats {args.repeats}, steps {args.steps}, mpe steps {mpe_steps}, "
        f"greedy episodes {args.greedy_episodes}, clock {args.clock}"
    )
    clock = _timing.CLOCKS[args.clock]
    m = measure(args.repeats, args.steps, mpe_steps, args.greedy_episodes, clock)
    print()
    print_table(m)
    print()
    for label, ok in checks(m):
        print(f"{'PASS' if ok else 'FAIL'}  {label}")
    if args.markdown is not None:
        command = shlex.join(
            ["python", "benchmarks/env_throughput.py", *(sys.argv[1:] if argv is None else argv)]
        )
        atomic_write_text(
            args.markdown, markdown(m, command, args.machine, args.repeats, args.clock)
        )
        print(f"wrote {args.markdown}")


if __name__ == "__main__":
    main()
