"""What the speed benchmarks share: their ``--repeats``, ``--steps``, ``--clock`` and
``--threads`` arguments, the check that counts are positive, the header line of a run, and the
random-action timing loop.

Not a script (the leading underscore): the scripts of this folder import it (``import _timing``)
and call, in ``main()``::

    ap = argparse.ArgumentParser(...)
    _timing.add_timing_arguments(ap, steps=5000, steps_help="env steps per case and repeat")
    ...                                    # the script's own arguments
    _timing.add_clock_argument(ap)         # --clock wall|cpu (default wall)
    args = ap.parse_args(argv)
    _timing.require_positive(ap, repeats=args.repeats, steps=args.steps)
    clock = _timing.CLOCKS[args.clock]
    print(f"{_timing.versions()}; repeats {args.repeats}, ...")
    rate = _timing.random_steps_per_s(env, args.steps, clock=clock)

A script that runs torch adds ``--threads`` (:func:`add_threads_argument`) and runs inside
``with uavmulti.rl.device.torch_threads(args.threads):``, which puts the count back after.
Importing this module (or a script) changes nothing: no clock, thread count or generator is set.
"""

from __future__ import annotations

import argparse
import platform
import time
from collections.abc import Callable
from typing import Any

import numpy as np

__all__ = [
    "CLOCKS",
    "add_clock_argument",
    "add_threads_argument",
    "add_timing_arguments",
    "random_steps_per_s",
    "require_positive",
    "versions",
]

#: ``--clock`` name -> the clock: ``wall`` the wall clock, ``cpu`` this process's CPU time (which
#: a machine shared with other jobs disturbs much less).
CLOCKS: dict[str, Callable[[], float]] = {"wall": time.perf_counter, "cpu": time.process_time}

#: The help of ``--clock`` when its default is ``wall``.
CLOCK_HELP = "wall: perf_counter; cpu: process_time (steadier on a busy machine)"


def add_timing_arguments(
    ap: argparse.ArgumentParser,
    *,
    steps: int,
    steps_help: str,
    repeats: int = 5,
    repeats_help: str = "timed repeats per figure (median)",
) -> None:
    """Add ``--repeats`` (default ``repeats``) and ``--steps`` (default ``steps``) to ``ap``."""
    ap.add_argument("--repeats", type=int, default=repeats, help=repeats_help)
    ap.add_argument("--steps", type=int, default=steps, help=steps_help)


def add_clock_argument(
    ap: argparse.ArgumentParser, default: str = "wall", clock_help: str | None = None
) -> None:
    """Add ``--clock wall|cpu`` (a key of :data:`CLOCKS`) to ``ap``; the help says what the
    choices mean (``clock_help`` replaces it)."""
    if clock_help is None:
        clock_help = CLOCK_HELP if default == "wall" else f"default: {default}"
    ap.add_argument("--clock", choices=tuple(CLOCKS), default=default, help=clock_help)


def add_threads_argument(ap: argparse.ArgumentParser, default: int = 1) -> None:
    """Add ``--threads`` (torch's thread count while the script runs) to ``ap``."""
    ap.add_argument(
        "--threads",
        type=int,
        default=default,
        help="torch threads while it runs (put back after; 1 is steadiest on a busy machine)",
    )


def require_positive(ap: argparse.ArgumentParser, **values: int) -> None:
    """``ap.error`` (exit status 2) unless every value is at least 1, naming the flags:
    ``require_positive(ap, repeats=0, steps=5)``: ``--repeats and --steps must be positive``."""
    if all(v >= 1 for v in values.values()):
        return
    flags = ["--" + name.replace("_", "-") for name in values]
    names = flags[0] if len(flags) == 1 else ", ".join(flags[:-1]) + " and " + flags[-1]
    ap.error(f"{names} must be positive")


def versions() -> str:
    """The first words of a run's header line: Python's and numpy's versions, the machine."""
    return f"python {platform.python_version()}, numpy {np.__version__}, {platform.machine()}"


def random_steps_per_s(
    env: Any,
    steps: int,
    *,
    seed: int = 0,
    n_actions: int | None = None,
    clock: Callable[[], float] = time.perf_counter,
) -> float:
    """Parallel-API steps/s of ``env`` with random actions ``0..n_actions-1`` (None: the first
    agent's action count), drawn up front from a generator seeded ``seed`` (not timed); the env
    is reset with ``seed`` first and each finished episode reset inside the timed loop (seeds
    ``seed + 1``, ...), so the rate includes the per-episode work."""
    agents = env.possible_agents
    if n_actions is None:
        n_actions = int(env.action_space(agents[0]).n)
    draws = np.random.default_rng(seed).integers(0, n_actions, size=(steps, len(agents))).tolist()
    actions = [dict(zip(agents, row, strict=True)) for row in draws]
    env.reset(seed=seed)
    ep = seed
    t0 = clock()
    for a in actions:
        env.step(a)
        if not env.agents:
            ep += 1
            env.reset(seed=ep)
    return steps / (clock() - t0)
