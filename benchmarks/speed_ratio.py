"""Shared parts of the env-speed ratio benchmarks: the options, the clock and the repeat loop.

A row's figure is parallel-API steps/s with random actions (:func:`radio_speed.random_steps_per_s`:
actions drawn up front from a seeded generator, finished episodes reset inside the timed loop).
Each repeat times a row's baseline and then the row, and a row's ratio is the median of its
per-repeat ratios, so ratios stay comparable on a busy machine; rates are medians over repeats.
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Mapping

import radio_speed

from uavmulti.scenario import Scenario

__all__ = ["add_options", "measure_ratios", "use_clock"]


def add_options(ap: argparse.ArgumentParser, steps: int = 5000, repeats: int = 5) -> None:
    """``--repeats``, ``--steps`` and ``--clock`` (wall or cpu)."""
    ap.add_argument(
        "--repeats", type=int, default=repeats, help="timed repeats per figure (median)"
    )
    ap.add_argument("--steps", type=int, default=steps, help="env steps per figure")
    ap.add_argument(
        "--clock",
        choices=("wall", "cpu"),
        default="wall",
        help="wall: perf_counter; cpu: process_time (steadier on a busy machine)",
    )


def use_clock(ap: argparse.ArgumentParser, args: argparse.Namespace) -> None:
    """Check ``--repeats`` and ``--steps``, and time with the clock of ``--clock``."""
    if args.repeats < 1 or args.steps < 1:
        ap.error("--repeats and --steps must be positive")
    radio_speed.CLOCK = time.perf_counter if args.clock == "wall" else time.process_time


def measure_ratios(
    rows: Mapping[str, tuple[Scenario, str, int]], repeats: int, steps: int
) -> dict[str, tuple[float, float]]:
    """label -> (median steps/s, median ratio to its baseline) for rows ``label -> (scenario,
    baseline label, team size)``; a baseline is its own row (ratio 1)."""
    rates: dict[str, list[float]] = {r: [] for r in rows}
    ratios: dict[str, list[float]] = {r: [] for r in rows}
    for _ in range(repeats):
        base: dict[str, float] = {}
        for label, (scn, of, k) in rows.items():
            if of not in base:
                base[of] = radio_speed.random_steps_per_s(rows[of][0], rows[of][2], steps)
            rate = base[of] if label == of else radio_speed.random_steps_per_s(scn, k, steps)
            rates[label].append(rate)
            ratios[label].append(rate / base[of])
    med = statistics.median
    return {r: (med(rates[r]), med(ratios[r])) for r in rows}
