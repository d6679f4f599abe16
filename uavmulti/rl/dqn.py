"""The DQN used for training: SB3's ``DQN`` with double-Q targets as an option and less overhead.

:class:`UavDQN` differs from SB3's DQN only where stated: ``double_q`` (targets from the online
net's argmax, evaluated by the target net), learning from demonstrations when it is given some
(:meth:`UavDQN.use_demonstrations`: a pre-training phase, then a demonstration minibatch in every
gradient step; :mod:`uavmulti.rl.demonstrations`) and a leaner loop (the training mode is switched once
per call rather than per step, and acting skips SB3's generic preprocessing wrappers). The
updates are otherwise SB3's. :func:`new_dqn` builds one from a :class:`~uavmulti.rl.config.TrainConfig`;
:func:`dqn_kwargs` gives the SB3 arguments it derives from the configuration (the units SB3
counts in: ``train_freq`` in vector steps, ``learning_starts`` and ``target_update_interval`` in
transitions over all UAVs and env copies).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
import torch as th
from stable_baselines3 import DQN
from torch.nn import functional as F

from .config import LinearSchedule, TrainConfig
from .greedy import greedy_actions

if TYPE_CHECKING:
    from .demonstrations import Demonstrations

__all__ = ["UavDQN", "dqn_kwargs", "learning_rate", "new_dqn"]


class UavDQN(DQN):
    """SB3's DQN with ``double_q`` and a leaner training and acting loop (same updates)."""

    double_q: bool = False
    demos: Demonstrations | None = None
    demo_batch: int = 64
    demo_margin: float = 0.8
    demo_weight: float = 1.0

    def use_demonstrations(
        self, demos: Demonstrations, batch: int, margin: float, weight: float
    ) -> None:
        """Add ``weight`` × (n-step TD + large-margin loss) on a minibatch of ``batch``
        demonstrations to every gradient step from now on (not saved with the model)."""
        self.demos, self.demo_batch = demos, int(batch)
        self.demo_margin, self.demo_weight = float(margin), float(weight)
        self._demo_tensors = {
            name: th.as_tensor(getattr(demos, name), device=self.device)
            for name in ("obs", "actions", "expert", "returns", "next_index", "discounts")
        }

    def _excluded_save_params(self) -> list[str]:
        # demonstrations are collected again by a resumed run, never stored in a model file
        demo = ["demos", "demo_batch", "demo_margin", "demo_weight", "_demo_tensors"]
        return [*super()._excluded_save_params(), *demo]

    def _td_target(self, next_obs: th.Tensor, rewards: th.Tensor, dones: th.Tensor, discounts: Any):
        with th.no_grad():
            next_q = self.q_net_target(next_obs)
            if self.double_q:
                best = self.q_net(next_obs).argmax(dim=1, keepdim=True)
                next_q = th.gather(next_q, 1, best)
            else:
                next_q = next_q.max(dim=1, keepdim=True)[0]
            return rewards + (1 - dones) * discounts * next_q

    def _demo_loss(self, batch: int | None = None) -> th.Tensor:
        """``weight`` × (TD + large-margin loss) on a minibatch of demonstrations (indices drawn
        with numpy's global generator, like SB3's replay sampling, so a checkpoint restores it)."""
        d = self._demo_tensors
        idx = th.as_tensor(
            np.random.randint(0, d["actions"].shape[0], size=batch or self.demo_batch),  # noqa: NPY002
            device=self.device,
        )
        obs = d["obs"][idx]
        q = self.q_net(obs)
        acted = d["actions"][idx].unsqueeze(1)
        target = self._td_target(
            d["obs"][d["next_index"][idx]],
            d["returns"][idx].unsqueeze(1),
            th.zeros_like(acted, dtype=q.dtype),
            d["discounts"][idx].unsqueeze(1),
        )
        td = F.smooth_l1_loss(th.gather(q, 1, acted), target)
        expert = d["expert"][idx].unsqueeze(1)
        margins = th.full_like(q, self.demo_margin).scatter_(1, expert, 0.0)
        large_margin = ((q + margins).max(dim=1)[0] - th.gather(q, 1, expert).squeeze(1)).mean()
        return self.demo_weight * (td + large_margin)

    def pretrain(self, steps: int, batch: int, target_every: int = 1000) -> list[float]:
        """``steps`` gradient steps of ``batch`` demonstrations alone (the target net copied
        every ``target_every`` steps and at the end); the mean loss per 1,000 steps."""
        assert self.demos is not None, "use_demonstrations first"
        self.policy.set_training_mode(True)
        params = list(self.policy.parameters())
        losses: list[float] = []
        acc = th.zeros((), device=self.device)
        for i in range(steps):
            if i % target_every == 0:
                self.q_net_target.load_state_dict(self.q_net.state_dict())
            loss = self._demo_loss(batch)
            acc += loss.detach()
            self.policy.optimizer.zero_grad(set_to_none=True)
            loss.backward()
            th.nn.utils.clip_grad_norm_(params, self.max_grad_norm)
            self.policy.optimizer.step()
            if (i + 1) % 1000 == 0 or i + 1 == steps:
                losses.append(float(acc) / ((i % 1000) + 1))
                acc.zero_()
        self.q_net_target.load_state_dict(self.q_net.state_dict())
        return losses

    def _mode_matters(self) -> bool:
        """Whether the policy has layers that act differently in training mode."""
        flag = getattr(self, "_mode_flag", None)
        if flag is None:
            kinds = (th.nn.modules.batchnorm._BatchNorm, th.nn.Dropout)
            flag = self._mode_flag = any(isinstance(m, kinds) for m in self.policy.modules())
        return flag

    def train(self, gradient_steps: int, batch_size: int = 100) -> None:
        if self._mode_matters() or not self.policy.training:
            self.policy.set_training_mode(True)
        self._update_learning_rate(self.policy.optimizer)
        losses = th.zeros(gradient_steps, device=self.device)
        params = list(self.policy.parameters())
        for i in range(gradient_steps):
            data = self.replay_buffer.sample(batch_size, env=self._vec_normalize_env)  # type: ignore[union-attr]
            discounts = data.discounts if data.discounts is not None else self.gamma
            target = self._td_target(data.next_observations, data.rewards, data.dones, discounts)
            current = th.gather(self.q_net(data.observations), 1, data.actions.long())
            loss = F.smooth_l1_loss(current, target)
            if self.demos is not None:
                loss = loss + self._demo_loss()
            losses[i] = loss.detach()
            self.policy.optimizer.zero_grad(set_to_none=True)
            loss.backward()
            th.nn.utils.clip_grad_norm_(params, self.max_grad_norm)
            self.policy.optimizer.step()
        self._n_updates += gradient_steps
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        self.logger.record("train/loss", float(losses.mean()))

    def predict(self, observation, state=None, episode_start=None, deterministic=False):  # type: ignore[override]
        if (
            not isinstance(observation, np.ndarray)
            or observation.ndim != len(self.observation_space.shape) + 1
        ):
            return super().predict(observation, state, episode_start, deterministic)
        if not deterministic and np.random.rand() < self.exploration_rate:  # noqa: NPY002 - SB3 seeds it
            return np.array(
                [self.action_space.sample() for _ in range(observation.shape[0])]
            ), state
        if self._mode_matters():
            self.policy.set_training_mode(False)
        return greedy_actions(self.q_net, observation, self.device), state


def learning_rate(cfg: TrainConfig) -> float | LinearSchedule:
    """SB3's ``learning_rate`` argument of ``cfg``: a constant or a linear schedule."""
    return cfg.lr if cfg.lr_final is None else LinearSchedule(cfg.lr, cfg.lr_final)


def dqn_kwargs(cfg: TrainConfig) -> dict[str, Any]:
    """The SB3 ``DQN`` arguments of ``cfg`` (all but the env, network, logging and device)."""
    return {
        "learning_rate": learning_rate(cfg),
        "buffer_size": cfg.buffer_size,
        "learning_starts": cfg.learning_starts,
        "batch_size": cfg.batch_size,
        "gamma": cfg.gamma,
        "train_freq": (cfg.train_freq, "step"),
        "gradient_steps": cfg.gradient_steps or cfg.n_envs,
        "target_update_interval": cfg.target_update_interval,
        "exploration_fraction": cfg.exploration_fraction,
        "exploration_initial_eps": cfg.exploration_initial_eps,
        "exploration_final_eps": cfg.exploration_final_eps,
        "max_grad_norm": cfg.max_grad_norm,
        "n_steps": cfg.n_steps,
    }


def new_dqn(
    cfg: TrainConfig,
    venv: Any,
    policy_kwargs: dict[str, Any],
    tensorboard_log: str | None,
    device: str = "cpu",
) -> UavDQN:
    """A fresh :class:`UavDQN` of ``cfg`` on the vector env ``venv`` and torch ``device``
    (``cpu`` or ``cuda``; seed it afterwards)."""
    model = UavDQN(
        "MlpPolicy",
        venv,
        **dqn_kwargs(cfg),
        policy_kwargs=policy_kwargs,
        tensorboard_log=tensorboard_log,
        device=device,
        verbose=0,
    )
    model.double_q = cfg.double_q
    return model
