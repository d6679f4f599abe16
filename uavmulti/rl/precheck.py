"""Checks of a training configuration before any work: :func:`check_config`.

:func:`~uavmulti.rl.config.validate_config` checks each field alone; :func:`check_config` adds
what needs the scenario or the machine (a family's team size, the device, the replay buffer's
memory). A training run (:func:`uavmulti.rl.training_run.resolve_run`, for
:func:`uavmulti.rl.train.train_run` and ``uavmulti train``) and the sweep's check of every cell
call it, so one place decides.
"""

from __future__ import annotations

import math
import os

from ..scenario import Scenario, ScenarioFamily, load_scenario
from ..scenario.limits import _fmt_bytes
from .config import TrainConfig, copy_teams, scenario_overrides, validate_config, varying_team
from .device import resolve_device
from .learners import MARL_ALGOS

__all__ = ["check_config", "replay_memory_bytes"]


def replay_memory_bytes(cfg: TrainConfig, obs_bytes: int) -> int:
    """Bytes the replay buffer of ``cfg`` takes when full, with observations of ``obs_bytes``
    bytes: each transition holds the observation and the next one, an int64 action and three
    float32 (reward, done, time-out), as stable-baselines3's buffer stores them."""
    return cfg.buffer_size * (2 * obs_bytes + 8 + 3 * 4)


def _physical_memory() -> int | None:
    try:
        return int(os.sysconf("SC_PAGE_SIZE")) * int(os.sysconf("SC_PHYS_PAGES"))
    except (AttributeError, OSError, ValueError):
        return None


def check_config(
    cfg: TrainConfig, scenario: Scenario | ScenarioFamily | None = None
) -> TrainConfig:
    """Everything about ``cfg`` that can be checked before training starts, with a one-line
    ValueError naming the field: :func:`validate_config`, a scenario family whose team size
    varies without ``n_uavs`` or ``all_teams``, ``observation.action_mask: true`` (but for
    BenchMARL's learners), ``device: cuda`` without a CUDA GPU, the worlds of ``demo_also`` (each
    loads and gives the run's observation shape), and a replay
    buffer that would not fit in this machine's memory (:func:`replay_memory_bytes` with the
    scenario's observation; a run that shares the machine can still run short). ``scenario``:
    ``cfg.scenario`` already loaded (None: loaded here)."""
    from ..envs.coverage import CoverageParallelEnv

    cfg = validate_config(cfg)
    if (team := varying_team(cfg, scenario)) is not None:
        raise ValueError(
            f"n_uavs: the family {cfg.scenario!r} draws {team[0]}–{team[1]} UAVs per episode and "
            "a run trains one team size: set n_uavs (CLI --n-uavs)"
        )
    resolve_device(cfg.device)  # `cuda` without a GPU fails here, before any work
    teams = copy_teams(cfg, scenario) or [cfg.n_uavs]
    largest = max(teams, key=lambda k: -1 if k is None else k)
    env = CoverageParallelEnv(scenario or cfg.scenario, n_uavs=largest, **scenario_overrides(cfg))
    # dict observations: the DQN's network reads plain arrays (BenchMARL's learners read masks)
    if env.masked and cfg.algo not in MARL_ALGOS:
        raise ValueError(
            "observation.action_mask: the DQN trains on plain observations; set it false "
            "(a model trained without masks is evaluated with them, masked)"
        )
    space = env.obs_mode.space  # the observation without its mask
    _check_demo_also(cfg, space.shape)
    need = replay_memory_bytes(cfg, int(space.dtype.itemsize) * math.prod(space.shape))
    have = _physical_memory()
    if have is not None and need > have:
        raise ValueError(
            f"buffer_size: {cfg.buffer_size} transitions of {space.shape} observations need "
            f"about {_fmt_bytes(need)}, more than this machine's {_fmt_bytes(have)} of memory"
        )
    return cfg


def _check_demo_also(cfg: TrainConfig, shape: tuple[int, ...]) -> None:
    """Each of ``cfg.demo_also`` loads and, with the run's overrides, gives observations of the
    run's ``shape`` (one network learns from all the demonstrations); ``demo_also_probes``
    needs some."""
    from ..envs.coverage import CoverageParallelEnv
    from .demonstrations import demo_also_teams

    if cfg.demo_also_probes and not cfg.demo_also:
        raise ValueError("demo_also_probes: needs worlds to probe (demo_also)")
    for name in cfg.demo_also:
        try:
            extra = load_scenario(name)
            teams = demo_also_teams(cfg, extra)
            env = CoverageParallelEnv(extra, n_uavs=max(teams), **scenario_overrides(cfg))
        except ValueError as exc:
            said = str(exc) if str(exc).startswith(name) else f"{name}: {exc}"
            raise ValueError(f"demo_also: {said}") from None
        if env.obs_mode.space.shape != shape:
            raise ValueError(
                f"demo_also: {name} gives observations of shape {env.obs_mode.space.shape}, the "
                f"run's are {shape}: train on an observation of one shape on every world "
                "(--obs demand_pyramid) or leave it out (--demo-also '')"
            )
