"""Training configuration: :class:`TrainConfig`, the presets, validation and run-folder naming.

One dataclass holds every hyperparameter of a DQN run. Counts in "transitions" are over all
UAVs and env copies (the vector env has one entry per UAV and copy). :data:`PRESETS` names the
fields that differ from the dataclass defaults; :data:`MULTI_UAV_DEFAULTS` holds the settings
that several-UAV runs add on top of the ``default`` preset (used by ``train/multi_uav.py``, the
scaling study and the multi-UAV benchmarks).

Presets: ``default`` (ours, chosen by measurement: an MLP, lr decaying 1e-3 -> 1e-4, double-Q,
4 env copies, the best weights of periodic deterministic probes kept), ``paper`` (the
paper's Table V CNN, γ 0.9, Adam lr 1e-4, Huber loss, 500 episodes, as published) and
``generalist`` (an informed DQN on the ``demand`` observation, meant to be trained once on many
scenarios; see :data:`PRESETS`; on a family whose lattice varies it takes
:data:`VARYING_LATTICE`'s values too, :func:`preset`).

How often SB3 learns: one call of ``gradient_steps`` gradient steps every ``train_freq`` *vector*
steps, and a vector step holds ``n_envs × n_uavs`` transitions, so a run takes one gradient step
per ``n_envs · n_uavs · train_freq / gradient_steps`` transitions
(:func:`transitions_per_gradient_step`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any

from ..scenario import Scenario, ScenarioFamily, load_scenario
from .device import check_device_name
from .greedy import check_team_decode
from .learners import LearnerSettings, check_learner
from .presets import MULTI_UAV_DEFAULTS, PRESETS, VARYING_LATTICE
from .training_reward import training_reward

__all__ = [
    "KEEP_BEST_BY",
    "TrainConfig",
    "PRESETS",
    "VARYING_LATTICE",
    "lattice_varies",
    "bundled_table_default",
    "MULTI_UAV_DEFAULTS",
    "multi_uav_defaults",
    "preset",
    "TRAINING_ONLY",
    "training_only",
    "validate_config",
    "DEMO_EXPERTS",
    "check_demo_expert",
    "replace_config",
    "LinearSchedule",
    "scenario_overrides",
    "training_overrides",
    "transitions_per_gradient_step",
    "training_budget",
    "run_dir_for",
    "copy_teams",
]


@dataclass
class TrainConfig(LearnerSettings):
    """Every hyperparameter of a run (the learner and PPO's: :class:`LearnerSettings`). Counts in
    "transitions" are over all UAVs and env copies."""

    scenario: str = "paper/large_var_k4"
    """Bundled scenario name or YAML path."""
    n_uavs: int | None = None
    """Number of UAVs (None: the scenario's ``uavs.count``); one network serves all of them."""
    obs: str | None = None
    """Observation mode override (``paper``, ``team``, ``map``, ``demand``; None: the scenario's)."""
    net: str = "mlp"
    """Network: ``mlp``, ``cnn`` (Table V), ``rnn`` (GRU over the window) or ``map`` (CNN for maps)."""
    net_arch: list[int] | None = None
    """Hidden layers between the extractor and the Q-value head (None: the network's default)."""
    preset: str = "default"
    """Name of the preset these values came from (recorded in the model and the report)."""
    episodes: int = 1000
    """Training budget in episodes, summed over the env copies (rounded up to a multiple of n_envs;
    n_envs is capped at episodes): ``episodes × T × UAVs`` transitions, T of the scenario (of one
    drawn scenario for a family, whose T varies: give ``timesteps`` there). Unused when
    ``timesteps`` is set."""
    timesteps: int | None = None
    """Training budget in transitions over all UAVs and copies (None: from ``episodes``). Giving
    ``episodes`` to :func:`preset` without ``timesteps`` drops a preset's ``timesteps``."""
    seed: int = 0
    """Seed of the network, the replay sampling and the env copies (copy i: seed + i)."""
    n_envs: int = 4
    """Env copies stepped together (each adds n_uavs vector entries)."""
    lr: float = 1e-3
    """Adam learning rate at the start."""
    lr_final: float | None = 1e-4
    """Learning rate at the end, reached linearly (None: constant ``lr``)."""
    gamma: float = 0.9
    """Discount factor."""
    buffer_size: int = 50_000
    """Replay buffer capacity in transitions."""
    batch_size: int = 128
    """Minibatch size of a gradient step (replay transitions; demonstrations in pre-training)."""
    train_freq: int = 1
    """Vector steps between training calls."""
    gradient_steps: int | None = 1
    """Gradient steps per training call (None: n_envs, one per copy; the default preset takes one
    step of a 4× larger batch per 4-copy vector step: the same samples per transition, 4× fewer steps)."""
    learning_starts: int = 1000
    """Transitions collected with uniform random actions before learning starts."""
    target_update_interval: int = 1000
    """Transitions between target-network updates."""
    exploration_fraction: float = 0.3
    """Fraction of the run over which ε falls from its initial to its final value."""
    exploration_initial_eps: float = 1.0
    """ε at the start."""
    exploration_final_eps: float = 0.05
    """ε after ``exploration_fraction`` of the run."""
    max_grad_norm: float = 10.0
    """Gradient clipping (SB3's default)."""
    adam_fused: bool = True
    """torch's fused Adam kernel (same algorithm, about 2× cheaper steps on a small CPU)."""
    double_q: bool = True
    """Double-DQN targets (the online net picks the next action, the target net values it)."""
    n_steps: int = 1
    """n-step returns (SB3's n-step replay; 1: the usual one-step TD target)."""
    eval_every: int = 2000
    """Transitions between deterministic probes of the policy (0: no probes)."""
    probe_episodes: int = 50
    """Episodes of a probe (seeds ``probe_seed`` + i, never used for testing)."""
    probe_seed: int = 10_000
    """First seed of the probe episodes."""
    keep_best: bool = True
    """Keep the weights of the best probe (mean distinct users) as the final model."""
    checkpoint_every: int = 100
    """Episodes between checkpoints (0: none; Ctrl-C still saves one)."""
    save_replay_buffer: bool = True
    """Store the replay buffer with each checkpoint, so ``resume`` continues exactly."""
    eval_episodes: int = 200
    """Episodes of the evaluation after training (dqn and the baselines; 0: no evaluation, no report)."""
    eval_seed: int = 0
    """First seed of the evaluation episodes (episode i: eval_seed + i)."""
    baselines: list[str] = field(default_factory=lambda: ["greedy", "lookahead", "random"])
    """Policies evaluated beside the DQN on the same seeds (``lookahead``: the planner with
    h = 2)."""
    out: str | None = None
    """Run folder (None: ``runs_dir/<scenario>__<algo>-<net>__<seed>``)."""
    runs_dir: str = "runs"
    """Parent folder of run folders named automatically."""
    resume: bool = False
    """Continue from the last checkpoint in the run folder."""
    overrides: dict[str, Any] = field(default_factory=dict)
    """Scenario field overrides (``Scenario.replace``), e.g. ``{"slots": 20}``."""
    progress: bool = True
    """Show a progress bar."""
    tensorboard: bool = True
    """Write TensorBoard logs to ``<run>/tb`` (when tensorboard is installed)."""
    threads: int = 1
    """torch threads (1 is steadiest on a busy small CPU)."""
    device: str = "auto"
    """torch device of training: ``auto`` (CUDA when there is a GPU, else the CPU), ``cpu`` or
    ``cuda``. Recorded in the model; the model loads on any device."""
    reward: str = "eq1"
    """Training reward (:mod:`uavmulti.rl.training_reward`): ``eq1`` (the scenario's own) or
    ``coverage`` (new users / 10 − 0.05 per refused move). Evaluation always uses the scenario's."""
    all_teams: bool = False
    """On a scenario family whose team size varies, with ``n_uavs`` None: env copy i trains with
    the i-th of the family's team sizes (cycled; ``n_envs`` a multiple of their count uses each
    equally), the probes take them in turn, the demonstrations cover each. Otherwise (a
    scenario, ``n_uavs`` given, or False): ``n_uavs`` UAVs everywhere."""
    demo_episodes: int = 0
    """Planner episodes per team size to learn from first (0: none;
    :mod:`uavmulti.rl.demonstrations`; the planner: ``demo_expert``)."""
    demo_horizon: int = 2
    """The look-ahead planner's horizon h when it demonstrates (``demo_expert`` lookahead)."""
    demo_noise: float = 0.2
    """Probability of a random action per UAV and slot in every other demonstration episode."""
    pretrain_steps: int = 0
    """Gradient steps on the demonstrations alone before the DQN's own training."""
    dagger_rounds: int = 0
    """Rounds after the pre-training in which the network flies ``demo_episodes`` more episodes
    per team size, the planner labels every state it visits, and ``pretrain_steps`` more steps
    run on all demonstrations so far (DAgger; 0: none)."""
    demo_batch: int = 64
    """Demonstrations beside each replay minibatch in the DQN's own training (pre-training draws
    ``batch_size`` demonstrations per step)."""
    demo_margin: float = 0.8
    """Margin m of the large-margin loss (Q of the planner's action above the others by m)."""
    demo_weight: float = 1.0
    """Weight of the demonstration loss beside the replay TD loss (0: pre-training only)."""
    demo_expert: str = "lookahead"
    """The planner whose actions label the demonstrations: ``lookahead`` (h = ``demo_horizon``)
    or ``coordinated`` (the team planner, :mod:`uavmulti.planners.coordinated`)."""
    demo_transitions: int = 0
    """Per team size and round, no more demonstration episodes once this many transitions are
    collected (0: ``demo_episodes`` episodes, however long)."""
    demo_also: list[str] = field(default_factory=list)
    """More scenarios or families the planner demonstrates on beside the training one, with its
    budgets, overrides and DAgger rounds, each at its own team sizes
    (:func:`uavmulti.rl.demonstrations.demo_also_teams`): worlds the env copies never fly, learnt
    from demonstrations alone (``families/paper_like`` beside ``families/city``: the paper's
    1 km world). Their observations must have the run's shape."""
    demo_also_probes: int = 0
    """Probe episodes on each of ``demo_also`` beside the ``probe_episodes`` on the training
    scenario (seeds after theirs; its team sizes in turn): the weights kept serve them too."""
    keep_best_by: str = "users"
    """What makes a probe the best so far (with ``keep_best``): ``users``, the mean distinct
    users over its episodes, or ``share``, the mean share of each episode's users covered (every
    probe episode counts alike, however many users it has: on a family whose worlds hold 300 to
    3,000 users the mean of users is ruled by the largest)."""
    team_decode: str = "argmax"
    """How the run reads the network's Q-values where it flies a team itself — the DAgger rounds'
    learner, the probes and the report's evaluation: ``argmax`` (each UAV its own) or
    ``distinct`` (no two UAVs to one hover point in a slot, :func:`uavmulti.rl.greedy.distinct_actions`).
    Recorded in the model: its ``dqn`` policy decodes so unless told otherwise. The DQN's own
    ε-greedy steps act per UAV either way (SB3 sees every UAV as one env copy)."""


def multi_uav_defaults(preset_name: str = "default") -> dict[str, Any]:
    """The several-UAV settings to add to preset ``preset_name`` (a copy; empty for other presets
    than ``default``, whose values are kept as published)."""
    return dict(MULTI_UAV_DEFAULTS) if preset_name == "default" else {}


def bundled_table_default(cfg: TrainConfig) -> bool:
    """Whether a run's report ends with the table over every bundled scenario (the model beside
    the baselines and the oracle, minutes of work) when not told: for a ``generalist`` run with
    at least the preset's budget (transitions, demonstrations, pre-training), not for a try."""
    full = preset("generalist")
    return cfg.preset == "generalist" and (
        (cfg.timesteps or 0) >= (full.timesteps or 0)
        and cfg.demo_episodes >= full.demo_episodes
        and cfg.pretrain_steps >= full.pretrain_steps
    )


def lattice_varies(scenario: str | Scenario | ScenarioFamily) -> bool:
    """Whether ``scenario`` is a family whose lattice varies (``family.cells_per_side``); False
    for one that does not load (:func:`~uavmulti.rl.training_run.resolve_run` says why)."""
    try:
        scn = load_scenario(scenario)
    except (ValueError, OSError):
        return False
    return isinstance(scn, ScenarioFamily) and scn.family.cells_per_side is not None


def preset(name: str = "default", **changes: Any) -> TrainConfig:
    """The :class:`TrainConfig` of preset ``name`` with ``changes`` applied (None values ignored).

    On a scenario family whose lattice varies (:func:`lattice_varies`) a preset named in
    :data:`VARYING_LATTICE` takes those values too (under ``changes``): this is the one place
    where a run's settings depend on its scenario."""
    if name not in PRESETS:
        raise ValueError(f"preset: unknown preset {name!r} (known: {', '.join(sorted(PRESETS))})")
    known = {f.name for f in fields(TrainConfig)}
    bad = sorted(set(changes) - known)
    if bad:
        raise ValueError(f"TrainConfig: unknown field {bad[0]!r}")
    given = {k: v for k, v in changes.items() if v is not None}
    values = {**PRESETS[name], **given}
    if name in VARYING_LATTICE and lattice_varies(values.get("scenario", TrainConfig.scenario)):
        values = {**PRESETS[name], **VARYING_LATTICE[name], **given}
    values["preset"] = name
    if "episodes" in given and "timesteps" not in given:
        values["timesteps"] = None  # a budget in episodes asked for: the preset's is dropped
    return validate_config(TrainConfig(**values))


#: Settings that leave learning alone and switch off the rest: probes, the evaluation after
#: training, checkpoints, the progress bar and TensorBoard (benchmarks and tests).
TRAINING_ONLY: dict[str, Any] = {
    "eval_every": 0,
    "eval_episodes": 0,
    "checkpoint_every": 0,
    "progress": False,
    "tensorboard": False,
}


def training_only(name: str = "default", **changes: Any) -> TrainConfig:
    """:func:`preset` ``name`` with :data:`TRAINING_ONLY` under ``changes`` (which win)."""
    return preset(name, **{**TRAINING_ONLY, **changes})


#: The real-valued fields: each must be a finite number (``lr: inf`` would train a NaN model).
_REAL = (
    "lr",
    "lr_final",
    "gamma",
    "max_grad_norm",
    "exploration_fraction",
    "exploration_initial_eps",
    "exploration_final_eps",
    "demo_noise",
    "demo_margin",
    "demo_weight",
)


#: What can choose the probe whose weights are kept (``keep_best_by``) -> the probe's figure
#: compared (:func:`uavmulti.rl.callbacks.probe_policy`'s keys).
KEEP_BEST_BY = {"users": "distinct_users", "share": "users_share"}

#: The planners that can label demonstrations (``demo_expert``).
DEMO_EXPERTS = ("lookahead", "coordinated")


def check_demo_expert(name: Any) -> str:
    """``name`` if it is one of :data:`DEMO_EXPERTS`; else a one-line ValueError."""
    if not isinstance(name, str) or name not in DEMO_EXPERTS:
        raise ValueError(f"demo_expert: expected one of {', '.join(DEMO_EXPERTS)}, got {name!r}")
    return name


def validate_config(cfg: TrainConfig) -> TrainConfig:
    """Check ranges; a one-line ValueError naming the field."""
    from .networks import NETWORKS

    for name in _REAL:
        value = getattr(cfg, name)
        if isinstance(value, (int, float)) and not math.isfinite(value):
            raise ValueError(f"{name}: expected a finite number, got {value}")
    if isinstance(cfg.max_grad_norm, (int, float)) and not cfg.max_grad_norm > 0:
        raise ValueError(f"max_grad_norm: expected a positive number, got {cfg.max_grad_norm}")

    if cfg.net not in NETWORKS:
        raise ValueError(f"net: unknown network {cfg.net!r} (known: {', '.join(sorted(NETWORKS))})")
    positive = (
        "episodes",
        "n_envs",
        "n_steps",
        "buffer_size",
        "batch_size",
        "train_freq",
        "probe_episodes",
        "threads",
    )
    for name in positive:
        if getattr(cfg, name) < 1:
            raise ValueError(f"{name}: expected a positive number, got {getattr(cfg, name)}")
    non_negative = (
        "seed",
        "eval_seed",
        "probe_seed",
        "learning_starts",
        "eval_every",
        "checkpoint_every",
        "eval_episodes",
        "demo_episodes",
        "demo_transitions",
        "demo_also_probes",
        "pretrain_steps",
        "dagger_rounds",
    )
    for name in non_negative:
        if getattr(cfg, name) < 0:
            raise ValueError(f"{name}: expected a number >= 0, got {getattr(cfg, name)}")
    if cfg.target_update_interval < 1:
        raise ValueError(
            f"target_update_interval: expected a positive number, got {cfg.target_update_interval}"
        )
    if cfg.timesteps is not None and (type(cfg.timesteps) is not int or cfg.timesteps < 1):
        raise ValueError(f"timesteps: expected a positive number or None, got {cfg.timesteps!r}")
    if cfg.gradient_steps is not None and cfg.gradient_steps < 1:
        raise ValueError(f"gradient_steps: expected a positive number, got {cfg.gradient_steps}")
    if cfg.n_uavs is not None and cfg.n_uavs < 1:
        raise ValueError(f"n_uavs: expected a positive number, got {cfg.n_uavs}")
    if not 0 < cfg.gamma <= 1:
        raise ValueError(f"gamma: expected a value in (0, 1], got {cfg.gamma}")
    if not cfg.lr > 0 or (cfg.lr_final is not None and not cfg.lr_final > 0):
        raise ValueError(f"lr: expected positive learning rates, got {cfg.lr} -> {cfg.lr_final}")
    if not 0 < cfg.exploration_fraction <= 1:
        raise ValueError(
            f"exploration_fraction: expected a value in (0, 1], got {cfg.exploration_fraction}"
        )
    for name in ("exploration_initial_eps", "exploration_final_eps"):
        if not 0 <= getattr(cfg, name) <= 1:
            raise ValueError(f"{name}: expected a value in [0, 1], got {getattr(cfg, name)}")
    if cfg.net_arch is not None and (
        not isinstance(cfg.net_arch, list)
        or not all(type(n) is int and n >= 1 for n in cfg.net_arch)
    ):
        raise ValueError(f"net_arch: expected a list of positive layer sizes, got {cfg.net_arch!r}")
    if cfg.demo_batch < 1:
        raise ValueError(f"demo_batch: expected a positive number, got {cfg.demo_batch}")
    if not 1 <= cfg.demo_horizon <= 5:
        raise ValueError(f"demo_horizon: expected an integer from 1 to 5, got {cfg.demo_horizon}")
    if not 0 <= cfg.demo_noise <= 1:
        raise ValueError(f"demo_noise: expected a value in [0, 1], got {cfg.demo_noise}")
    for name in ("demo_margin", "demo_weight"):
        if not getattr(cfg, name) >= 0:
            raise ValueError(f"{name}: expected a number >= 0, got {getattr(cfg, name)}")
    check_demo_expert(cfg.demo_expert)
    check_team_decode(cfg.team_decode)
    if cfg.keep_best_by not in KEEP_BEST_BY:
        raise ValueError(
            f"keep_best_by: expected one of {', '.join(KEEP_BEST_BY)}, got {cfg.keep_best_by!r}"
        )
    names = cfg.demo_also
    if not isinstance(names, list) or not all(isinstance(n, str) and n for n in names):
        raise ValueError(f"demo_also: expected a list of scenario or family names, got {names!r}")
    if names and not cfg.demo_episodes:
        raise ValueError("demo_also: needs demonstrations (demo_episodes > 0)")
    if cfg.pretrain_steps and not cfg.demo_episodes:
        raise ValueError("pretrain_steps: needs demonstrations (demo_episodes > 0)")
    if cfg.dagger_rounds and not cfg.pretrain_steps:
        raise ValueError("dagger_rounds: needs pre-training (pretrain_steps > 0)")
    check_device_name(cfg.device)
    training_reward(cfg.reward)
    check_learner(cfg)
    return cfg


@dataclass
class LinearSchedule:
    """SB3 schedule (progress_remaining 1 -> 0): ``start`` linearly to ``end``. Picklable."""

    start: float
    end: float

    def __call__(self, progress_remaining: float) -> float:
        return self.end + (self.start - self.end) * progress_remaining


def replace_config(cfg: TrainConfig, **changes: Any) -> TrainConfig:
    """``dataclasses.replace`` with validation."""
    return validate_config(replace(cfg, **changes))


def scenario_overrides(cfg: TrainConfig) -> dict[str, Any]:
    """The scenario overrides of a run (``obs`` folded in)."""
    over = dict(cfg.overrides)
    if cfg.obs is not None:
        over["obs"] = cfg.obs
    return over


def training_overrides(cfg: TrainConfig) -> dict[str, Any]:
    """The scenario overrides of the *training* env: :func:`scenario_overrides` with the training
    reward's on top (the probes and the evaluation use :func:`scenario_overrides` alone)."""
    return {**scenario_overrides(cfg), **training_reward(cfg.reward).overrides}


def transitions_per_gradient_step(cfg: TrainConfig, n_uavs: int = 1) -> float:
    """Transitions collected per gradient step with ``n_uavs`` UAVs per env copy."""
    steps = cfg.gradient_steps or cfg.n_envs
    return cfg.n_envs * n_uavs * cfg.train_freq / steps


def training_budget(cfg: TrainConfig, slots: int, n_uavs: int) -> int:
    """Transitions a run of ``cfg`` trains for: ``timesteps``, or ``episodes`` (rounded up to
    whole rounds of the ``n_envs`` copies) × ``slots`` × ``n_uavs``."""
    if cfg.timesteps is not None:
        return cfg.timesteps
    return -(-cfg.episodes // cfg.n_envs) * cfg.n_envs * slots * n_uavs


def run_dir_for(cfg: TrainConfig, scenario: Scenario | ScenarioFamily | None = None) -> Path:
    """The run folder of ``cfg``: ``out`` or ``runs_dir/<scenario, / -> _>__<algo>-<net>__<seed>``
    (``scenario``: ``cfg.scenario`` already loaded; None: loaded here)."""
    if cfg.out:
        return Path(cfg.out)
    name = load_scenario(scenario or cfg.scenario).name.replace("/", "_")
    return Path(cfg.runs_dir) / f"{name}__{cfg.algo}-{cfg.net}__{cfg.seed}"


def _team_range(scenario: Scenario | ScenarioFamily) -> tuple[int, int] | None:
    """``(low, high)`` of a scenario family whose team size varies, else None."""
    if isinstance(scenario, ScenarioFamily) and not scenario.family.uavs.fixed:
        return scenario.family.uavs.low, scenario.family.uavs.high
    return None


def copy_teams(
    cfg: TrainConfig, scenario: Scenario | ScenarioFamily | None = None
) -> list[int] | None:
    """The team size of each env copy when ``cfg.all_teams`` applies (a family whose team size
    varies and ``n_uavs`` is not given): copy i gets the i-th of the family's sizes, cycled
    (with more sizes than copies: sizes spread evenly from the smallest to the largest); else None (every copy: ``n_uavs``). ``scenario``: ``cfg.scenario`` already loaded."""
    if not cfg.all_teams or cfg.n_uavs is not None:
        return None
    team = _team_range(load_scenario(scenario or cfg.scenario))
    if team is None:
        return None
    low, high = team
    n = cfg.n_envs
    if high - low + 1 > n:  # more sizes than copies: spread over the range, both ends kept
        return [low + round(i * (high - low) / max(n - 1, 1)) for i in range(n)]
    sizes = list(range(low, high + 1))
    return [sizes[i % len(sizes)] for i in range(n)]


def varying_team(
    cfg: TrainConfig, scenario: Scenario | ScenarioFamily | None = None
) -> tuple[int, int] | None:
    """``(low, high)`` when ``cfg`` trains on a scenario family whose team size varies and
    neither ``n_uavs`` nor ``all_teams`` fixes it, else None. A vector env's copies each need one
    team size, so such a run fixes it (``n_uavs``: one for all; the CLI takes the family's
    smallest) or gives the copies all of them (``all_teams``). ``scenario``: ``cfg.scenario``
    already loaded."""
    if cfg.n_uavs is not None or cfg.all_teams:
        return None
    return _team_range(load_scenario(scenario or cfg.scenario))
