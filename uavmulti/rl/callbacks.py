"""What happens during training besides learning: the learning curve, probes, checkpoints, a bar.

:class:`RunCallback` (an SB3 callback) appends one learning-curve row per finished training
episode (from the episode metrics :mod:`uavmulti.rl.vec_env` puts in the infos), probes the
greedy policy every ``eval_every`` transitions on fixed seeds (:func:`probe_policy`) and keeps
the best weights, and asks for checkpoints.

Checkpoints are written only at a *clean point*: at the start of a rollout that follows the last
slot of an episode (of any env copy), when SB3 has stored that slot's transitions, taken its
gradient steps and reset the copies that ended, and before any action of the next slot. Copies
whose episodes have the same length end together; where T varies (a scenario family) the
others are in the middle of an episode, which a resumed run replays from the copy's reset
record and its actions so far (:mod:`uavmulti.rl.vec_env`). A learner without a replay buffer
(PPO) has learned from all it collected when a rollout starts, so the start of every rollout is
a clean point, whether or not an episode just ended. A run resumed from there continues
as if it had never stopped (see :mod:`uavmulti.rl.checkpoints`). A stop request
(:meth:`RunCallback.request_stop`, e.g. from Ctrl-C) is served at the next clean point: a
checkpoint, then :class:`StopTraining`. Nothing here assumes a fixed T: the curve has a row
per finished episode, the probes run each episode to its end, and the progress report counts
episodes (a budget in episodes) or transitions (a budget in ``timesteps``): a bar on a
terminal, plain lines in a pipe or a log (:func:`uavmulti.console.progress_bar`).

The learning curve is a CSV (:data:`CURVE_FIELDS`), written by :func:`write_curve` and read back
exactly by :func:`read_curve`.
"""

from __future__ import annotations

import copy
import csv
import io
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback

from ..console import Progress, progress_bar
from ..envs.coverage import CoverageParallelEnv
from ..io import atomic_write_text
from ..sim.metrics import avg_delay, first_cover_counts
from .config import KEEP_BEST_BY, TrainConfig
from .greedy import TeamDecoding, q_values
from .learners import MASKED_ALGOS
from .vec_env import EPISODE_KEY

__all__ = [
    "CURVE_FIELDS",
    "RunCallback",
    "StopTraining",
    "probe_policy",
    "read_curve",
    "write_curve",
]

#: Columns of ``learning_curve.csv``: one row per finished training episode.
CURVE_FIELDS = ("episode", "timesteps", "distinct_users", "avg_delay", "fairness", "epsilon")


def better_probe(res: dict[str, Any], best: dict[str, Any], keep_best_by: str) -> bool:
    """Whether probe ``res`` beats ``best`` (the best so far; one without the figure, such as
    the start's, is beaten by any) on the figure ``keep_best_by`` names
    (:data:`~uavmulti.rl.config.KEEP_BEST_BY`); a tie keeps the earlier probe."""
    key = KEEP_BEST_BY[keep_best_by]
    return bool(res[key] > best.get(key, -math.inf))


class StopTraining(Exception):
    """Raised by :class:`RunCallback` at a clean point after a stop request (checkpoint saved)."""


def probe_policy(
    q_net: Any,
    envs: list[CoverageParallelEnv],
    seeds: list[int],
    masked: bool = False,
    team_decode: str = "argmax",
) -> dict[str, float]:
    """Run one deterministic (argmax-Q) episode per env and seed in lockstep, each until its
    episode ends (T may differ between the envs), one batched forward per slot over the envs
    still running; mean distinct users, Pr(U = N) (each episode's own N) and mean
    first-coverage delay, and the mean share of each episode's users covered (``users_share``).
    ``masked``: the argmax over each UAV's legal actions (a learner
    that acts among them only, :data:`~uavmulti.rl.learners.MASKED_ALGOS`). ``team_decode``
    ``distinct``: each env's team decodes its rows of the forward pass together
    (:class:`~uavmulti.rl.greedy.TeamDecoding`)."""
    obs = [env.reset(seed=s)[0] for env, s in zip(envs, seeds, strict=True)]
    decoders = [TeamDecoding(team_decode) for _ in envs]
    device = next(q_net.parameters()).device
    was_training = q_net.training
    q_net.train(False)
    running = [j for j, env in enumerate(envs) if env.agents]
    while running:
        batch = np.stack([obs[j][a] for j in running for a in envs[j].agents])
        masks = None
        if masked:
            masks = np.stack([envs[j].action_mask(a) for j in running for a in envs[j].agents])
        q = q_values(q_net, batch, device, masks)
        parts, i = [], 0
        for j in running:
            agents = envs[j].agents
            parts.append(decoders[j].actions(q[i : i + len(agents)], envs[j], agents))
            i += len(agents)
        acts = np.concatenate(parts)
        i = 0
        for j in running:
            agents = envs[j].agents
            obs[j] = envs[j].step({a: int(acts[i + m]) for m, a in enumerate(agents)})[0]
            i += len(agents)
        running = [j for j in running if envs[j].agents]
    q_net.train(was_training)
    users = [env.world.distinct_users for env in envs]
    delays = [avg_delay(first_cover_counts(env.world.newly)) for env in envs]
    finite = [d for d in delays if not math.isnan(d)]
    return {
        "distinct_users": float(np.mean(users)),
        "users_share": float(
            np.mean([u / env.n_users for u, env in zip(users, envs, strict=True)])
        ),
        "p_all_users": float(
            np.mean([u == env.n_users for u, env in zip(users, envs, strict=True)])
        ),
        "avg_delay": float(np.mean(finite)) if finite else math.nan,
    }


class RunCallback(BaseCallback):
    """Learning curve, probes with keep-best, checkpoints at clean points, a progress bar.

    ``state`` is what a checkpoint restored (``curve``, ``best``, ``best_state``, ``probes``,
    ``next_probe``, ``next_ckpt``; empty for a fresh run). ``save`` writes a checkpoint of the
    callback's model and state and returns its path. ``probe_envs`` builds the probe envs.
    """

    def __init__(
        self,
        cfg: TrainConfig,
        state: dict[str, Any],
        save: Callable[[RunCallback], Path],
        probe_envs: Callable[[], list[CoverageParallelEnv]],
    ) -> None:
        super().__init__(verbose=0)
        self.cfg = cfg
        self._save = save
        self.curve: list[dict[str, Any]] = list(state.get("curve", []))
        self.best: dict[str, Any] = state.get("best") or {"distinct_users": -math.inf}
        self.best_state: dict[str, Any] | None = state.get("best_state")
        self.probes: list[dict[str, Any]] = list(state.get("probes", []))
        every = cfg.checkpoint_every
        default_ckpt = (len(self.curve) // every + 1) * every if every else math.inf
        self.next_ckpt: float = state.get("next_ckpt") or default_ckpt
        self.next_probe: float | None = state.get("next_probe")
        self.probe_envs = probe_envs() if cfg.eval_every else []
        self.at_boundary = True  # no action taken since an episode ended (or the start)
        self.ckpt_due = False
        self.stop_requested = False
        self.last_checkpoint: Path | None = None
        self.bar: Progress | None = None

    # ------------------------------------------------------------ SB3 hooks
    def _on_training_start(self) -> None:
        cfg = self.cfg
        if cfg.eval_every and cfg.pretrain_steps and not self.probes:
            self.probe()  # the pre-trained weights compete for the kept model too
        if self.next_probe is None:
            self.next_probe = (
                (self.model.num_timesteps // cfg.eval_every + 1) * cfg.eval_every
                if cfg.eval_every
                else math.inf
            )
        if cfg.progress:
            in_steps = cfg.timesteps is not None
            self.bar = progress_bar(
                total=cfg.timesteps if in_steps else cfg.episodes,
                initial=int(self.model.num_timesteps) if in_steps else len(self.curve),
                unit="transition" if in_steps else "episode",
                desc=f"{cfg.algo}-{cfg.net}",
            )

    def _on_training_end(self) -> None:
        self.close_bar()

    def _on_rollout_start(self) -> None:
        # a learner without a replay buffer (PPO) has used up its rollout: any start is clean
        clean = self.at_boundary or self.model.replay_buffer is None
        if clean and (self.ckpt_due or self.stop_requested):
            self.ckpt_due = False
            self.save_checkpoint()
            if self.stop_requested:
                raise StopTraining

    def _on_step(self) -> bool:
        cfg = self.cfg
        dones = self.locals.get("dones")
        ended = dones is not None and bool(dones.any())
        self.at_boundary = ended
        if ended:
            self._record_episodes()
        assert self.next_probe is not None
        if self.num_timesteps >= self.next_probe:
            self.next_probe += cfg.eval_every
            if self.num_timesteps >= self.model.learning_starts:
                self.probe()
        if len(self.curve) >= self.next_ckpt:
            self.next_ckpt += cfg.checkpoint_every
            self.ckpt_due = True
        return True

    # ------------------------------------------------------------ the work
    def _record_episodes(self) -> None:
        eps = float(self.model.exploration_rate)
        for info in self.locals["infos"]:
            ep = info.get(EPISODE_KEY)
            if ep is None:
                continue
            row = {
                "episode": len(self.curve) + 1,
                "timesteps": self.num_timesteps,
                **ep,
                "epsilon": eps,
            }
            self.curve.append(row)
            self.logger.record("uavmulti/distinct_users", ep["distinct_users"])
            if self.bar is not None and self.cfg.timesteps is None:
                self.bar.update(1)
        if self.bar is not None and self.cfg.timesteps is not None:
            self.bar.update(self.num_timesteps - self.bar.n)
        if self.bar is not None and self.curve:
            last = [r["distinct_users"] for r in self.curve[-20:]]
            post = {"users": f"{np.mean(last):.1f}", "eps": f"{eps:.2f}"}
            if self.best_state is not None:
                post["best"] = f"{self.best['distinct_users']:.1f}"
            self.bar.set_postfix(post, refresh=False)

    def probe(self) -> None:
        """Probe the greedy policy; keep its weights if it beats the best probe so far."""
        cfg = self.cfg
        seeds = [cfg.probe_seed + i for i in range(len(self.probe_envs))]
        masked = cfg.algo in MASKED_ALGOS
        res: dict[str, Any] = probe_policy(
            self.model.q_net, self.probe_envs, seeds, masked, cfg.team_decode
        )
        res["timesteps"] = int(self.model.num_timesteps)
        res["episode"] = len(self.curve)
        self.probes.append(res)
        self.logger.record("uavmulti/probe_distinct_users", res["distinct_users"])
        if better_probe(res, self.best, cfg.keep_best_by):
            self.best = res
            self.best_state = copy.deepcopy(self.model.policy.state_dict())

    def request_stop(self) -> None:
        """Stop at the next clean point, after a checkpoint."""
        self.stop_requested = True

    def save_checkpoint(self) -> Path:
        self.last_checkpoint = self._save(self)
        return self.last_checkpoint

    def close_bar(self) -> None:
        if self.bar is not None:
            self.bar.close()
            self.bar = None


def write_curve(path: Path, curve: list[dict[str, Any]]) -> None:
    """Write the learning curve as CSV (atomically)."""
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=CURVE_FIELDS, lineterminator="\n", extrasaction="ignore")
    w.writeheader()
    for row in curve:
        w.writerow({k: ("" if row.get(k) is None else row.get(k)) for k in CURVE_FIELDS})
    atomic_write_text(path, buf.getvalue())


def read_curve(path: Path) -> list[dict[str, Any]]:
    """The rows :func:`write_curve` wrote, with their types (floats round-trip exactly)."""
    out = []
    with open(path, encoding="utf-8") as fh:
        for row in csv.DictReader(fh):
            out.append(
                {
                    "episode": int(row["episode"]),
                    "timesteps": int(row["timesteps"]),
                    "distinct_users": int(row["distinct_users"]),
                    "avg_delay": float(row["avg_delay"]) if row["avg_delay"] else None,
                    "fairness": float(row["fairness"]),
                    "epsilon": float(row["epsilon"]),
                }
            )
    return out
