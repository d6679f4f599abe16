"""Training a DQN: :func:`build_model` (the vector env and the model) and :func:`train`.

The path: ``uavmulti.parallel_env`` -> SuperSuit (:mod:`uavmulti.rl.vec_env`) -> SB3 ``DQN``
(:mod:`uavmulti.rl.dqn`) with one network shared by all UAVs (the vector env has one entry per
UAV and env copy). SB3 counts ``learning_starts``, ``target_update_interval`` and ``eval_every``
in transitions over all UAVs and copies; ``train_freq`` counts vector steps. The budget is
``cfg.timesteps`` transitions, or ``cfg.episodes`` episodes of the scenario's T
(:func:`uavmulti.rl.config.training_budget`). The training env
gets the run's training reward (:mod:`uavmulti.rl.training_reward`); the probes see the
scenario as it is. ``cfg.device`` picks the torch device (:mod:`uavmulti.rl.device`).

A run folder (``runs/<scenario>__dqn-<net>__<seed>/`` or ``out``) gets ``model.zip`` (with
``uavmulti.json``, see :mod:`uavmulti.rl.artifacts`), ``checkpoints/``
(:mod:`uavmulti.rl.checkpoints`), ``learning_curve.csv``, ``train_info.json`` and ``tb/``
(TensorBoard, when installed). :func:`train` does not evaluate: its caller writes the figures and
the report (``uavmulti train`` and the ``train/`` scripts call
:func:`uavmulti.analysis.report.evaluate_and_report`).

Ctrl-C during training stops at the end of the current episode with a checkpoint (a second
Ctrl-C stops at once, keeping the last checkpoint); ``resume=True`` continues from the last
checkpoint exactly: the resumed run ends with the model an uninterrupted run would have made.
Resuming a finished run does nothing and says so.

Process state: for the duration of a run, torch uses ``cfg.threads`` threads and Ctrl-C is
caught (main thread only); SB3 seeds Python's, numpy's and torch's global generators. All of
these are put back as they were when :func:`train` returns or raises.
"""

from __future__ import annotations

import contextlib
import signal
import sys
import threading
import time
import warnings
from collections.abc import Iterator
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from stable_baselines3.common.logger import Logger
from stable_baselines3.common.utils import set_random_seed

from ..console import plural
from ..envs.coverage import CoverageParallelEnv
from ..envs.observations import identical_observations
from ..io import write_json
from . import checkpoints
from .artifacts import model_metadata, read_model_metadata, save_model
from .callbacks import RunCallback, StopTraining, write_curve
from .config import (
    TrainConfig,
    copy_teams,
    run_dir_for,
    scenario_overrides,
    training_budget,
    training_overrides,
)
from .device import resolve_device, torch_threads
from .dqn import UavDQN, new_dqn
from .networks import policy_kwargs_for
from .precheck import check_config
from .pretraining import demonstrations_of_a_resumed_run, learn_from_demonstrations
from .training_reward import training_reward
from .vec_env import make_vec_env

__all__ = [
    "TrainOutcome",
    "build_model",
    "identical_observation_warning",
    "run_training",
    "train",
]


@dataclass
class TrainOutcome:
    """What :func:`run_training` did. ``status``: ``finished`` (trained to the end now),
    ``interrupted`` (stopped with a checkpoint; resume to continue) or ``already_finished``
    (a resumed run that had ended before: nothing was done)."""

    run: Path
    status: str
    config: TrainConfig
    curve: list[dict[str, Any]] = field(default_factory=list)
    train_wall_s: float | None = None
    title: str = ""


def _probe_env(cfg: TrainConfig, n_uavs: int | None = None) -> CoverageParallelEnv:
    """An env of the scenario as it is (the run's overrides, not the training reward's) with
    ``n_uavs`` UAVs (None: ``cfg.n_uavs``, or the smallest of the copies' team sizes)."""
    team = n_uavs if n_uavs is not None else cfg.n_uavs
    if team is None and (teams := copy_teams(cfg)):
        team = min(teams)
    return CoverageParallelEnv(cfg.scenario, n_uavs=team, **scenario_overrides(cfg))


def _probe_envs(cfg: TrainConfig) -> list[CoverageParallelEnv]:
    """The probe episodes' envs: ``n_uavs`` each, or with ``all_teams`` the copies' team sizes
    in turn (probe i: the i-th size, cycled), so the kept weights serve every team size."""
    teams = copy_teams(cfg)
    sizes = sorted(set(teams)) if teams else [None]
    return [_probe_env(cfg, sizes[i % len(sizes)]) for i in range(cfg.probe_episodes)]


def _seed_everything(model: Any, seed: int) -> None:
    set_random_seed(seed)
    model.action_space.seed(seed)


def build_model(
    cfg: TrainConfig,
    seed: int | None = None,
    checkpoint: dict[str, Any] | None = None,
    tensorboard_log: str | None = None,
) -> tuple[Any, Any]:
    """The (new or checkpointed) DQN of ``cfg`` and its vector env: ``(model, venv)``.

    A new model: ``seed`` (default ``cfg.seed``) seeds the network, the replay sampling,
    ε-greedy and the env copies (copy i: seed + i). A checkpoint (from
    :func:`uavmulti.rl.checkpoints.load_checkpoint`, trusted input): the model, its replay buffer
    and every random generator as they were when it was saved. The model lives on
    ``cfg.device`` (resolved: a one-line ValueError for ``cuda`` without a GPU).
    """
    seed = cfg.seed if seed is None else seed
    device = resolve_device(cfg.device)
    env0 = _probe_env(cfg)
    space = env0.observation_space(env0.possible_agents[0])
    pkw = policy_kwargs_for(cfg.net, space, cfg.net_arch)
    if cfg.adam_fused:
        pkw["optimizer_kwargs"] = {"fused": True}
    venv = make_vec_env(
        cfg.scenario,
        cfg.n_uavs,
        cfg.n_envs,
        seed,
        training_overrides(cfg),
        reward_scale=training_reward(cfg.reward).scale,
        teams=copy_teams(cfg),
    )
    set_random_seed(seed)
    if checkpoint:
        with warnings.catch_warnings():
            # SB3 warns that n_steps is "ignored" on load: the saved replay_buffer_kwargs hold it
            warnings.filterwarnings("ignore", message=r".*n_steps=\d+` is ignored")
            model = UavDQN.load(
                checkpoint["model"], env=venv, device=device, tensorboard_log=tensorboard_log
            )
        model.double_q = cfg.double_q
        if checkpoint.get("replay_buffer") is not None:
            model.load_replay_buffer(checkpoint["replay_buffer"])
        checkpoints.restore_rng(model, checkpoint["rng"])
    else:
        model = new_dqn(cfg, venv, pkw, tensorboard_log, device=device)
        _seed_everything(model, seed)
    return model, venv


def identical_observation_warning(cfg: TrainConfig) -> str | None:
    """A one-line warning when several UAVs see identical observations at reset (a shared
    network would then move them as one); None otherwise."""
    env = _probe_env(cfg)
    if env.n_uavs < 2:
        return None
    obs, _ = env.reset(seed=cfg.seed)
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


def _finished_model(run: Path, total: int) -> dict[str, Any] | None:
    """The metadata of ``run/model.zip`` when it is the end of a run of ``total`` transitions."""
    path = run / "model.zip"
    if not path.is_file():
        return None
    try:
        meta = read_model_metadata(path)
    except ValueError:
        return None
    done = meta.get("timesteps")
    return meta if isinstance(done, int) and done >= total and "config" in meta else None


def train(cfg: TrainConfig) -> Path:
    """Train a DQN per ``cfg``; the run folder (``model.zip`` inside). See :func:`run_training`."""
    return run_training(cfg).run


def run_training(cfg: TrainConfig) -> TrainOutcome:
    """Train (or resume) a DQN per ``cfg`` and say how it ended (:class:`TrainOutcome`).

    Bad input (configuration, scenario, a resume folder that does not match its ``state.json``
    or whose settings differ) raises a one-line ValueError.
    """
    cfg = check_config(cfg)  # every check before any work: one-line ValueErrors
    if cfg.timesteps is None:
        # no more copies than episodes; the budget rounds up to whole rounds of the copies
        cfg = replace(cfg, n_envs=min(cfg.n_envs, cfg.episodes))
    with _process_state(cfg.threads):
        return _run(cfg)


def _run(cfg: TrainConfig) -> TrainOutcome:
    t0 = time.perf_counter()
    run = run_dir_for(cfg)
    env0 = _probe_env(cfg)  # validates the scenario and overrides first: one-line errors
    title = f"{env0.scenario.name}: dqn-{cfg.net}"
    total = training_budget(cfg, env0.slots, env0.n_uavs)

    state: dict[str, Any] = {}
    if cfg.resume:
        done = _finished_model(run, total)
        if done is not None:
            checkpoints.check_resume_config(done["config"], cfg, run)
            print(
                f"resume: {run} already finished ({plural(done.get('episodes_done') or 0, 'episode')}, "
                f"{plural(done['timesteps'], 'transition')}); nothing to do",
                file=sys.stderr,
            )
            return TrainOutcome(run, "already_finished", cfg, title=title)
        loaded = checkpoints.load_checkpoint(run)
        if loaded is None:
            print(
                f"resume: no checkpoint in {run / 'checkpoints'}; starting afresh", file=sys.stderr
            )
        else:
            checkpoints.check_resume_config(loaded["config"], cfg, run)
            state = loaded
    warning = identical_observation_warning(cfg)
    if warning:
        print(warning, file=sys.stderr)
    meta = model_metadata(cfg, env0, train_device=resolve_device(cfg.device))
    tb = None
    if cfg.tensorboard:
        try:
            import tensorboard  # noqa: F401

            tb = str(run / "tb")
        except ImportError:
            tb = None
    demo_info = resumed_demos = None
    if state and cfg.demo_episodes:  # before the checkpoint restores every generator
        scratch, scratch_venv = build_model(cfg)
        resumed_demos, demo_info = demonstrations_of_a_resumed_run(cfg, scratch, env0.n_uavs)
        scratch_venv.close()
        del scratch
    model, venv = build_model(cfg, checkpoint=state or None, tensorboard_log=tb)
    if state:
        print(
            f"resume: continuing {run} from episode {state['episodes_done']} "
            f"({plural(int(model.num_timesteps), 'transition')})",
            file=sys.stderr,
        )
    if resumed_demos is not None:
        model.use_demonstrations(resumed_demos, cfg.demo_batch, cfg.demo_margin, cfg.demo_weight)
    elif not state:
        demo_info = learn_from_demonstrations(cfg, model, env0.n_uavs)
    run.mkdir(parents=True, exist_ok=True)  # everything checked and built: the folder is used now
    cb = RunCallback(
        cfg,
        state,
        save=lambda c: checkpoints.save_checkpoint(cfg, run, model, meta, c),
        probe_envs=lambda: _probe_envs(cfg),
    )
    remaining = max(total - int(model.num_timesteps), 0)
    finished = True
    try:
        with warnings.catch_warnings(), _graceful_ctrl_c(cb):
            warnings.filterwarnings("ignore", message=".*render_mode.*")
            if remaining > 0:
                model.learn(
                    total_timesteps=remaining,
                    callback=cb,
                    log_interval=10,
                    tb_log_name="dqn",
                    reset_num_timesteps=not state,
                )
            else:  # the checkpoint is the end of training: only the final steps are left
                model.set_logger(Logger(folder=None, output_formats=[]))
                cb.init_callback(model)
    except StopTraining:
        finished = False
    except KeyboardInterrupt:
        last = cb.last_checkpoint or (
            run / "checkpoints"
            if (run / "checkpoints" / checkpoints.STATE_NAME).is_file()
            else None
        )
        where = f"the last checkpoint ({last}) is kept" if last else "no checkpoint was written"
        print(f"interrupted at once: {where}", file=sys.stderr)
        venv.close()
        raise
    finally:
        cb.close_bar()
    train_wall = time.perf_counter() - t0
    final_probe = None
    if finished:
        if cfg.checkpoint_every and remaining > 0:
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
    save_model(model, run / "model.zip", meta_final)
    write_curve(run / "learning_curve.csv", cb.curve)
    interrupted = not finished or cb.stop_requested
    write_json(
        run / "train_info.json", {**meta_final, "probes": cb.probes, "interrupted": interrupted}
    )
    venv.close()
    if interrupted and not finished:
        ck = cb.last_checkpoint or run / "checkpoints"
        print(f"interrupted: checkpoint saved to {ck}; continue with --resume (run folder {run})")
    elif interrupted:
        print(f"interrupted after the last episode: {run / 'model.zip'} is complete")
    return TrainOutcome(
        run,
        "interrupted" if interrupted else "finished",
        cfg,
        curve=cb.curve,
        train_wall_s=train_wall,
        title=title,
    )
