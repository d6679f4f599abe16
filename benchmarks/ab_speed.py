"""The env's speed with this tree's code against another tree's, both loaded in one process.

Run from the repository root (``BASE``: a checkout of the code to compare with, e.g. a
``git worktree add /tmp/base main``)::

    .venv/bin/python benchmarks/ab_speed.py --base /tmp/base --repeats 7 --clock cpu

The other tree's package is imported under the name ``uavmulti_base`` beside this tree's
``uavmulti`` (its modules import each other relatively, so the two never mix; only the policies
``greedy`` and ``random`` actions are used, which both packages import eagerly). The rows are
those of ``env_throughput.py`` (random-action steps/s through the parallel API on
``paper/large_var_k4`` and ``paper/mobile_k4`` for N = 1, 4, 16; greedy episodes/s for N = 1)
and of ``radio_speed.py`` (every bundled ``radio/`` scenario, N = 1 and 4, and greedy). Each
repeat times every row with both codes back to back, in alternating order (base first on even
repeats, this tree first on odd ones), so slow drift on a shared machine falls on both; a row's
ratio is the median of its per-repeat ratios (this tree / base), rates are medians. Prints a
table and pass/fail against ``--tolerance`` (default: every ratio ≥ 0.95). No asserts.
"""

from __future__ import annotations

import argparse
import importlib.util
import statistics
import sys
from collections.abc import Callable
from pathlib import Path
from types import ModuleType
from typing import Any

import _timing  # the arguments and the random-action timing loop (this folder)
import env_throughput

import uavmulti
import uavmulti.analysis.evaluation
import uavmulti.envs.coverage
import uavmulti.policies

ENV_ROWS = tuple((scn, n) for scn in env_throughput.SCENARIOS for n in env_throughput.N_VALUES)
RADIO_SCENARIOS = (
    "radio/urban_h100",
    "radio/urban_levels",
    "radio/urban_capacity",
    "radio/urban_los_random",
    "radio/urban_waypoint",
    "radio/urban_gauss_markov",
)
GREEDY_SCENARIOS = (*env_throughput.SCENARIOS, *RADIO_SCENARIOS)


def load_base(tree: Path, name: str = "uavmulti_base") -> ModuleType:
    """The package ``tree/uavmulti`` imported as ``name`` (with its subpackages used here)."""
    init = tree / "uavmulti" / "__init__.py"
    if not init.is_file():
        sys.exit(f"ab_speed: error: --base: {init} does not exist")
    spec = importlib.util.spec_from_file_location(
        name, init, submodule_search_locations=[str(init.parent)]
    )
    assert spec is not None and spec.loader is not None
    pkg = importlib.util.module_from_spec(spec)
    sys.modules[name] = pkg
    spec.loader.exec_module(pkg)
    for sub in ("envs.coverage", "analysis.evaluation", "policies"):
        importlib.import_module(f"{name}.{sub}")
    return pkg


def random_rate(pkg: Any, scn: str, n_uavs: int, steps: int, clock: Callable[[], float]) -> float:
    """Random-action steps/s (:func:`_timing.random_steps_per_s`) with ``pkg``'s env."""
    env = pkg.envs.coverage.CoverageParallelEnv(scn, n_uavs=n_uavs)
    return _timing.random_steps_per_s(env, steps, clock=clock)


def greedy_rate(pkg: Any, scn: str, episodes: int, clock: Callable[[], float]) -> float:
    """Greedy episodes/s with one UAV through ``pkg``'s ``run_episode``."""
    env = pkg.envs.coverage.CoverageParallelEnv(scn, n_uavs=1)
    pol = pkg.policies.make_policy("greedy")
    t0 = clock()
    for i in range(episodes):
        pkg.analysis.evaluation.run_episode(env, pol, i)
    return episodes / (clock() - t0)


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--base", required=True, help="the other tree (its uavmulti/ is loaded)")
    _timing.add_timing_arguments(
        ap,
        steps=5000,
        steps_help="env steps per random-action figure",
        repeats=7,
        repeats_help="timed repeats per row (median)",
    )
    ap.add_argument("--greedy-episodes", type=int, default=20, help="greedy episodes per figure")
    _timing.add_clock_argument(ap, default="cpu")
    ap.add_argument("--tolerance", type=float, default=0.95, help="lowest ratio that passes")
    ap.add_argument("--only", default="", help="run the rows whose label contains this text")
    args = ap.parse_args(argv)
    _timing.require_positive(
        ap, repeats=args.repeats, steps=args.steps, greedy_episodes=args.greedy_episodes
    )
    clock = _timing.CLOCKS[args.clock]
    base = load_base(Path(args.base).resolve())
    pkgs = {"base": base, "this": uavmulti}
    rows: list[tuple[str, Any]] = []
    for scn, n in ENV_ROWS:
        rows.append(
            (f"{scn} random N={n}", lambda p, s=scn, k=n: random_rate(p, s, k, args.steps, clock))
        )
    for scn in RADIO_SCENARIOS:
        for n in (1, 4):
            rows.append(
                (
                    f"{scn} random N={n}",
                    lambda p, s=scn, k=n: random_rate(p, s, k, args.steps, clock),
                )
            )
    for scn in GREEDY_SCENARIOS:
        rows.append(
            (
                f"{scn} greedy N=1",
                lambda p, s=scn: greedy_rate(p, s, args.greedy_episodes, clock),
            )
        )
    rows = [r for r in rows if args.only in r[0]]
    print(
        f"{_timing.versions()}; "
        f"base {base.__file__}, this {uavmulti.__file__}; repeats {args.repeats}, "
        f"steps {args.steps}, greedy episodes {args.greedy_episodes}, clock {args.clock}"
    )
    rates: dict[tuple[str, str], list[float]] = {(r, w): [] for r, _ in rows for w in pkgs}
    ratios: dict[str, list[float]] = {r: [] for r, _ in rows}
    for rep in range(args.repeats):
        order = ("base", "this") if rep % 2 == 0 else ("this", "base")
        for label, measure in rows:
            got = {w: measure(pkgs[w]) for w in order}
            for w, v in got.items():
                rates[(label, w)].append(v)
            ratios[label].append(got["this"] / got["base"])
    med = statistics.median
    print()
    print(f"| {'row':<36} | {'base /s':>9} | {'this /s':>9} | this / base |")
    print(f"|{'-' * 38}|{'-' * 11}|{'-' * 11}|{'-' * 13}|")
    for label, _ in rows:
        print(
            f"| {label:<36} | {med(rates[(label, 'base')]):>9,.0f} | "
            f"{med(rates[(label, 'this')]):>9,.0f} | {med(ratios[label]):10.3f}x |"
        )
    print()
    worst = min(((med(v), r) for r, v in ratios.items()), default=(float("nan"), "none"))
    verdict = "PASS" if worst[0] >= args.tolerance else "FAIL"
    print(f"{verdict}  every row >= {args.tolerance:g}x base: worst {worst[0]:.3f}x ({worst[1]})")


if __name__ == "__main__":
    main()
