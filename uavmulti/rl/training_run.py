"""A training run resolved once: :class:`TrainingRun` and :func:`resolve_run`.

A :class:`~uavmulti.rl.config.TrainConfig` holds names (a scenario name, ``auto`` for the
device, an optional folder); every phase of a run needs what they stand for. :func:`resolve_run`
works that out once, checking it on the way (one-line ValueErrors, before anything is written),
and the phases of :mod:`uavmulti.rl.train` read the frozen result:

- the scenario or family, loaded once (the run's overrides are applied by the envs);
- the team size of every env copy (``all_teams`` on a family whose team size varies) and the
  team sizes the demonstrations cover;
- the probe env (the scenario as it is: the run's overrides, not the training reward's; never
  reset, so its spaces and scenario describe the model) and a factory of fresh probe envs;
- the budget in transitions, the torch device, the run folder and the run's title.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

from ..envs.coverage import CoverageParallelEnv
from ..scenario import Scenario, ScenarioFamily, load_scenario
from .config import (
    TrainConfig,
    copy_teams,
    run_dir_for,
    scenario_overrides,
    training_budget,
    validate_config,
)
from .demonstrations import demo_also_teams
from .device import resolve_device
from .precheck import check_config

__all__ = ["TrainingRun", "resolve_run"]


@dataclass(frozen=True)
class TrainingRun:
    """What a training run of ``cfg`` is made of, resolved by :func:`resolve_run`."""

    cfg: TrainConfig
    """The configuration (validated; ``n_envs`` capped at ``episodes`` for a budget in episodes)."""
    scenario: Scenario | ScenarioFamily
    """``cfg.scenario`` loaded (without the run's overrides)."""
    teams: tuple[int, ...] | None
    """The team size of each env copy (None: ``n_uavs`` for every copy)."""
    probe_team: int | None
    """The probe env's team size: ``n_uavs``, the smallest copy's, or None (the scenario's)."""
    env: CoverageParallelEnv
    """The probe env (never reset: the model's spaces and metadata)."""
    budget: int
    """Transitions to train for (:func:`uavmulti.rl.config.training_budget`)."""
    device: str
    """The torch device: ``cpu`` or ``cuda``."""
    folder: Path
    """The run folder (:func:`uavmulti.rl.config.run_dir_for`)."""

    @property
    def title(self) -> str:
        """``<scenario>: <algo>-<net>``, the title of the learning curve and the report."""
        return f"{self.env.scenario.name}: {self.cfg.algo}-{self.cfg.net}"

    @property
    def demo_teams(self) -> list[int]:
        """The team sizes the demonstrations cover: every copy's (increasing), or the probes'."""
        return sorted(set(self.teams)) if self.teams else [self.env.n_uavs]

    def probe_env(self, n_uavs: int | None = None) -> CoverageParallelEnv:
        """A fresh env of the scenario as it is with ``n_uavs`` UAVs (None: the probe env's)."""
        team = self.probe_team if n_uavs is None else n_uavs
        return CoverageParallelEnv(self.scenario, n_uavs=team, **scenario_overrides(self.cfg))

    def probe_envs(self) -> list[CoverageParallelEnv]:
        """The probe episodes' envs: the probe env's team size each, or with several copies'
        team sizes those in turn (probe i: the i-th size, cycled), so the kept weights serve
        every team size; then ``demo_also_probes`` episodes on each of ``demo_also`` (its team
        sizes in turn, :func:`~uavmulti.rl.demonstrations.demo_also_teams`)."""
        sizes: list[int | None] = sorted(set(self.teams)) if self.teams else [None]
        envs = [self.probe_env(sizes[i % len(sizes)]) for i in range(self.cfg.probe_episodes)]
        for name in self.cfg.demo_also if self.cfg.demo_also_probes else ():
            extra = load_scenario(name)
            teams = demo_also_teams(self.cfg, extra)
            over = scenario_overrides(self.cfg)
            for i in range(self.cfg.demo_also_probes):
                envs.append(CoverageParallelEnv(extra, n_uavs=teams[i % len(teams)], **over))
        return envs


def resolve_run(cfg: TrainConfig) -> TrainingRun:
    """The :class:`TrainingRun` of ``cfg``; a one-line ValueError for what
    :func:`~uavmulti.rl.precheck.check_config` refuses (a bad field, a scenario or override that
    does not load, a family whose team size varies with neither ``n_uavs`` nor ``all_teams``,
    ``cuda`` without a GPU, a replay buffer larger than the memory), before anything is built."""
    cfg = validate_config(cfg)
    scenario = load_scenario(cfg.scenario)
    cfg = check_config(cfg, scenario)
    device = resolve_device(cfg.device)  # checked above: the name of the device only
    if cfg.timesteps is None:
        # no more copies than episodes; the budget rounds up to whole rounds of the copies
        cfg = replace(cfg, n_envs=min(cfg.n_envs, cfg.episodes))
    teams = copy_teams(cfg, scenario)
    first = cfg.n_uavs if cfg.n_uavs is not None or not teams else min(teams)
    # validates the scenario and the overrides: one-line errors
    env = CoverageParallelEnv(scenario, n_uavs=first, **scenario_overrides(cfg))
    return TrainingRun(
        cfg=cfg,
        scenario=scenario,
        teams=tuple(teams) if teams else None,
        probe_team=first,
        env=env,
        budget=training_budget(cfg, env.slots, env.n_uavs),
        device=device,
        folder=run_dir_for(cfg, scenario),
    )
