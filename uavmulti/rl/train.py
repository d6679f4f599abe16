"""Training a DQN or PPO: :func:`train_run` (train or resume and say how it ended), :func:`train`
(the same, the run folder only) and :func:`build_model` (the vector env and the model).

The path: ``uavmulti.parallel_env`` -> SuperSuit (:mod:`uavmulti.rl.vec_env`) -> SB3 ``DQN``
(:mod:`uavmulti.rl.dqn`) with one network shared by all UAVs (the vector env has one entry per
UAV and env copy). SB3 counts ``learning_starts``, ``target_update_interval`` and ``eval_every``
in transitions over all UAVs and copies; ``train_freq`` counts vector steps. The budget is
``cfg.timesteps`` transitions, or ``cfg.episodes`` episodes of the scenario's T
(:func:`uavmulti.rl.config.training_budget`). ``cfg.algo`` ``ppo`` trains SB3's PPO instead
(:mod:`uavmulti.rl.ppo`; ``maskable_ppo``: :mod:`uavmulti.rl.maskable`) on the same vector
env, with the same probes, checkpoints, resume and run folder (demonstrations: DQN only). The training env
gets the run's training reward (:mod:`uavmulti.rl.training_reward`); the probes see the
scenario as it is. ``cfg.device`` picks the torch device (:mod:`uavmulti.rl.device`).

A run folder (``runs/<scenario>__<algo>-<net>__<seed>/`` or ``out``) gets ``model.zip`` (with
``uavmulti.json``, see :mod:`uavmulti.rl.artifacts`), ``checkpoints/``
(:mod:`uavmulti.rl.checkpoints`), ``learning_curve.csv``, ``train_info.json``, ``tb/``
(TensorBoard, when installed) and, for a run that learns from a planner, ``demonstrations.npz``
(:mod:`uavmulti.rl.demo_store`: what a resume reads instead of planning again). :func:`train_run` does not evaluate: its caller writes the figures
and the report (``uavmulti train`` and the ``train/`` scripts call
:func:`uavmulti.cli.train_args.train_and_report`).

A run is resolved once (:func:`uavmulti.rl.training_run.resolve_run`: scenario, team sizes,
budget, device, folder, probe envs) and then goes through four phases that read it: resume (the
checkpoint, or the end of a finished run), demonstrations (collected, pre-trained on and kept in
the folder, or read back by a resumed run), learning (SB3's loop under the Ctrl-C handler) and finishing (the last probe,
the kept weights, ``model.zip``, the curve, ``train_info.json``).

Ctrl-C during training stops at the end of the current episode with a checkpoint (a second
Ctrl-C stops at once, keeping the last checkpoint); ``resume=True`` continues from the last
checkpoint exactly: the resumed run ends with the model an uninterrupted run would have made.
Resuming a finished run does nothing and says so.

Process state: for the duration of a run, torch uses ``cfg.threads`` threads and Ctrl-C is
caught (main thread only); SB3 seeds Python's, numpy's and torch's global generators. All of
these are put back as they were when :func:`train_run` returns or raises.
"""

from __future__ import annotations

import contextlib
import signal
import sys
import threading
import time
import warnings
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from stable_baselines3.common.logger import Logger
from stable_baselines3.common.utils import set_random_seed

from ..console import plural
from ..envs.observations import identical_observations
from ..io import write_json
from . import checkpoints
from .artifacts import model_metadata, read_model_metadata, save_model
from .callbacks import RunCallback, StopTraining, write_curve
from .config import TrainConfig, training_overrides
from .demo_store import (
    DEMOS_NAME,
    DemonstrationFileError,
    load_demonstrations,
    save_demonstrations,
)
from .demonstrations import Demonstrations
from .device import torch_threads
from .dqn import UavDQN, new_dqn
from .learners import MARL_ALGOS, SB3_PPO
from .networks import policy_kwargs_for
from .ppo import UavPPO, new_ppo
from .ppo_learners import learner_env, ppo_class
from .pretraining import demonstrations_of_a_resumed_run, learn_from_demonstrations
from .training_reward import training_reward
from .training_run import TrainingRun, resolve_run
from .vec_env import make_vec_env

__all__ = [
    "TrainOutcome",
    "build_model",
    "identical_observation_warning",
    "train",
    "train_run",
]


@dataclass
class TrainOutcome:
    """What :func:`train_run` did. ``status``: ``finished`` (trained to the end now),
    ``interrupted`` (stopped with a checkpoint; resume to continue) or ``already_finished``
    (a resumed run that had ended before: nothing was done)."""

    run: Path
    status: str
    config: TrainConfig
    curve: list[dict[str, Any]] = field(default_factory=list)
    train_wall_s: float | None = None
    title: str = ""


def _seed_everything(model: Any, seed: int) -> None:
    set_random_seed(seed)
    model.action_space.seed(seed)


def build_model(
    run: TrainingRun | TrainConfig,
    seed: int | None = None,
    checkpoint: dict[str, Any] | None = None,
    tensorboard_log: str | None = None,
) -> tuple[Any, Any]:
    """The (new or checkpointed) model of a run (``cfg.algo``) and its vector env:
    ``(model, venv)``.

    ``run``: a resolved run, or a configuration to resolve (:func:`resolve_run`). A new model:
    ``seed`` (default ``cfg.seed``) seeds the network, the replay sampling, ε-greedy and the env
    copies (copy i: seed + i). A checkpoint (from :func:`uavmulti.rl.checkpoints.load_checkpoint`,
    trusted input): the model, its replay buffer and every random generator as they were when it
    was saved. The model lives on the run's device.
    """
    if isinstance(run, TrainConfig):
        run = resolve_run(run)
    cfg = run.cfg
    seed = cfg.seed if seed is None else seed
    space = run.env.observation_space(run.env.possible_agents[0])
    pkw = policy_kwargs_for(cfg.net, space, cfg.net_arch)
    if cfg.adam_fused:
        pkw["optimizer_kwargs"] = {"fused": True}
    venv = make_vec_env(
        run.scenario,
        cfg.n_uavs,
        cfg.n_envs,
        seed,
        training_overrides(cfg),
        reward_scale=training_reward(cfg.reward).scale,
        teams=list(run.teams) if run.teams else None,
    )
    set_random_seed(seed)
    if cfg.algo in SB3_PPO:
        venv = learner_env(cfg.algo, venv)
        return _build_ppo(run, venv, pkw, seed, checkpoint, tensorboard_log), venv
    if checkpoint:
        with warnings.catch_warnings():
            # SB3 warns that n_steps is "ignored" on load: the saved replay_buffer_kwargs hold it
            warnings.filterwarnings("ignore", message=r".*n_steps=\d+` is ignored")
            model = UavDQN.load(
                checkpoint["model"], env=venv, device=run.device, tensorboard_log=tensorboard_log
            )
        model.double_q = cfg.double_q
        if checkpoint.get("replay_buffer") is not None:
            model.load_replay_buffer(checkpoint["replay_buffer"])
        checkpoints.restore_rng(model, checkpoint["rng"])
    else:
        model = new_dqn(cfg, venv, pkw, tensorboard_log, device=run.device)
        _seed_everything(model, seed)
    return model, venv


def _build_ppo(
    run: TrainingRun,
    venv: Any,
    pkw: dict[str, Any],
    seed: int,
    checkpoint: dict[str, Any] | None,
    tensorboard_log: str | None,
) -> UavPPO:
    """:func:`build_model`'s PPO or MaskablePPO: new (seeded) or the checkpoint's, generators too."""
    if checkpoint:
        model = ppo_class(run.cfg.algo).load(
            checkpoint["model"], env=venv, device=run.device, tensorboard_log=tensorboard_log
        )
        checkpoints.restore_rng(model, checkpoint["rng"])
        return model
    cls, slots = ppo_class(run.cfg.algo), run.env.slots
    model = new_ppo(run.cfg, venv, pkw, tensorboard_log, slots, run.device, cls)
    _seed_everything(model, seed)
    return model


def identical_observation_warning(run: TrainingRun | TrainConfig) -> str | None:
    """A one-line warning when several UAVs see identical observations at reset (a shared
    network would then move them as one); None otherwise."""
    if isinstance(run, TrainConfig):
        run = resolve_run(run)
    env = run.probe_env()
    if env.n_uavs < 2:
        return None
    obs, _ = env.reset(seed=run.cfg.seed)
    pairs = identical_observations(obs)
    if not pairs:
        return None
    alike = sorted({a for pair in pairs for a in pair}, key=env.possible_agents.index)
    return (
        f"warning: {', '.join(alike)} see identical observations at reset "
        f"({env.scenario.name}, observation {env.scenario.observation.mode!r}); the shared "
        "network will move them as one: use an observation that tells them apart "
        "(e.g. --obs team)"
    )


@contextlib.contextmanager
def _process_state(threads: int) -> Iterator[None]:
    """torch threads for the run; the global generators and thread count put back after."""
    rng = checkpoints.global_rng_state()
    try:
        with torch_threads(threads):
            yield
    finally:
        checkpoints.set_global_rng_state(rng)


@contextlib.contextmanager
def _graceful_ctrl_c(cb: RunCallback) -> Iterator[None]:
    """First Ctrl-C: stop at the next clean point with a checkpoint; second: stop at once."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum: int, frame: Any) -> None:
        if cb.stop_requested:
            raise KeyboardInterrupt
        cb.request_stop()
        print(
            "stopping after this episode with a checkpoint (Ctrl-C again: stop at once)",
            file=sys.stderr,
            flush=True,
        )

    previous = signal.signal(signal.SIGINT, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def _finished_model(folder: Path, total: int) -> dict[str, Any] | None:
    """The metadata of ``folder/model.zip`` when it is the end of a run of ``total`` transitions."""
    path = folder / "model.zip"
    if not path.is_file():
        return None
    try:
        meta = read_model_metadata(path)
    except ValueError:
        return None
    done = meta.get("timesteps")
    return meta if isinstance(done, int) and done >= total and "config" in meta else None


def train(cfg: TrainConfig) -> Path:
    """Train a model per ``cfg``; the run folder (``model.zip`` inside). See :func:`train_run`."""
    return train_run(cfg).run


def train_run(cfg: TrainConfig) -> TrainOutcome:
    """Train (or resume) a model per ``cfg`` and say how it ended (:class:`TrainOutcome`).

    Bad input (configuration, scenario, a resume folder that does not match its ``state.json``
    or whose settings differ) raises a one-line ValueError.
    """
    if cfg.algo in MARL_ALGOS:  # BenchMARL's learners (the ``marl`` extra)
        from .marl import check_marl_config, train_marl

        check_marl_config(cfg)
        run = resolve_run(cfg)
        warning = identical_observation_warning(run)
        if warning:
            print(warning, file=sys.stderr)
        curve, wall = train_marl(run)
        return TrainOutcome(run.folder, "finished", run.cfg, curve, wall, run.title)
    run = resolve_run(cfg)
    with _process_state(run.cfg.threads):
        return _phases(run)


@dataclass
class _Resumed:
    """What the resume phase found: the checkpoint's state (empty: start afresh), or the
    metadata of a run that had finished."""

    state: dict[str, Any] = field(default_factory=dict)
    finished: dict[str, Any] | None = None


def _resume(run: TrainingRun) -> _Resumed:
    """Phase 1: the checkpoint of the run folder to continue from (``resume`` only)."""
    cfg, folder = run.cfg, run.folder
    if not cfg.resume:
        return _Resumed()
    done = _finished_model(folder, run.budget)
    if done is not None:
        checkpoints.check_resume_config(done["config"], cfg, folder)
        return _Resumed(finished=done)
    loaded = checkpoints.load_checkpoint(folder)
    if loaded is None:
        print(
            f"resume: no checkpoint in {folder / 'checkpoints'}; starting afresh", file=sys.stderr
        )
        return _Resumed()
    checkpoints.check_resume_config(loaded["config"], cfg, folder)
    return _Resumed(state=loaded)


def _tensorboard_folder(run: TrainingRun) -> str | None:
    if not run.cfg.tensorboard:
        return None
    try:
        import tensorboard  # noqa: F401
    except ImportError:
        return None
    return str(run.folder / "tb")


def _model_and_demonstrations(
    run: TrainingRun, state: dict[str, Any]
) -> tuple[UavDQN | UavPPO, Any, dict[str, Any] | None]:
    """Phase 2: the model (new, or the checkpoint's ``state``) with its demonstrations: a fresh
    run learns from the planner; a resumed run gets the demonstrations it had, rebuilt before
    the checkpoint restores every generator. ``(model, venv, what the demonstrations did)``."""
    cfg = run.cfg
    demos, info = None, None
    if state and cfg.demo_episodes:
        demos, info = _stored_demonstrations(run)
        if demos is None:
            demos, info = demonstrations_of_a_resumed_run(
                cfg, run.demo_teams, lambda: _scratch(run)
            )
            _store_demonstrations(run, demos, info)
    model, venv = build_model(
        run, checkpoint=state or None, tensorboard_log=_tensorboard_folder(run)
    )
    if state:
        print(
            f"resume: continuing {run.folder} from episode {state['episodes_done']} "
            f"({plural(int(model.num_timesteps), 'transition')})",
            file=sys.stderr,
        )
    if demos is not None:
        model.use_demonstrations(demos, cfg.demo_batch, cfg.demo_margin, cfg.demo_weight)
    elif not state and cfg.algo == "dqn":
        info = learn_from_demonstrations(cfg, model, run.demo_teams)
    return model, venv, info


def _stored_demonstrations(
    run: TrainingRun,
) -> tuple[Demonstrations | None, dict[str, Any] | None]:
    """The demonstrations a resumed run kept in its folder (:mod:`uavmulti.rl.demo_store`), or
    ``(None, None)``: no file, or one it cannot use (said in one line: they are collected again)."""
    try:
        stored = load_demonstrations(run.folder, run.cfg)
    except DemonstrationFileError as exc:
        print(f"resume: {exc}; collecting the demonstrations again", file=sys.stderr)
        return None, None
    if stored is None:
        return None, None
    print(f"resume: demonstrations read from {run.folder / DEMOS_NAME}", file=sys.stderr)
    return stored


def _store_demonstrations(
    run: TrainingRun, demos: Demonstrations | None, info: dict[str, Any] | None
) -> None:
    """Keep the demonstrations just collected in the run folder, for a resume."""
    if demos is not None:
        save_demonstrations(run.folder, demos, info, run.cfg)


def _scratch(run: TrainingRun) -> UavDQN:
    """A model built afresh from the run's seed (its vector env closed): a resumed run replays
    its DAgger rounds on it."""
    model, venv = build_model(run)
    venv.close()
    return model


def _learn(
    run: TrainingRun, model: UavDQN | UavPPO, venv: Any, cb: RunCallback, fresh: bool
) -> bool:
    """Phase 3: SB3's loop until the budget is spent (True) or a stop request (False); a second
    Ctrl-C ends it at once (KeyboardInterrupt, the last checkpoint kept)."""
    remaining = max(run.budget - int(model.num_timesteps), 0)
    try:
        with warnings.catch_warnings(), _graceful_ctrl_c(cb):
            warnings.filterwarnings("ignore", message=".*render_mode.*")
            if remaining > 0:
                model.learn(
                    total_timesteps=remaining,
                    callback=cb,
                    log_interval=10,
                    tb_log_name=run.cfg.algo,
                    reset_num_timesteps=fresh,
                )
            else:  # the checkpoint is the end of training: only the final steps are left
                model.set_logger(Logger(folder=None, output_formats=[]))
                cb.init_callback(model)
    except StopTraining:
        return False
    except KeyboardInterrupt:
        ckpts = run.folder / "checkpoints"
        last = cb.last_checkpoint or (ckpts if (ckpts / checkpoints.STATE_NAME).is_file() else None)
        where = f"the last checkpoint ({last}) is kept" if last else "no checkpoint was written"
        print(f"interrupted at once: {where}", file=sys.stderr)
        venv.close()
        raise
    finally:
        cb.close_bar()
    return True


def _finish(
    run: TrainingRun,
    model: UavDQN | UavPPO,
    cb: RunCallback,
    meta: dict[str, Any],
    demo_info: dict[str, Any] | None,
    finished: bool,
    trained: bool,
    train_wall: float,
) -> bool:
    """Phase 4: the last checkpoint and probe, the kept weights, ``model.zip``, the curve and
    ``train_info.json``; whether the run was interrupted (``trained``: steps were taken now)."""
    cfg, folder = run.cfg, run.folder
    final_probe = None
    if finished:
        if cfg.checkpoint_every and trained:
            cb.save_checkpoint()
        if cfg.eval_every:
            cb.probe()  # the last weights get their probe too
            final_probe = cb.probes[-1]
    if cfg.keep_best and cb.best_state is not None:
        model.policy.load_state_dict(cb.best_state)
    meta_final = {
        **meta,
        "episodes_done": len(cb.curve),
        "timesteps": int(model.num_timesteps),
        "best_probe": cb.best if cb.best_state is not None else None,
        "kept_best": bool(cfg.keep_best and cb.best_state is not None),
        "final_probe": final_probe,
        "train_wall_s": round(train_wall, 2),
        **({"demonstrations": demo_info} if demo_info else {}),
    }
    save_model(model, folder / "model.zip", meta_final)
    write_curve(folder / "learning_curve.csv", cb.curve)
    interrupted = not finished or cb.stop_requested
    write_json(
        folder / "train_info.json",
        {**meta_final, "probes": cb.probes, "interrupted": interrupted},
    )
    if interrupted and not finished:
        ck = cb.last_checkpoint or folder / "checkpoints"
        print(
            f"interrupted: checkpoint saved to {ck}; continue with --resume (run folder {folder})"
        )
    elif interrupted:
        print(f"interrupted after the last episode: {folder / 'model.zip'} is complete")
    return interrupted


def _phases(run: TrainingRun) -> TrainOutcome:
    t0 = time.perf_counter()
    cfg, folder = run.cfg, run.folder
    resumed = _resume(run)
    if resumed.finished is not None:
        done = resumed.finished
        print(
            f"resume: {folder} already finished ({plural(done.get('episodes_done') or 0, 'episode')}, "
            f"{plural(done['timesteps'], 'transition')}); nothing to do",
            file=sys.stderr,
        )
        return TrainOutcome(folder, "already_finished", cfg, title=run.title)
    state = resumed.state
    warning = identical_observation_warning(run)
    if warning:
        print(warning, file=sys.stderr)
    meta = model_metadata(cfg, run.env, base=run.scenario, train_device=run.device)
    model, venv, demo_info = _model_and_demonstrations(run, state)
    folder.mkdir(parents=True, exist_ok=True)  # all checked and built: the folder is used now
    if not state and isinstance(model, UavDQN):
        _store_demonstrations(run, model.demos, demo_info)
    cb = RunCallback(
        cfg,
        state,
        save=lambda c: checkpoints.save_checkpoint(cfg, folder, model, meta, c),
        probe_envs=run.probe_envs,
    )
    trained = run.budget > int(model.num_timesteps)
    finished = _learn(run, model, venv, cb, fresh=not state)
    train_wall = time.perf_counter() - t0
    interrupted = _finish(run, model, cb, meta, demo_info, finished, trained, train_wall)
    venv.close()
    return TrainOutcome(
        folder,
        "interrupted" if interrupted else "finished",
        cfg,
        curve=cb.curve,
        train_wall_s=train_wall,
        title=run.title,
    )
