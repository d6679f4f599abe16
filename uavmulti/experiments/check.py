"""The sweep's check of every cell before any runs: :func:`check_sweep`.

:func:`.spec.load_sweep` checks the file field by field; :func:`check_sweep` then checks the
cells it expands to, each failure one line naming the file and the field
(:class:`.spec.SweepError`):

- names: two cells with one id, a cell id or a figure name longer than
  :data:`.spec.MAX_NAME` bytes (a long label or scenario name);
- trained policies: each cell's training configuration as the cell would build it, through
  :func:`uavmulti.rl.precheck.check_config` (the check ``uavmulti train`` makes: finite
  learning rates, a family's team size, ``device: cuda`` without a GPU, a replay buffer larger
  than this machine's memory);
- models (``options: {model: ...}`` of a ``dqn`` or ``learned`` policy): the file is read as the
  cell would (a file that is not a model is refused) and checked against every scenario and
  team size it meets; its device; a BenchMARL learner's configuration
  (:func:`uavmulti.rl.marl.check_marl_config`: an mlp network only);
- the size of the evaluation: one episode of the random policy per scenario and team size gives
  the bytes of an episode's line in ``results.episodes.jsonl`` and a time per episode; the
  estimate (about so many bytes on disk, at least so much time: a policy adds its own time,
  training more) is returned, and a sweep whose episode files would pass
  :data:`MAX_EPISODE_BYTES` is refused unless ``allow_large`` (``uavmulti sweep
  --allow-large``).
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

from ..analysis.evaluation import _record_line, episode_record, run_episode
from ..envs.coverage import CoverageParallelEnv
from ..policies import make_policy
from ..rl.device import resolve_device
from ..rl.learners import MARL_ALGOS
from ..rl.marl import check_marl_config
from ..rl.precheck import check_config
from ..scenario import load_scenario
from ..scenario.limits import _fmt_bytes
from .cells import Cell, expand, train_config
from .spec import MAX_NAME, TRAINED_POLICIES, Sweep, SweepError

__all__ = ["FIGURE_SUFFIXES", "MAX_EPISODE_BYTES", "check_sweep"]

#: The bound on a sweep's episode files (bytes) without ``--allow-large``.
MAX_EPISODE_BYTES = 20 << 30  # 20 GiB
#: The endings of the figure names (:mod:`.figures`), the longest decides.
FIGURE_SUFFIXES = ("__learning_curve.png", "__delay_cdf.png", "__ccdf.png")


def _duration(s: float) -> str:
    if s < 120:
        return f"{s:.1f} s"
    if s < 7200:
        return f"{s / 60:.1f} min"
    if s < 2 * 86400:
        return f"{s / 3600:.1f} h"
    return f"{s / 86400:,.1f} days"


def _where(sweep: Sweep, cell: Cell) -> str:
    i = next(j for j, p in enumerate(sweep.policies) if p.label == cell.label)
    return f"{sweep.source}: policies[{i}]"


def _check_names(sweep: Sweep, cells: list[Cell]) -> None:
    from .figures import figure_stem

    seen: dict[str, Cell] = {}
    for c in cells:
        if c.id in seen:
            o = seen[c.id]
            raise SweepError(
                f"{sweep.source}: the cells ({o.scenario_name}, {o.label}) and "
                f"({c.scenario_name}, {c.label}) would share the id {c.id!r}; rename one label"
            )
        seen[c.id] = c
        longest = max(
            (c.id, f"{figure_stem(c.scenario_name, c.n_uavs)}{FIGURE_SUFFIXES[0]}"),
            key=lambda s: len(s.encode()),
        )
        if len(longest.encode()) > MAX_NAME:
            raise SweepError(
                f"{_where(sweep, c)}.label: the file name {longest[:40]!r}... of a cell of "
                f"{c.scenario_name!r} would be {len(longest.encode())} bytes, more than "
                f"{MAX_NAME}; shorten the label or the scenario's name"
            )


def _check_policies(sweep: Sweep, cells: list[Cell]) -> None:
    trained: set[tuple[str, int | None, str]] = set()
    models: dict[str, Any] = {}
    for c in cells:
        key = (c.scenario, c.n_uavs_given, c.label)
        where = _where(sweep, c)
        if c.policy in TRAINED_POLICIES and "device" in c.options:
            try:
                resolve_device(c.options["device"], "device")
            except ValueError as exc:
                raise SweepError(f"{where}.options.{exc}") from None
        if c.train is not None and key not in trained:
            trained.add(key)
            try:
                cfg = check_config(train_config(c, Path("unused")))
                if cfg.algo in MARL_ALGOS:
                    check_marl_config(cfg)
            except (ValueError, TypeError) as exc:
                raise SweepError(f"{where}.train: {c.scenario_name}: {exc}") from None
        elif c.train is None and c.policy in TRAINED_POLICIES:
            try:
                if c.label not in models:
                    models[c.label] = make_policy(c.policy, **c.options)
                policy = models[c.label]
                scn = load_scenario(c.scenario)
                env = CoverageParallelEnv(scn, n_uavs=c.n_uavs_given, **policy.env_overrides(scn))
                env.reset(seed=c.eval_seed)
                policy.reset(env, c.eval_seed)
            except (ValueError, TypeError) as exc:
                raise SweepError(f"{where}.options: {c.scenario_name}: {exc}") from None


def _episode_cost(scenario: str, n_uavs: int | None, seed: int) -> tuple[int, float]:
    """Bytes of one episode's line and its wall time, for the random policy."""
    env = CoverageParallelEnv(scenario, n_uavs=n_uavs)
    t0 = time.perf_counter()
    res = run_episode(env, make_policy("random"), seed)
    return len(_record_line(episode_record(res)).encode()), time.perf_counter() - t0


def _check_budget(sweep: Sweep, cells: list[Cell], allow_large: bool) -> str:
    costs: dict[tuple[str, int | None], tuple[int, float]] = {}
    size = seconds = 0.0
    for c in cells:
        key = (c.scenario, c.n_uavs_given)
        if key not in costs:
            costs[key] = _episode_cost(c.scenario, c.n_uavs_given, c.eval_seed)
        line, wall = costs[key]
        size += line * c.episodes
        seconds += wall * c.episodes
    episodes = sum(c.episodes for c in cells)
    plural = "" if len(cells) == 1 else "s"
    estimate = (
        f"{len(cells)} cell{plural}, {episodes:,} evaluation episodes: about {_fmt_bytes(size)} of "
        f"episode files, at least {_duration(seconds)} of simulation (policies and training "
        "take more)"
    )
    if size > MAX_EPISODE_BYTES and not allow_large:
        raise SweepError(
            f"{sweep.source}: evaluate.episodes: {sweep.episodes:,} episodes per cell would "
            f"write about {_fmt_bytes(size)} of episode files (at least {_duration(seconds)}), "
            f"more than the {_fmt_bytes(MAX_EPISODE_BYTES)} a sweep may without --allow-large"
        )
    return estimate


def check_sweep(sweep: Sweep, allow_large: bool = False) -> str:
    """Check every cell of ``sweep`` before any runs (module docstring); a one-line
    :class:`.spec.SweepError` otherwise. The estimate of the evaluation's size, one line."""
    cells = expand(sweep)
    _check_names(sweep, cells)
    _check_policies(sweep, cells)
    return _check_budget(sweep, cells, allow_large)
