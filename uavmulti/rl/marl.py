"""Training with BenchMARL: MAPPO, IPPO, QMIX, VDN and IQL (:func:`train_marl`).

``uavmulti train SCEN --algo mappo`` (or ``ippo``, ``qmix``, ``vdn``, ``iql``) comes here from
:func:`uavmulti.rl.train.train_run` (:func:`train_marl`) when BenchMARL (the ``marl`` extra) is installed. The
scenario becomes a BenchMARL task (:mod:`uavmulti.rl.marl_task`): every UAV in one group that
shares one network (BenchMARL's MLP, ``net_arch`` hidden layers, default [64, 64], tanh), the
env's ``state()`` as the global state of MAPPO's critic and QMIX's mixer, and the action masks
as TorchRL's mask where the scenario has ``observation.action_mask`` on (as the trained policy
sees them when it is evaluated).

Counting: ``timesteps`` (or ``episodes`` × T × UAVs) are transitions over all UAVs, as for the
DQN and PPO; BenchMARL counts env steps of the whole team (frames), so it gets
``ceil(timesteps / n_uavs)`` frames, rounded up to whole collection batches (the run records
the transitions it took). ``n_envs`` env copies are stepped one after another (copy i first
reset with ``seed + i``); ``seed`` seeds BenchMARL too; ``device`` is the device of sampling,
training and the buffer. The settings each learner reads: :func:`experiment_config`.

A run folder gets what a DQN's or PPO's gets where it fits: ``model.zip`` (the actor, or the
agent Q-network without the mixer, as plain tensors and JSON: :func:`export_marl_model`;
evaluated by ``--policy learned`` without BenchMARL), ``learning_curve.csv`` (every finished
training episode), ``train_info.json``, and after evaluation ``report.md`` and the results.
BenchMARL's own folder (``benchmarl/``: its pickled configuration) has no logger output.
Not supported: ``resume`` (refused in one line: BenchMARL runs start afresh), checkpoints,
probes and keeping the best weights (the final weights are the model), networks other than
``mlp``, a family's varying team sizes in one run (``--n-uavs`` fixes one).
"""

from __future__ import annotations

import contextlib
import time
import warnings
from collections.abc import Iterator
from dataclasses import replace
from pathlib import Path
from typing import Any

from ..io import write_json
from .config import TrainConfig, training_overrides
from .learners import MARL_ON_POLICY, ppo_batch_size, ppo_rollout_steps
from .marl_net import marl_record
from .training_reward import training_reward
from .training_run import TrainingRun

__all__ = [
    "DEFAULT_NET_ARCH",
    "benchmarl_network",
    "check_marl_config",
    "experiment_config",
    "export_marl_model",
    "train_marl",
]

#: Hidden layers of the shared network when ``net_arch`` is None.
DEFAULT_NET_ARCH = [64, 64]


def check_marl_config(cfg: TrainConfig) -> None:
    """What a BenchMARL run cannot do, refused in one line (ValueError) before anything runs."""
    if cfg.resume:
        raise ValueError(
            f"resume: not supported for --algo {cfg.algo} (BenchMARL runs start afresh; "
            "train again without --resume)"
        )
    if cfg.net != "mlp":
        raise ValueError(f"net {cfg.net}: --algo {cfg.algo} trains an mlp only (use --net mlp)")


def _frames(run: TrainingRun) -> int:
    """BenchMARL's budget in frames (team env steps) for the run's budget in transitions."""
    return -(-run.budget // run.env.n_uavs)


def experiment_config(run: TrainingRun, folder: Path) -> Any:
    """BenchMARL's ``ExperimentConfig`` of a run (its own logging off, evaluation off).

    On-policy (MAPPO, IPPO): ``ppo_lr``, ``ppo_epochs`` (passes over each batch), a batch of
    ``ppo_n_steps`` × ``n_envs`` frames (default 4 episodes of every copy), minibatches of
    ``ppo_batch_size`` frames (default a quarter of the batch), ``ppo_max_grad_norm``.
    Off-policy (QMIX, VDN, IQL): ``lr``, a batch of one episode of every copy, one gradient
    step of ``batch_size`` frames per vector step, a replay memory of ``buffer_size`` /
    ``n_uavs`` frames, ``learning_starts`` / ``n_uavs`` random frames first, ε from
    ``exploration_initial_eps`` to ``exploration_final_eps`` over ``exploration_fraction`` of
    the frames, ``max_grad_norm``; soft target updates (BenchMARL's τ 0.005). Both: ``gamma``.
    """
    from benchmarl.experiment import ExperimentConfig

    cfg, slots, k = run.cfg, run.env.slots, run.env.n_uavs
    ec = ExperimentConfig.get_from_yaml()
    frames = _frames(run)
    common = {
        "sampling_device": run.device,
        "train_device": run.device,
        "buffer_device": run.device,
        "share_policy_params": True,
        "prefer_continuous_actions": False,
        "gamma": cfg.gamma,
        "max_n_frames": frames,
        "max_n_iters": None,
        "evaluation": False,
        "render": False,
        "loggers": [],
        "create_json": False,
        "save_folder": str(folder),
        "checkpoint_interval": 0,
        "checkpoint_at_end": False,
    }
    if cfg.algo in MARL_ON_POLICY:
        batch = ppo_rollout_steps(cfg, slots) * cfg.n_envs
        return replace(
            ec,
            **common,
            lr=cfg.ppo_lr,
            clip_grad_val=cfg.ppo_max_grad_norm,
            on_policy_collected_frames_per_batch=batch,
            on_policy_n_envs_per_worker=cfg.n_envs,
            on_policy_n_minibatch_iters=cfg.ppo_epochs,
            on_policy_minibatch_size=min(batch, ppo_batch_size(cfg, batch)),
        )
    batch = slots * cfg.n_envs
    return replace(
        ec,
        **common,
        lr=cfg.lr,
        clip_grad_val=cfg.max_grad_norm,
        off_policy_collected_frames_per_batch=batch,
        off_policy_n_envs_per_worker=cfg.n_envs,
        off_policy_n_optimizer_steps=slots,
        off_policy_train_batch_size=cfg.batch_size,
        off_policy_memory_size=max(batch, cfg.buffer_size // k),
        off_policy_init_random_frames=cfg.learning_starts // k,
        exploration_eps_init=cfg.exploration_initial_eps,
        exploration_eps_end=cfg.exploration_final_eps,
        exploration_anneal_frames=max(1, int(cfg.exploration_fraction * frames)),
    )


def _algorithm_config(cfg: TrainConfig) -> Any:
    """BenchMARL's configuration of ``cfg.algo`` (its defaults; PPO's fields where they map)."""
    from benchmarl.algorithms import IppoConfig, IqlConfig, MappoConfig, QmixConfig, VdnConfig

    configs = {
        "mappo": MappoConfig,
        "ippo": IppoConfig,
        "qmix": QmixConfig,
        "vdn": VdnConfig,
        "iql": IqlConfig,
    }
    algo = configs[cfg.algo].get_from_yaml()
    if cfg.algo in MARL_ON_POLICY:
        algo = replace(
            algo,
            clip_epsilon=cfg.clip_range,
            entropy_coef=cfg.ent_coef,
            critic_coef=cfg.vf_coef,
            lmbda=cfg.gae_lambda,
        )
    return algo


def _model_config(cfg: TrainConfig) -> Any:
    from benchmarl.models import MlpConfig
    from torch import nn

    arch = list(cfg.net_arch) if cfg.net_arch is not None else DEFAULT_NET_ARCH
    return replace(MlpConfig.get_from_yaml(), num_cells=arch, activation_class=nn.Tanh)


def benchmarl_network(experiment: Any) -> Any:
    """The shared network BenchMARL acts with: the actor (on-policy) or the agent Q-network
    (the first MLP of the collection policy; the critic and the mixer are not in it)."""
    from benchmarl.models import Mlp

    nets = [m for m in experiment.policy.modules() if isinstance(m, Mlp)]
    if len(nets) != 1:  # pragma: no cover - BenchMARL's policies hold one MLP
        raise RuntimeError(f"expected one MLP in BenchMARL's policy, found {len(nets)}")
    return nets[0]


def export_marl_model(experiment: Any, path: Path, meta: dict[str, Any]) -> Path:
    """Write the experiment's shared network to ``path`` (atomically) in the project's safe
    format: ``uavmulti.json`` (``meta`` with ``marl_network``) and its tensors, named as
    :class:`~uavmulti.rl.marl_net.MarlNet` has them."""
    from torch import nn

    from .artifacts import write_model_zip

    net = benchmarl_network(experiment).mlp.get_stateful_net(copy=True)
    linears = [m for m in net if isinstance(m, nn.Linear)]
    sizes = [linears[0].in_features, *(m.out_features for m in linears)]
    outputs = "logits" if meta["config"]["algo"] in MARL_ON_POLICY else "q_values"
    meta = {**meta, "marl_network": marl_record(sizes, "tanh", outputs)}
    state = {f"mlp.{k}": v.detach().cpu().clone().contiguous() for k, v in net.state_dict().items()}
    return write_model_zip(path, meta, state)


@contextlib.contextmanager
def _quiet(progress: bool) -> Iterator[None]:
    """BenchMARL's progress bar (tqdm) only with ``progress``; TorchRL's notices about its
    deprecations and batch rounding silenced (the run records the transitions it took)."""
    import functools
    import logging

    import benchmarl.experiment.experiment as bx

    bar, log = bx.tqdm, logging.getLogger("torchrl")
    level = log.level
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", category=DeprecationWarning)
        warnings.filterwarnings("ignore", message=".*total_frames .* is not exactly divisible")
        warnings.filterwarnings("ignore", message=".*No episode terminated this iteration")
        warnings.filterwarnings("ignore", message=".*init_random_frames .* is not exactly")
        bx.tqdm = functools.partial(bar, disable=not progress)
        log.setLevel(logging.WARNING)
        try:
            yield
        finally:
            bx.tqdm = bar
            log.setLevel(level)


def build_experiment(run: TrainingRun, sink: list[dict[str, Any]], callbacks: list[Any]) -> Any:
    """BenchMARL's ``Experiment`` of a resolved run (its folder under ``run.folder/benchmarl``)."""
    from benchmarl.experiment import Experiment

    from ..envs.coverage import CoverageParallelEnv
    from .marl_task import UavTask

    cfg = run.cfg
    over, scale = training_overrides(cfg), training_reward(cfg.reward).scale

    def make() -> CoverageParallelEnv:
        return CoverageParallelEnv(run.scenario, n_uavs=run.env.n_uavs, **over)

    task_cfg = {"slots": run.env.slots, "reward_scale": scale, "device": run.device}
    task = UavTask(run.env.scenario.name.replace("/", "_"), task_cfg, make, sink)
    folder = run.folder / "benchmarl"
    folder.mkdir(parents=True, exist_ok=True)
    return Experiment(
        task=task,
        algorithm_config=_algorithm_config(cfg),
        model_config=_model_config(cfg),
        critic_model_config=_model_config(cfg),
        seed=cfg.seed,
        config=experiment_config(run, folder),
        callbacks=callbacks,
    )


def train_marl(run: TrainingRun) -> tuple[list[dict[str, Any]], float]:
    """Train a BenchMARL learner on a resolved run (module docstring; checked by
    :func:`check_marl_config` first) and write its folder: ``(learning curve, seconds)``."""
    from . import checkpoints
    from .artifacts import model_metadata
    from .callbacks import write_curve
    from .device import torch_threads

    cfg = run.cfg
    if run.teams and len(set(run.teams)) > 1:
        raise ValueError(f"all_teams: --algo {cfg.algo} trains one team size (give --n-uavs)")
    meta = model_metadata(run.cfg, run.env, base=run.scenario, train_device=run.device)
    meta["network"] = None  # the SB3 record does not apply: ``marl_network`` describes it
    t0 = time.perf_counter()
    rng = checkpoints.global_rng_state()
    from .marl_task import CurveCallback

    sink: list[dict[str, Any]] = []
    curve = CurveCallback(sink, run.env.n_uavs)
    try:
        with _quiet(cfg.progress), torch_threads(cfg.threads):
            experiment = build_experiment(run, sink, [curve])
            experiment.run()
    finally:
        checkpoints.set_global_rng_state(rng)
    wall = time.perf_counter() - t0
    folder = run.folder
    done = int(experiment.total_frames) * run.env.n_uavs
    meta_final = {
        **meta,
        "episodes_done": len(curve.curve),
        "timesteps": done,
        "frames": int(experiment.total_frames),
        "best_probe": None,
        "kept_best": False,
        "final_probe": None,
        "train_wall_s": round(wall, 2),
    }
    export_marl_model(experiment, folder / "model.zip", meta_final)
    write_curve(folder / "learning_curve.csv", curve.curve)
    write_json(folder / "train_info.json", {**meta_final, "probes": [], "interrupted": False})
    return curve.curve, wall
