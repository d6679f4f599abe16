"""Radio and motion models: the env's speed with each model as a ratio to the disk model.

Run from the repository root::

    .venv/bin/python benchmarks/radio_speed.py --repeats 5 --steps 5000 --greedy-episodes 40

Every model runs on the paper's users (``paper/large_var_k4``: the same four clusters, the same
100 users per episode): the disk baseline is that scenario, each other row a bundled
``radio/`` scenario (the air-to-ground channel at one altitude, three altitudes, a capacity,
a LoS draw per user and slot, random-waypoint and Gauss–Markov users), and one more row the
same users with the paper's cluster drift on the disk model (how much today's mobility costs,
for comparison). Two figures per row: parallel-API steps/s with random actions (drawn up front
from a seeded generator over the row's own action count; finished episodes are reset inside
the timed loop, so the reset's draws, the users' tracks included, are timed), for each team
size of ``--ns``; and greedy episodes/s with one UAV (``run_episode``). Each repeat times the
disk baseline and then every row, and a row's ratio is the median of its per-repeat ratios to
that repeat's baseline, so the ratios are comparable on a busy machine; rates are medians over
``--repeats``. ``--clock cpu`` times with the process's CPU time (steadier on a shared machine).
Prints a table and pass/fail against the target: every model ≥ 0.5× the disk model. No asserts.
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import time
from collections.abc import Callable, Mapping
from typing import Any

import _timing

from uavmulti.analysis.evaluation import run_episode
from uavmulti.envs.coverage import CoverageParallelEnv
from uavmulti.policies import make_policy
from uavmulti.scenario import Scenario, load_scenario

BASELINE = "paper/large_var_k4"
#: label -> bundled scenario (or ``None``: the baseline with the paper's cluster drift).
MODELS: dict[str, str | None] = {
    "a2g h=100": "radio/urban_h100",
    "a2g 3 levels": "radio/urban_levels",
    "a2g capacity": "radio/urban_capacity",
    "a2g los random": "radio/urban_los_random",
    "random waypoint": "radio/urban_waypoint",
    "gauss-markov": "radio/urban_gauss_markov",
    "drift (disk)": None,
}
TARGET = 0.5
#: A clock (a value of :data:`_timing.CLOCKS`).
Clock = Callable[[], float]


def scenario_of(name: str | None) -> Scenario:
    base = load_scenario(BASELINE)
    if name is None:
        drift = {"speed": 1.0, "direction": math.pi / 4}
        return base.replace(users__mobility=drift, name="bench/large_var_k4_drift")
    scn = load_scenario(name)
    if scn.users.clusters != base.users.clusters or scn.users.count != base.users.count:
        sys.exit(f"radio_speed: {name} does not have the users of {BASELINE}")
    return scn


def random_steps_per_s(
    scn: Scenario, n_uavs: int, steps: int, seed: int = 0, clock: Clock = time.perf_counter
) -> float:
    """Parallel-API steps/s with pre-drawn random actions over the scenario's own action count,
    resets included in the time (:func:`_timing.random_steps_per_s`)."""
    env = CoverageParallelEnv(scn, n_uavs=n_uavs)
    return _timing.random_steps_per_s(env, steps, seed=seed, clock=clock)


def measure_ratios(
    rows: Mapping[str, tuple[Scenario, str, int]],
    repeats: int,
    steps: int,
    clock: Clock = time.perf_counter,
) -> dict[str, tuple[float, float]]:
    """label -> (median steps/s, median ratio to its baseline) for rows ``label -> (scenario,
    baseline label, team size)``; a baseline is its own row (ratio 1). The rows of one baseline
    are timed by :func:`paired_rates` (its baseline first in each repeat, so a ratio compares
    figures taken close together); rates and ratios are medians over the repeats."""

    def measure(row: tuple[Scenario, str, int]) -> float:
        return random_steps_per_s(row[0], row[2], steps, clock=clock)

    out: dict[str, tuple[float, float]] = {}
    for of in dict.fromkeys(of for _, of, _ in rows.values()):
        group = {label: row for label, row in rows.items() if row[1] == of}
        rates, ratios = paired_rates(group, of, measure, repeats)
        med = statistics.median
        out.update({r: (med(rates[r]), med(ratios[r])) for r in group})
    return {r: out[r] for r in rows}


def paired_rates(
    rows: Mapping[str, Any], base: str, measure: Callable[[Any], float], repeats: int
) -> tuple[dict[str, list[float]], dict[str, list[float]]]:
    """Per row, its rate and its ratio to the baseline row ``base`` in each of ``repeats``
    repeats: each repeat measures the baseline first, then every other row, so a ratio compares
    figures taken close together (comparable on a busy machine)."""
    rates: dict[str, list[float]] = {r: [] for r in rows}
    ratios: dict[str, list[float]] = {r: [] for r in rows}
    for _ in range(repeats):
        b = measure(rows[base])
        for label, row in rows.items():
            rate = b if label == base else measure(row)
            rates[label].append(rate)
            ratios[label].append(rate / b)
    return rates, ratios


def greedy_episodes_per_s(
    scn: Scenario, episodes: int, seed: int = 0, clock: Clock = time.perf_counter
) -> float:
    """Greedy episodes/s with one UAV."""
    env = CoverageParallelEnv(scn, n_uavs=1)
    pol = make_policy("greedy")
    t0 = clock()
    for i in range(episodes):
        run_episode(env, pol, seed + i)
    return episodes / (clock() - t0)


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    _timing.add_timing_arguments(ap, steps=5000, steps_help="env steps per random-action figure")
    ap.add_argument("--greedy-episodes", type=int, default=40, help="greedy episodes per figure")
    ap.add_argument("--ns", default="1,4", help="team sizes of the random-action figures")
    _timing.add_clock_argument(ap)
    args = ap.parse_args(argv)
    clock = _timing.CLOCKS[args.clock]
    try:
        ns = [int(n) for n in args.ns.split(",")]
    except ValueError:
        ap.error(f"--ns: expected team sizes such as 1,4, got {args.ns!r}")
    _timing.require_positive(
        ap,
        repeats=args.repeats,
        steps=args.steps,
        greedy_episodes=args.greedy_episodes,
        ns=min(ns),
    )

    print(
        f"{_timing.versions()}; "
        f"repeats {args.repeats}, steps {args.steps}, greedy episodes {args.greedy_episodes}, "
        f"clock {args.clock}; users of {BASELINE}"
    )
    rows: dict[str, Scenario] = {"disk": scenario_of(BASELINE)}
    rows.update({label: scenario_of(name) for label, name in MODELS.items()})
    what = [f"random, N={n}" for n in ns] + ["greedy, N=1"]
    rates: dict[tuple[str, str], list[float]] = {(r, w): [] for r in rows for w in what}
    ratios: dict[tuple[str, str], list[float]] = {(r, w): [] for r in rows for w in what}

    def measure(scn: Scenario, w: str) -> float:
        if w.startswith("random"):
            return random_steps_per_s(scn, int(w.split("=")[1]), args.steps, clock=clock)
        return greedy_episodes_per_s(scn, args.greedy_episodes, clock=clock)

    for _ in range(args.repeats):
        for w in what:
            got, rel = paired_rates(rows, "disk", lambda scn, w=w: measure(scn, w), 1)
            for label in rows:
                rates[(label, w)] += got[label]
                ratios[(label, w)] += rel[label]

    med = statistics.median
    print()
    print(
        f"| {'model':<16} | {'scenario':<26} | {'what':<12} | {'median':>9} | {'unit':<10} | × disk |"
    )
    print(f"|{'-' * 18}|{'-' * 28}|{'-' * 14}|{'-' * 11}|{'-' * 12}|{'-' * 8}|")
    for label, scn in rows.items():
        for w in what:
            unit = "episodes/s" if w.startswith("greedy") else "steps/s"
            print(
                f"| {label:<16} | {scn.name:<26} | {w:<12} | {med(rates[(label, w)]):>9,.0f} | "
                f"{unit:<10} | {med(ratios[(label, w)]):5.2f}x |"
            )
    print()
    for label in rows:
        if label == "disk":
            continue
        worst = min(med(ratios[(label, w)]) for w in what)
        verdict = "PASS" if worst >= TARGET else "FAIL"
        print(f"{verdict}  {label} >= {TARGET:g}x disk: worst {worst:.2f}x")


if __name__ == "__main__":
    main()
