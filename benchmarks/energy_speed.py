"""Batteries (``uavs.energy``): the env's speed with them as a ratio to the same world without.

Run from the repository root::

    .venv/bin/python benchmarks/energy_speed.py --repeats 5 --steps 5000 --clock cpu

Two worlds: the paper's 1 km world (``paper/large_var_k4``) with 4 UAVs, and a city
(``city/downtown_5km_k16``: 5 km, 2,000 users, its 16 UAVs). Per world three rows on the same
users: without batteries (the baseline), with a 60 Wh battery (216 kJ, 128 slots of hovering:
no UAV lands within T, so the rows do the same slots and the ratio is the batteries' own
cost: the slot's draw, the battery fraction in the observation), and the same with one
charging point at the centre (100 W). The figure: parallel-API steps/s with random actions
(``radio_speed.py``'s: drawn up front from a seeded generator; finished episodes are reset
inside the timed loop), each repeat timing the baseline and then the rows
(``radio_speed.paired_rates``); a row's ratio is the median of its per-repeat ratios.
``--clock cpu`` times with the process's CPU time (steadier on a shared machine). Prints a
table and pass/fail against the target: batteries cost at most 10 % (every ratio ≥ 0.9). No
asserts.
"""

from __future__ import annotations

import argparse
import platform
import statistics

import numpy as np
import radio_speed

from uavmulti.scenario import Scenario, load_scenario

#: (world, team size K)
WORLDS = (("paper/large_var_k4", 4), ("city/downtown_5km_k16", 16))
TARGET = 0.9


def variants(name: str) -> dict[str, Scenario]:
    """label -> scenario: the world without batteries first, then with them."""
    scn = load_scenario(name)
    centre = scn.area.side / 2
    battery = {"battery_wh": 60.0}
    charging = {**battery, "charging_points": [[centre, centre]], "charge_w": 100.0}
    return {
        "off": scn,
        "energy": scn.replace(uavs__energy=battery, name=f"{name}+energy"),
        "energy+charging": scn.replace(uavs__energy=charging, name=f"{name}+charging"),
    }


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=5, help="timed repeats per figure (median)")
    ap.add_argument("--steps", type=int, default=5000, help="env steps per figure")
    ap.add_argument("--clock", choices=("wall", "cpu"), default="wall", help="as radio_speed.py")
    ap.add_argument("--worlds", default=",".join(w for w, _ in WORLDS), help="worlds to time")
    args = ap.parse_args(argv)
    radio_speed.set_clock(args.clock)
    if args.repeats < 1 or args.steps < 1:
        ap.error("--repeats and --steps must be positive")
    known = dict(WORLDS)
    names = [w for w in args.worlds.split(",") if w]
    bad = [w for w in names if w not in known]
    if bad or not names:
        ap.error(f"--worlds: expected some of {', '.join(known)}, got {args.worlds!r}")
    print(
        f"python {platform.python_version()}, numpy {np.__version__}, {platform.machine()}; "
        f"repeats {args.repeats}, steps {args.steps}, clock {args.clock}"
    )
    med = statistics.median
    print()
    print(f"| {'world':<22} | {'K':>2} | {'batteries':<15} | {'steps/s':>9} | × off |")
    print(f"|{'-' * 24}|{'-' * 4}|{'-' * 17}|{'-' * 11}|{'-' * 7}|")
    worst = float("inf")
    for name in names:
        k = known[name]
        rows = variants(name)
        rates, ratios = radio_speed.paired_rates(
            rows,
            "off",
            lambda scn, k=k: radio_speed.random_steps_per_s(scn, k, args.steps),
            args.repeats,
        )
        for label in rows:
            ratio = med(ratios[label])
            if label != "off":
                worst = min(worst, ratio)
            print(
                f"| {name:<22} | {k:>2} | {label:<15} | {med(rates[label]):>9,.0f} | "
                f"{ratio:4.2f}x |"
            )
    print()
    verdict = "PASS" if worst >= TARGET else "FAIL"
    print(f"{verdict}  energy >= {TARGET:g}x off (random actions): worst {worst:.2f}x")


if __name__ == "__main__":
    main()
