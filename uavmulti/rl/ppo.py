"""PPO for training: SB3's ``PPO`` with one actor-critic network shared by every UAV.

:class:`UavPPO` is SB3's PPO (same updates) with what the run's callback and checkpoints read
of a model: :attr:`UavPPO.q_net` (the network whose argmax is the greedy action: here the
actor's logits, :class:`ActorCritic`), ``exploration_rate`` (0: PPO explores by sampling its
policy), ``learning_starts`` (0: probes from the start) and ``replay_buffer`` (None: PPO keeps
none between rollouts), all from :class:`OnPolicyRun`. :func:`new_ppo` builds one from a
:class:`~uavmulti.rl.config.TrainConfig` (:func:`ppo_kwargs`: the SB3 arguments), of the class
its caller names (:func:`uavmulti.rl.ppo_learners.ppo_class`: ``maskable_ppo`` gives
sb3-contrib's MaskablePPO, :mod:`uavmulti.rl.maskable`, with the same network and arguments).

The network: the run's feature extractor (:mod:`uavmulti.rl.networks`, shared by the actor
and the critic), then ``net_arch`` hidden layers with tanh (SB3's default for PPO) for each
of the actor and the critic, a linear head to the action logits and one to the value.
:class:`ActorCritic` holds exactly those modules; the safe loader rebuilds one from a model's
metadata (:func:`build_actor_critic`) and fills it with the file's tensors.
"""

from __future__ import annotations

from typing import Any

import torch as th
from stable_baselines3 import PPO
from stable_baselines3.common.torch_layers import MlpExtractor
from torch import nn

from .config import TrainConfig
from .learners import ppo_batch_size, ppo_rollout_steps

__all__ = [
    "ACTIVATION",
    "ActorCritic",
    "OnPolicyRun",
    "UavPPO",
    "build_actor_critic",
    "new_ppo",
    "ppo_kwargs",
]

#: The hidden layers' activation of the actor and the critic (SB3's default for PPO).
ACTIVATION = nn.Tanh


class ActorCritic(nn.Module):
    """A PPO policy's modules: ``features_extractor``, ``mlp_extractor`` (the actor's and the
    critic's hidden layers), ``action_net`` and ``value_net``; ``forward`` gives the action
    logits ``(batch, n_actions)``, :meth:`value` the values ``(batch, 1)``."""

    def __init__(
        self, extractor: nn.Module, mlp: nn.Module, action_net: nn.Module, value_net: nn.Module
    ) -> None:
        super().__init__()
        self.features_extractor = extractor
        self.mlp_extractor = mlp
        self.action_net = action_net
        self.value_net = value_net

    def forward(self, obs: th.Tensor) -> th.Tensor:
        return self.action_net(self.mlp_extractor.forward_actor(self.features_extractor(obs)))

    def value(self, obs: th.Tensor) -> th.Tensor:
        return self.value_net(self.mlp_extractor.forward_critic(self.features_extractor(obs)))

    def probabilities(self, obs: th.Tensor) -> th.Tensor:
        """The action probabilities (the softmax of the logits, as SB3's categorical has them)."""
        return th.distributions.Categorical(logits=self(obs)).probs


def build_actor_critic(
    extractor: nn.Module, net_arch: list[int], n_actions: int, device: Any = "cpu"
) -> ActorCritic:
    """An :class:`ActorCritic` on ``extractor`` (its ``features_dim``) with ``net_arch`` hidden
    layers for each head and ``n_actions`` logits, on torch ``device`` (``meta``: shapes only)."""
    mlp = MlpExtractor(extractor.features_dim, list(net_arch), ACTIVATION, device=device)
    return ActorCritic(
        extractor,
        mlp,
        nn.Linear(mlp.latent_dim_pi, n_actions, device=device),
        nn.Linear(mlp.latent_dim_vf, 1, device=device),
    )


class OnPolicyRun:
    """What the run's callback and checkpoints read of an on-policy SB3 model (module
    docstring); mixed into :class:`UavPPO` and the MaskablePPO."""

    exploration_rate: float = 0.0
    replay_buffer: Any = None
    learning_starts: int = 0
    policy: Any

    @property
    def q_net(self) -> ActorCritic:
        """The policy's actor (logits; the argmax is the greedy action), its modules shared."""
        p = self.policy
        net = ActorCritic(p.features_extractor, p.mlp_extractor, p.action_net, p.value_net)
        net.train(p.training)
        return net


class UavPPO(OnPolicyRun, PPO):
    """SB3's PPO, with the attributes the run's callback and checkpoints read (module
    docstring)."""


def ppo_kwargs(cfg: TrainConfig, slots: int, entries: int) -> dict[str, Any]:
    """The SB3 ``PPO`` arguments of ``cfg`` (all but the env, network, logging and device) for
    a scenario of ``slots`` slots and a vector env of ``entries`` entries (UAVs × copies)."""
    n_steps = ppo_rollout_steps(cfg, slots)
    return {
        "learning_rate": cfg.ppo_lr,
        "n_steps": n_steps,
        "batch_size": ppo_batch_size(cfg, n_steps * entries),
        "n_epochs": cfg.ppo_epochs,
        "gamma": cfg.gamma,
        "gae_lambda": cfg.gae_lambda,
        "clip_range": cfg.clip_range,
        "ent_coef": cfg.ent_coef,
        "vf_coef": cfg.vf_coef,
        "max_grad_norm": cfg.ppo_max_grad_norm,
    }


def new_ppo(
    cfg: TrainConfig,
    venv: Any,
    policy_kwargs: dict[str, Any],
    tensorboard_log: str | None,
    slots: int,
    device: str = "cpu",
    model_class: type[Any] = UavPPO,
) -> Any:
    """A fresh ``model_class`` (:class:`UavPPO` or the MaskablePPO) of ``cfg`` on the vector env
    ``venv`` (``slots``: the scenario's T) and torch ``device`` (seed it afterwards)."""
    return model_class(
        "MlpPolicy",
        venv,
        **ppo_kwargs(cfg, slots, venv.num_envs),
        policy_kwargs={**policy_kwargs, "activation_fn": ACTIVATION},
        tensorboard_log=tensorboard_log,
        device=device,
        verbose=0,
    )
