"""SINR coverage: the env's speed with ``coverage.model: sinr`` as a ratio to the disk model.

Run from the repository root::

    .venv/bin/python benchmarks/sinr_speed.py --repeats 5 --steps 5000

The world is ``radio/sinr_k4_urban`` (4 UAVs, 100 users, T = 20). The rows: that scenario
(``sinr``, reuse 1), the same with ``reuse: 4`` (no interference at all, the same work), the
interference-free ``a2g`` channel with the same threshold (the SNR disk the SINR rule
prefilters with), and the disk model with that disk's radius (the baseline): the same users, the
same coverage disks, only the rule differs. The figure: parallel-API steps/s with random actions
(``radio_speed.py``'s: drawn up front from a seeded generator; finished episodes are reset
inside the timed loop).
Each repeat times the baseline and then every row; a row's ratio is the median of its
per-repeat ratios. ``--clock cpu`` times with the process's CPU time (steadier on a shared
machine). Prints a table and pass/fail against the target: sinr ≥ 0.3× the disk model. No asserts.
"""

from __future__ import annotations

import argparse
import platform
import statistics
from typing import Any

import numpy as np
import radio_speed

from uavmulti.scenario import Scenario, load_scenario

WORLD = "radio/sinr_k4_urban"
TARGET = 0.3


def variants() -> dict[str, Scenario]:
    """label -> scenario: the baseline disk first."""
    scn = load_scenario(WORLD)
    data: dict[str, Any] = scn.model_dump()
    cov = data["coverage"]
    a2g = {k: cov[k] for k in ("environment", "frequency_hz")}
    a2g.update(model="a2g", max_path_loss_db=scn.coverage.threshold_db)
    disk = {**data, "coverage": {}, "uavs": {**data["uavs"], "coverage_radius": scn.radii[0]}}
    return {
        "disk": Scenario.model_validate({**disk, "name": "bench/sinr_disk"}),
        "a2g (SNR disk)": Scenario.model_validate({**data, "coverage": a2g, "name": "bench/a2g"}),
        "sinr reuse 1": scn,
        "sinr reuse 4": scn.replace(coverage__reuse=4, name="bench/sinr_reuse4"),
    }


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=5, help="timed repeats per figure (median)")
    ap.add_argument("--steps", type=int, default=5000, help="env steps per figure")
    ap.add_argument("--clock", choices=("wall", "cpu"), default="wall", help="as radio_speed.py")
    args = ap.parse_args(argv)
    radio_speed.set_clock(args.clock)
    if args.repeats < 1 or args.steps < 1:
        ap.error("--repeats and --steps must be positive")
    steps_per_s = radio_speed.random_steps_per_s
    print(
        f"python {platform.python_version()}, numpy {np.__version__}, {platform.machine()}; "
        f"repeats {args.repeats}, steps {args.steps}, clock {args.clock}; world {WORLD}"
    )
    rows = variants()
    rates, ratios = radio_speed.paired_rates(
        rows, "disk", lambda scn: steps_per_s(scn, 4, args.steps), args.repeats
    )
    med = statistics.median
    print()
    print(f"| {'model':<16} | {'scenario':<22} | {'steps/s':>9} | × disk |")
    print(f"|{'-' * 18}|{'-' * 24}|{'-' * 11}|{'-' * 8}|")
    for label, scn in rows.items():
        print(
            f"| {label:<16} | {scn.name:<22} | {med(rates[label]):>9,.0f} | "
            f"{med(ratios[label]):5.2f}x |"
        )
    print()
    worst = min(med(ratios[r]) for r in rows if r.startswith("sinr"))
    verdict = "PASS" if worst >= TARGET else "FAIL"
    print(f"{verdict}  sinr >= {TARGET:g}x disk (4 UAVs, random actions): worst {worst:.2f}x")


if __name__ == "__main__":
    main()
