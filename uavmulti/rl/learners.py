"""Which learner trains a run, and PPO's settings: :class:`LearnerSettings`, :func:`check_learner`.

:class:`~uavmulti.rl.config.TrainConfig` takes its ``algo`` field and the ``ppo_*`` fields from
:class:`LearnerSettings` (their defaults live here, once). Learners by name (:data:`ALGOS`):
``dqn`` (SB3's DQN, :mod:`uavmulti.rl.dqn`) and ``ppo`` (SB3's PPO, :mod:`uavmulti.rl.ppo`) are
implemented, each with one network shared by every UAV; ``maskable_ppo`` (sb3-contrib's
MaskablePPO, :mod:`uavmulti.rl.maskable`: PPO sampling among the legal actions only) trains
the same way when the ``maskable`` extra is installed (else refused in one line);
``mappo``, ``ippo``, ``qmix``, ``vdn`` and ``iql`` (:data:`MARL_ALGOS`) are BenchMARL's,
trained by :mod:`uavmulti.rl.marl` when the ``marl`` extra is installed (else refused in one
line); the other names are reserved (:data:`PLANNED`) and refused in one line.

PPO (and MaskablePPO: every ``ppo_*`` field is the same, :data:`SB3_PPO`) counts like the DQN: ``timesteps`` are transitions over all UAVs and env copies; a rollout
takes ``ppo_n_steps`` *vector* steps, ``ppo_n_steps × n_envs × n_uavs`` transitions. By default
a rollout is :data:`ROLLOUT_EPISODES` whole episodes of every copy, so each rollout starts at
an episode's end: a clean point for checkpoints, resume and Ctrl-C
(:mod:`uavmulti.rl.callbacks`). ``gamma``, ``net``, ``net_arch``, ``n_envs``, the probes, the
checkpoints, the reward and the device are shared with the DQN; the DQN's replay, ε and
demonstration fields are unused by PPO (demonstrations are refused).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any

__all__ = [
    "ALGOS",
    "DQN_ONLY",
    "MARL_ALGOS",
    "MARL_ON_POLICY",
    "MARL_Q_FIELDS",
    "MASKED_ALGOS",
    "PLANNED",
    "SB3_PPO",
    "ROLLOUT_EPISODES",
    "LearnerSettings",
    "check_algo",
    "marl_installed",
    "maskable_installed",
    "check_learner",
    "ppo_batch_size",
    "ppo_rollout_steps",
    "unused_fields",
]

#: BenchMARL's multi-agent learners (the ``marl`` extra): one network shared by the UAVs.
MARL_ALGOS: tuple[str, ...] = ("mappo", "ippo", "qmix", "vdn", "iql")
#: The on-policy ones among them (an actor and a critic; the others learn Q-values).
MARL_ON_POLICY: tuple[str, ...] = ("mappo", "ippo")
#: The PPO learners trained by SB3's loop (:mod:`uavmulti.rl.ppo`); ``maskable_ppo`` needs the
#: ``maskable`` extra (sb3-contrib).
SB3_PPO: tuple[str, ...] = ("ppo", "maskable_ppo")
#: The learners that act among the legal actions only (in training, probes and evaluation).
MASKED_ALGOS: tuple[str, ...] = ("maskable_ppo",)
#: The learners that train today.
ALGOS: tuple[str, ...] = ("dqn", *SB3_PPO, *MARL_ALGOS)
#: Names reserved for learners to come -> why they are not here yet.
PLANNED: dict[str, str] = {}
#: Episodes of every env copy in a PPO rollout when ``ppo_n_steps`` is None.
ROLLOUT_EPISODES = 4


@dataclass(kw_only=True)
class LearnerSettings:
    """The learner of a run and PPO's hyperparameters (fields of ``TrainConfig``)."""

    algo: str = "dqn"
    """Learner: one of :data:`ALGOS` (one network shared by every UAV)."""
    ppo_n_steps: int | None = None
    """PPO: vector steps per rollout (None: ``ROLLOUT_EPISODES`` episodes of the scenario's T)."""
    ppo_batch_size: int | None = None
    """PPO: minibatch size in transitions (None: a quarter of the rollout)."""
    ppo_epochs: int = 10
    """PPO: passes over each rollout."""
    ppo_lr: float = 3e-4
    """PPO: Adam learning rate (constant)."""
    gae_lambda: float = 0.95
    """PPO: λ of the generalised advantage estimate."""
    clip_range: float = 0.2
    """PPO: clipping of the probability ratio."""
    ent_coef: float = 0.01
    """PPO: weight of the entropy bonus."""
    vf_coef: float = 0.5
    """PPO: weight of the value loss."""
    ppo_max_grad_norm: float = 0.5
    """PPO: gradient clipping."""


#: ``TrainConfig`` fields only the DQN reads (its replay, targets, ε, demonstrations).
DQN_ONLY: tuple[str, ...] = (
    "lr",
    "lr_final",
    "buffer_size",
    "batch_size",
    "train_freq",
    "gradient_steps",
    "learning_starts",
    "target_update_interval",
    "exploration_fraction",
    "exploration_initial_eps",
    "exploration_final_eps",
    "max_grad_norm",
    "double_q",
    "n_steps",
    "save_replay_buffer",
    "demo_episodes",
    "demo_horizon",
    "demo_noise",
    "pretrain_steps",
    "dagger_rounds",
    "demo_batch",
    "demo_margin",
    "demo_weight",
    "demo_expert",
    "demo_transitions",
    "demo_also",
)


#: The DQN's fields that BenchMARL's QMIX, VDN and IQL read too (:mod:`uavmulti.rl.marl`).
MARL_Q_FIELDS: tuple[str, ...] = (
    "lr",
    "buffer_size",
    "batch_size",
    "learning_starts",
    "exploration_fraction",
    "exploration_initial_eps",
    "exploration_final_eps",
    "max_grad_norm",
)


def unused_fields(algo: str) -> tuple[str, ...]:
    """The ``TrainConfig`` fields a run of learner ``algo`` does not read (a report leaves
    them out): PPO's for the DQN, the DQN's own for PPO, MAPPO and IPPO, both but
    :data:`MARL_Q_FIELDS` for QMIX, VDN and IQL."""
    ppo = tuple(f.name for f in fields(LearnerSettings) if f.name != "algo")
    if algo == "dqn":
        return ppo
    if algo in MARL_ALGOS and algo not in MARL_ON_POLICY:  # BenchMARL's Q-learners
        return ppo + tuple(f for f in DQN_ONLY if f not in MARL_Q_FIELDS)
    return DQN_ONLY


def marl_installed() -> bool:
    """Whether BenchMARL (the ``marl`` extra) can be imported."""
    try:
        import benchmarl  # noqa: F401
    except ImportError:
        return False
    return True


def maskable_installed() -> bool:
    """Whether sb3-contrib (the ``maskable`` extra) can be imported."""
    try:
        import sb3_contrib  # noqa: F401
    except ImportError:
        return False
    return True


def check_algo(name: Any, where: str = "algo") -> str:
    """``name`` when it is a learner of :data:`ALGOS` that can run here; else a one-line
    ValueError (``<where> mappo needs BenchMARL: ...``; ``<where>: unknown learner ...``)."""
    if name in MARL_ALGOS and not marl_installed():
        raise ValueError(f'{where} {name} needs BenchMARL: pip install "uavmulti[marl]"')
    if name == "maskable_ppo" and not maskable_installed():
        raise ValueError(f'{where} {name} needs sb3-contrib: pip install "uavmulti[maskable]"')
    if name in ALGOS:
        return str(name)
    if name in PLANNED:
        raise ValueError(f"{where} {name}: {PLANNED[name]}")
    known = ", ".join([*ALGOS, *PLANNED])
    raise ValueError(f"{where}: unknown learner {name!r} (known: {known})")


def check_learner(cfg: Any) -> None:
    """Check ``algo`` and the PPO fields of a configuration; a one-line ValueError naming the
    field."""
    check_algo(cfg.algo)
    for name in ("ppo_n_steps", "ppo_batch_size"):
        value = getattr(cfg, name)
        if value is not None and (type(value) is not int or value < 1):
            raise ValueError(f"{name}: expected a positive number or None, got {value!r}")
    if cfg.ppo_batch_size == 1:
        raise ValueError("ppo_batch_size: expected at least 2 (advantages are normalised)")
    if type(cfg.ppo_epochs) is not int or cfg.ppo_epochs < 1:
        raise ValueError(f"ppo_epochs: expected a positive number, got {cfg.ppo_epochs!r}")
    for name in ("ppo_lr", "clip_range", "vf_coef", "ppo_max_grad_norm", "ent_coef", "gae_lambda"):
        value = getattr(cfg, name)
        real = type(value) in (int, float) and math.isfinite(value)
        if name == "gae_lambda" and not (real and 0 <= value <= 1):
            raise ValueError(f"{name}: expected a number in [0, 1], got {value!r}")
        if name == "ent_coef" and not (real and value >= 0):
            raise ValueError(f"{name}: expected a finite number >= 0, got {value!r}")
        if name not in ("gae_lambda", "ent_coef") and not (real and value > 0):
            raise ValueError(f"{name}: expected a finite number > 0, got {value!r}")
    if cfg.algo != "dqn" and cfg.demo_episodes:
        raise ValueError(
            f"demo_episodes: learning from demonstrations is for --algo dqn, not {cfg.algo}"
        )


def ppo_rollout_steps(cfg: Any, slots: int) -> int:
    """Vector steps per PPO rollout: ``ppo_n_steps``, or :data:`ROLLOUT_EPISODES` × ``slots``."""
    return cfg.ppo_n_steps or ROLLOUT_EPISODES * slots


def ppo_batch_size(cfg: Any, rollout_transitions: int) -> int:
    """PPO's minibatch: ``ppo_batch_size``, or a quarter of the rollout (at least 2)."""
    return cfg.ppo_batch_size or max(2, rollout_transitions // 4)
