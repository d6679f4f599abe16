"""Buildings: the env's speed with ``area.buildings`` as a ratio to the same world without them.

Run from the repository root::

    .venv/bin/python benchmarks/buildings_speed.py --repeats 5 --steps 5000

Rows: ``radio/buildings_k4_urban`` (the paper's users among the 111 buildings of
``maps/downtown_1km``) against ``radio/urban_h100`` (the same users, channel, threshold and
altitude, the LoS probability's mean loss), with 1 and 4 UAVs; and ``city/buildings_3km_k12``
(452 buildings, 800 users, 12 UAVs) against ``city/a2g_3km_k12``. The figure: parallel-API
steps/s with random actions, resets (and so the ray casting of every episode's coverage tables)
inside the timed loop (:mod:`radio_speed`). Prints a table and pass/fail against the target:
buildings ≥ 0.3× the ``a2g`` model on the paper world. No asserts.
"""

from __future__ import annotations

import argparse
import platform

import numpy as np
import radio_speed

from uavmulti.scenario import load_scenario

TARGET = 0.3
#: label -> (scenario, baseline label, team size)
ROWS = {
    "a2g K=1": ("radio/urban_h100", "a2g K=1", 1),
    "buildings K=1": ("radio/buildings_k4_urban", "a2g K=1", 1),
    "a2g K=4": ("radio/urban_h100", "a2g K=4", 4),
    "buildings K=4": ("radio/buildings_k4_urban", "a2g K=4", 4),
    "city a2g K=12": ("city/a2g_3km_k12", "city a2g K=12", 12),
    "city buildings K=12": ("city/buildings_3km_k12", "city a2g K=12", 12),
}


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    radio_speed.add_options(ap)
    ap.add_argument("--no-city", action="store_true", help="leave out the 3 km city rows")
    args = ap.parse_args(argv)
    radio_speed.use_clock(ap, args)
    rows = {
        label: (load_scenario(name), of, k)
        for label, (name, of, k) in ROWS.items()
        if not (args.no_city and label.startswith("city"))
    }
    print(
        f"python {platform.python_version()}, numpy {np.__version__}, {platform.machine()}; "
        f"repeats {args.repeats}, steps {args.steps}, clock {args.clock}"
    )
    out = radio_speed.measure_ratios(rows, args.repeats, args.steps)
    print()
    print(f"| {'row':<20} | {'scenario':<24} | {'steps/s':>9} |  × a2g |")
    print(f"|{'-' * 22}|{'-' * 26}|{'-' * 11}|{'-' * 8}|")
    for label, (scn, _, _) in rows.items():
        rate, ratio = out[label]
        print(f"| {label:<20} | {scn.name:<24} | {rate:>9,.0f} | {ratio:5.2f}x |")
    print()
    worst = min(out[r][1] for r in rows if r.startswith("buildings"))
    verdict = "PASS" if worst >= TARGET else "FAIL"
    print(
        f"{verdict}  buildings >= {TARGET:g}x a2g (paper world, random actions): worst {worst:.2f}x"
    )


if __name__ == "__main__":
    main()
