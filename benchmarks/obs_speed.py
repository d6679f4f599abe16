"""Observation cost: env steps/s per observation mode, and each mode's ratio to ``paper``.

Run from the repository root::

    .venv/bin/python benchmarks/obs_speed.py --repeats 5 --steps 20000 --clock cpu

For each scenario (:data:`SCENARIOS`, the scenario's own team size) and each observation mode
(:data:`MODES`), the PettingZoo parallel env is stepped with random actions (drawn up front from
a seeded generator, not timed); finished episodes are reset inside the timed loop, so the rate
includes the modes' per-episode work. Every repeat times every mode of a scenario back to back,
``paper`` first, and the ratio ``time per step of the mode / time per step of paper`` is taken
within the repeat; the table gives medians over ``--repeats`` of the rates and of those ratios.
The project's target for the informed ``demand`` mode is a ratio of at most
:data:`TARGET_DEMAND` (PASS/FAIL lines at the end). No asserts.
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable

import _timing

from uavmulti.envs.coverage import CoverageParallelEnv

SCENARIOS = ("paper/large_var_k4", "paper/mobile_k4", "multi/k8_four_uavs")
MODES = ("paper", "team", "map", "demand")
#: The demand observation may cost at most this many times the paper observation per env step.
TARGET_DEMAND = 3.0


def steps_per_s(
    scenario: str,
    mode: str,
    steps: int,
    seed: int = 0,
    clock: Callable[[], float] = time.perf_counter,
) -> float:
    """Parallel-API steps/s of ``scenario`` with observation ``mode``, random actions, resets
    included (:func:`_timing.random_steps_per_s`)."""
    env = CoverageParallelEnv(scenario, obs=mode)
    rate = _timing.random_steps_per_s(env, steps, seed=seed, clock=clock)
    env.close()
    return rate


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    _timing.add_timing_arguments(ap, steps=20000, steps_help="env steps per mode and repeat")
    ap.add_argument("--scenarios", nargs="+", default=list(SCENARIOS), help="bundled names")
    _timing.add_clock_argument(ap)
    args = ap.parse_args(argv)
    _timing.require_positive(ap, repeats=args.repeats, steps=args.steps)
    clock = _timing.CLOCKS[args.clock]
    print(f"{_timing.versions()}; repeats {args.repeats}, steps {args.steps}, clock {args.clock}")
    rates: dict[tuple[str, str], list[float]] = {}
    ratios: dict[tuple[str, str], list[float]] = {}
    for _ in range(args.repeats):
        for scn in args.scenarios:
            paper = None
            for mode in MODES:
                r = steps_per_s(scn, mode, args.steps, clock=clock)
                paper = r if mode == "paper" else paper
                rates.setdefault((scn, mode), []).append(r)
                ratios.setdefault((scn, mode), []).append(paper / r)  # time ratio
    med = statistics.median
    print()
    print(f"| {'scenario':<20} | {'K':>2} | {'mode':<7} | {'steps/s':>9} | {'× paper time':>12} |")
    print(f"|{'-' * 22}|{'-' * 4}|{'-' * 9}|{'-' * 11}|{'-' * 14}|")
    for scn in args.scenarios:
        k = CoverageParallelEnv(scn).n_uavs
        for mode in MODES:
            rate, ratio = med(rates[(scn, mode)]), med(ratios[(scn, mode)])
            print(f"| {scn:<20} | {k:>2} | {mode:<7} | {rate:>9,.0f} | {ratio:>11.2f}x |")
    print()
    for scn in args.scenarios:
        ratio = med(ratios[(scn, "demand")])
        verdict = "PASS" if ratio <= TARGET_DEMAND else "FAIL"
        print(f"{verdict}  {scn}: demand step <= {TARGET_DEMAND:g}x paper step: {ratio:.2f}x")


if __name__ == "__main__":
    main()
