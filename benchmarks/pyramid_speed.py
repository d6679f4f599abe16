"""Cost of the ``demand_pyramid`` observation on a city world, beside ``demand`` on a paper world.

Run from the repository root::

    .venv/bin/python benchmarks/pyramid_speed.py --repeats 5 --steps 5000 --clock cpu

Env steps/s through the PettingZoo parallel API with random actions (resets included), as
:func:`obs_speed.steps_per_s` times them, for each (scenario, mode) of :data:`CASES`; each
repeat times every case back to back, the mode's ``paper`` twin on the same scenario first, and
the table gives medians over ``--repeats`` of the rates and of the time ratios to ``paper``. The
target is :data:`TARGET` env steps/s for ``demand_pyramid`` on the 16-UAV city world (a PASS/FAIL
line). No asserts.
"""

from __future__ import annotations

import argparse
import statistics

import _timing
import obs_speed

#: (scenario, mode) pairs timed, each after ``paper`` on the same scenario.
CASES = (("city/downtown_5km_k16", "demand_pyramid"), ("paper/large_var_k4", "demand"))
#: Env steps/s that ``demand_pyramid`` should reach on the first case's world.
TARGET = 2000.0


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    _timing.add_timing_arguments(ap, steps=5000, steps_help="env steps per case and repeat")
    _timing.add_clock_argument(ap)
    args = ap.parse_args(argv)
    _timing.require_positive(ap, repeats=args.repeats, steps=args.steps)
    clock = _timing.CLOCKS[args.clock]
    print(f"{_timing.versions()}; repeats {args.repeats}, steps {args.steps}, clock {args.clock}")
    rates: dict[tuple[str, str], list[float]] = {}
    ratios: dict[tuple[str, str], list[float]] = {}
    for _ in range(args.repeats):
        for scn, mode in CASES:
            paper = obs_speed.steps_per_s(scn, "paper", args.steps, clock=clock)
            rate = obs_speed.steps_per_s(scn, mode, args.steps, clock=clock)
            rates.setdefault((scn, "paper"), []).append(paper)
            rates.setdefault((scn, mode), []).append(rate)
            ratios.setdefault((scn, mode), []).append(paper / rate)
    med = statistics.median
    print()
    print(f"| {'scenario':<22} | {'mode':<14} | {'steps/s':>9} | {'× paper time':>12} |")
    print(f"|{'-' * 24}|{'-' * 16}|{'-' * 11}|{'-' * 14}|")
    for scn, mode in CASES:
        for m in ("paper", mode):
            ratio = f"{med(ratios[(scn, m)]):.2f}x" if m != "paper" else "1.00x"
            print(f"| {scn:<22} | {m:<14} | {med(rates[(scn, m)]):>9,.0f} | {ratio:>12} |")
    scn, mode = CASES[0]
    rate = med(rates[(scn, mode)])
    verdict = "PASS" if rate >= TARGET else "FAIL"
    print(f"\n{verdict}  {scn}: {mode} at {rate:,.0f} env steps/s (target {TARGET:,.0f})")


if __name__ == "__main__":
    main()
