"""Env steps/s per observation mode for N ∈ {1, 4, 16} UAVs, and multi-UAV training steps/s.

Each figure is the median of ``--repeats`` timed runs of ``--steps`` parallel-API steps with
random actions (drawn beforehand from one seeded generator), finished episodes reset inside the
timed loop. Modes are printed as ratios against the ``paper`` mode measured in the same run, at
the same N. ``--train`` also times SB3 DQN training steps/s for N = 4 with ``obs=team`` and the multi-UAV
settings (:func:`uavmulti.rl.config.multi_uav_defaults`; no probes, no evaluation, no checkpoints).

    python benchmarks/multi_speed.py                    # env steps/s table
    python benchmarks/multi_speed.py --train            # + training steps/s, N = 4
"""

from __future__ import annotations

import argparse
import statistics
import time

import _timing

from uavmulti import parallel_env

MODES: list[tuple[str, dict]] = [
    ("paper", {"obs": "paper"}),
    ("team", {"obs": "team"}),
    ("map", {"obs": "map"}),
    ("map+prior", {"obs": "map", "hotspot_prior": True}),
]


def env_steps_per_s(
    scenario: str, n_uavs: int, overrides: dict, steps: int, seed: int = 0
) -> float:
    """Parallel-API steps per second (one step moves all N UAVs), resets included
    (:func:`_timing.random_steps_per_s`, wall clock)."""
    env = parallel_env(scenario, n_uavs=n_uavs, **overrides)
    return _timing.random_steps_per_s(env, steps, seed=seed)


def train_steps_per_s(scenario: str, n_uavs: int, obs: str, episodes: int) -> tuple[float, float]:
    """(UAV transitions/s, wall s) of a short DQN training run (:func:`uavmulti.rl.train.train`),
    learning starts included (SB3's default preset: 1000 transitions)."""
    import tempfile

    from uavmulti.rl.config import multi_uav_defaults, preset
    from uavmulti.rl.train import train

    slots = parallel_env(scenario, n_uavs=n_uavs).slots
    with tempfile.TemporaryDirectory() as tmp:
        cfg = preset(
            "default",
            scenario=scenario,
            n_uavs=n_uavs,
            obs=obs,
            net="mlp",
            episodes=episodes,
            seed=0,
            out=tmp,
            eval_episodes=0,
            eval_every=0,
            checkpoint_every=0,
            progress=False,
            tensorboard=False,
            **multi_uav_defaults("default"),
        )
        t0 = time.perf_counter()
        train(cfg)
        wall = time.perf_counter() - t0
    return episodes * slots * n_uavs / wall, wall


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="multi/k8_four_uavs")
    ap.add_argument("--ns", default="1,4,16", help="comma-separated UAV counts")
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--train", action="store_true", help="also time DQN training for N = 4")
    ap.add_argument("--train-episodes", type=int, default=100)
    _timing.add_threads_argument(ap)
    args = ap.parse_args()
    _timing.require_positive(ap, threads=args.threads)
    ns = [int(x) for x in args.ns.split(",")]
    print(
        f"scenario {args.scenario}, {args.steps} steps x {args.repeats} repeats (median), random actions"
    )
    print(f"{'N':>3} {'mode':<10} {'env steps/s':>12} {'UAV steps/s':>12} {'vs paper':>9}")
    for n in ns:
        base = None
        for label, ov in MODES:
            sps = statistics.median(
                env_steps_per_s(args.scenario, n, ov, args.steps, seed=r)
                for r in range(args.repeats)
            )
            base = sps if base is None else base
            print(f"{n:>3} {label:<10} {sps:>12,.0f} {sps * n:>12,.0f} {sps / base:>9.2f}")
    if args.train:
        from uavmulti.rl.device import torch_threads

        env_sps = env_steps_per_s(args.scenario, 4, {"obs": "team"}, args.steps)
        with torch_threads(args.threads):
            tsps, wall = train_steps_per_s(args.scenario, 4, "team", args.train_episodes)
        print(
            f"training N=4 obs=team mlp: {tsps:,.0f} UAV-steps/s ({args.train_episodes} episodes in "
            f"{wall:.1f} s); raw env {env_sps * 4:,.0f} UAV-steps/s -> training/env = {tsps / (env_sps * 4):.3f}"
        )


if __name__ == "__main__":
    main()
