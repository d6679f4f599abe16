"""Training speed: DQN env-steps/s per network beside the raw env's steps/s, in one run.

    python benchmarks/train_speed.py                  # mlp, cnn, rnn; default and paper presets
    python benchmarks/train_speed.py --steps 4000 --nets cnn rnn
    python benchmarks/train_speed.py --actual         # also train the paper's budget for real (default preset)

For each network and preset it builds the model exactly as ``uavmulti.rl.train.train`` does,
fills the replay buffer up to ``learning_starts`` (not timed), then times ``--steps``
transitions of learning. It prints steps/s, the ratio to the raw env, and the projected wall
time of the paper's budget (500 episodes × 67 slots = 33,500 transitions). Medians of
``--repeats`` timings; one torch thread unless ``--threads`` says otherwise (on a busy shared
machine two threads made the medians 5–10× slower, one stayed steady).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
import warnings
from dataclasses import replace

import _timing
import numpy as np

from uavmulti.envs.coverage import CoverageParallelEnv
from uavmulti.rl.config import preset, training_only
from uavmulti.rl.device import torch_threads
from uavmulti.rl.train import build_model, train
from uavmulti.rl.vec_env import make_vec_env

PAPER_BUDGET = 500 * 67


def raw_env_sps(scenario: str, seconds: float) -> float:
    """Random-action steps/s of the PettingZoo env itself, resets included."""
    env = CoverageParallelEnv(scenario)
    rng = np.random.default_rng(0)
    agents = env.possible_agents
    n, t0 = 0, time.perf_counter()
    env.reset(seed=0)
    while time.perf_counter() - t0 < seconds:
        for _ in range(200):
            if not env.agents:
                env.reset()
            env.step(
                {a: int(x) for a, x in zip(agents, rng.integers(0, 9, len(agents)), strict=True)}
            )
        n += 200
    return n / (time.perf_counter() - t0)


def vec_env_sps(scenario: str, n_envs: int, seconds: float) -> float:
    """Random-action transitions/s through SuperSuit's SB3 vector env (auto-reset)."""
    venv = make_vec_env(scenario, n_envs=n_envs, seed=0)
    rng = np.random.default_rng(0)
    venv.reset()
    n, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        for _ in range(100):
            venv.step(rng.integers(0, 9, venv.num_envs))
        n += 100 * venv.num_envs
    return n / (time.perf_counter() - t0)


def train_sps(cfg, steps: int) -> float:
    """Transitions/s of learning (after ``learning_starts`` transitions of warm-up, not timed)."""
    model, venv = build_model(cfg)
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore")
        model.learn(total_timesteps=cfg.learning_starts)
        t0 = time.perf_counter()
        model.learn(total_timesteps=steps, reset_num_timesteps=False)
        dt = time.perf_counter() - t0
    venv.close()
    return steps / dt


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--scenario", default="paper/large_var_k4")
    p.add_argument(
        "--nets", nargs="+", default=["mlp", "cnn", "rnn"], choices=["mlp", "cnn", "rnn"]
    )
    p.add_argument(
        "--presets", nargs="+", default=["default", "paper"], choices=["default", "paper"]
    )
    p.add_argument("--steps", type=int, default=2000, help="timed transitions per measurement")
    p.add_argument("--repeats", type=int, default=1)
    p.add_argument("--env-seconds", type=float, default=2.0)
    p.add_argument(
        "--actual",
        action="store_true",
        help="also run train() on the paper's budget (default preset)",
    )
    _timing.add_threads_argument(p)
    args = p.parse_args(argv)
    _timing.require_positive(p, threads=args.threads)
    with torch_threads(args.threads):
        return _run(args)


def _run(args: argparse.Namespace) -> int:
    """The measurements of :func:`main` (torch's thread count already set)."""
    raw = statistics.median(
        raw_env_sps(args.scenario, args.env_seconds) for _ in range(args.repeats)
    )
    print(f"raw env ({args.scenario}, 1 UAV, random actions): {raw:,.0f} steps/s")
    for c in sorted({preset(n).n_envs for n in args.presets}):
        v = vec_env_sps(args.scenario, c, args.env_seconds)
        print(
            f"SuperSuit -> SB3 vector env, {c} copies: {v:,.0f} transitions/s ({v / raw:.2f}x raw)"
        )
    print()
    print(
        "| preset | net | n_envs | train_freq | gradient_steps | batch | train steps/s | vs raw env | paper budget (33,500) |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for pname in args.presets:
        for net in args.nets:
            cfg = preset(pname, scenario=args.scenario, net=net, progress=False, tensorboard=False)
            cfg = replace(cfg, learning_starts=min(cfg.learning_starts, 1000))
            sps = statistics.median(train_sps(cfg, args.steps) for _ in range(args.repeats))
            print(
                f"| {pname} | {net} | {cfg.n_envs} | {cfg.train_freq} | {cfg.gradient_steps or cfg.n_envs} | "
                f"{cfg.batch_size} | {sps:,.0f} | 1/{raw / sps:,.0f} | {PAPER_BUDGET / sps:,.0f} s projected |",
                flush=True,
            )
    if args.actual:
        cfg = training_only(scenario=args.scenario, episodes=500, out="/tmp/uavmulti_bench_actual")
        t0 = time.perf_counter()
        train(cfg)
        print(
            f"\nactual: default preset ({cfg.net}), paper budget 500 episodes x 67 slots, no probes: "
            f"{time.perf_counter() - t0:.0f} s wall"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
