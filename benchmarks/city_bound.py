"""The oracle's proven bound on the city worlds: the arrival LP against reachability, per episode.

Run from the repository root (a few minutes; the box is shared)::

    .venv/bin/python benchmarks/city_bound.py --episodes 2

For each world and seed it prints a Markdown row: the ``coordinated`` policy's users, the
oracle's plan (seeded by that policy's rollout at this scale), the reachability bound, the
oracle's proven bound and which bound proved it, the gaps relative to the plan and to
``coordinated``, the oracle's seconds per episode (plan and bound: wall clock and CPU), the
arrival LP's bound run alone as the oracle runs it at scale (column generation where coverage
is static, else the dual function's subgradient steps), as the oracle runs it: its seconds
and value, and the 300 subgradient steps' own with no known bound to give up at (the oracle's
bound before column generation). No asserts; times depend on the machine and its load.
"""

from __future__ import annotations

import argparse
import time

from uavmulti.envs.coverage import CoverageParallelEnv
from uavmulti.oracle import build_instance, plan_value, trivial_bound
from uavmulti.oracle.colgen import colgen_bound
from uavmulti.oracle.lp_bound import lagrangian_bound
from uavmulti.policies.oracle import OraclePolicy, coordinated_rollout
from uavmulti.scenario import load_scenario

WORLDS = ("city/downtown_5km_k16", "city/spread_5km_k16_short", "city/corners_4km_k8")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=2)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("worlds", nargs="*", default=list(WORLDS))
    args = ap.parse_args()
    print(
        "| world | seed | coordinated | oracle plan | reachability | bound (by) "
        "| (bound − plan) / plan | (bound − coord.) / coord. | oracle s (wall / CPU) "
        "| LP alone s (wall / CPU) | LP alone | subgradient s (CPU) | subgradient |"
    )
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for name in args.worlds:
        env = CoverageParallelEnv(load_scenario(name))
        for seed in range(args.seed, args.seed + args.episodes):
            env.reset(seed=seed)
            inst = build_instance(env)
            coord = plan_value(inst, coordinated_rollout(env, seed))[0]
            oracle = OraclePolicy(delay_time_limit=0.0)
            w0, c0 = time.perf_counter(), time.process_time()
            oracle.reset(env, seed)
            wall, cpu = time.perf_counter() - w0, time.process_time() - c0
            sol = oracle.solution
            assert sol is not None
            c1 = time.process_time()
            low = sol.distinct_users
            lp = (
                colgen_bound(inst, lower=low, upper=trivial_bound(inst))
                if not inst.moving
                else lagrangian_bound(inst, lower=low)
            )
            lp_cpu = time.process_time() - c1
            c2 = time.process_time()
            sub = lagrangian_bound(inst, lower=low)
            sub_cpu = time.process_time() - c2
            ub, by = sol.upper_bound, sol.method.split("/")[-1]
            plan = sol.distinct_users
            print(
                f"| {name} | {seed} | {coord} | {plan} | {trivial_bound(inst)} | {ub} ({by}) "
                f"| {(ub - plan) / plan:.1%} | {(ub - coord) / coord:.1%} "
                f"| {wall:.1f} / {cpu:.1f} | {lp.seconds:.1f} / {lp_cpu:.1f} | {lp.bound} "
                f"| {sub_cpu:.1f} | {sub.bound} |",
                flush=True,
            )


if __name__ == "__main__":
    main()
