"""``learned``: any model the project trains (a DQN, a PPO or a BenchMARL learner's), one
network shared by all UAVs.

``make_policy("learned", model="runs/x/model.zip")`` reads the model's ``uavmulti.json``
(through the safe loader, :mod:`uavmulti.rl.loader`: nothing in the file is unpickled) and
returns the policy of its learner: a DQN model gives :class:`~uavmulti.policies.dqn.DQNPolicy`
(as ``dqn``), a PPO model :class:`PPOPolicy`, a MaskablePPO model :class:`MaskablePPOPolicy`
(as ``maskable_ppo``: the PPO's actor, always choosing among the legal actions, as it was
trained; it runs without sb3-contrib). All refuse, at ``reset``, an env the model was
not trained for, with the same one-line rules (:func:`~uavmulti.policies.dqn.check_compatible`).

:class:`PPOPolicy` acts with the actor's most probable action (``deterministic``, the default;
ties: the lowest action index) or samples the actor's distribution with the policy's own
generator (``deterministic=False``); with ``observation.action_mask`` on, only among the legal
actions (the most probable legal one, or a sample of the legal ones in the actor's
proportions).

A BenchMARL model (``--algo mappo|ippo|qmix|vdn|iql``) runs without BenchMARL: MAPPO's and
IPPO's actor as :class:`PPOPolicy` does (:class:`MarlActorPolicy`), the agent Q-network of
QMIX, VDN and IQL as the DQN's argmax (:class:`MarlQPolicy`; ε 0 when not deterministic: the
greedy action); the same refusals.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..envs.action_masks import MASK_KEY, OBS_KEY
from .base import Policy, register_policy
from .dqn import DQNPolicy, batch_observations

if TYPE_CHECKING:
    from ..envs.coverage import CoverageParallelEnv

__all__ = ["MarlActorPolicy", "MarlQPolicy", "MaskablePPOPolicy", "PPOPolicy", "make_learned"]


class PPOPolicy(DQNPolicy):
    """A trained PPO model's actor: the argmax of its logits, or a sample of its distribution.
    Scenario checks and observation overrides as :class:`~uavmulti.policies.dqn.DQNPolicy`'s."""

    name = "ppo"

    def _read(self, model: str | Path) -> tuple[Path, dict[str, Any], Any, float]:
        """The PPO model's actor-critic (its logits' argmax is the greedy action); ε 0."""
        from ..rl.loader import load_ppo_model

        loaded = load_ppo_model(model)  # tensors and JSON only
        return loaded.path, loaded.meta, loaded.net, 0.0

    def probabilities(self, observations: np.ndarray) -> np.ndarray:
        """The actor's action probabilities for a batch of observations ``(batch, n_actions)``."""
        import torch

        with torch.no_grad():
            obs = torch.as_tensor(observations, dtype=torch.float32, device=self.device)
            return self.q_net.probabilities(obs).cpu().numpy()

    def act(self, env: CoverageParallelEnv, observations: dict[str, Any]) -> dict[str, int]:
        if self.deterministic:
            return super().act(env, observations)
        agents, obs, masks = batch_observations(observations)
        probs = self.probabilities(obs).astype(np.float64)
        if masks is not None:  # only legal actions, in the actor's proportions
            probs = np.where(masks != 0, probs, 0.0)
        acts = [int(self.rng.choice(len(p), p=p / p.sum())) for p in probs]
        return dict(zip(agents, acts, strict=True))


class MaskablePPOPolicy(PPOPolicy):
    """A MaskablePPO model's actor (as :class:`PPOPolicy`), always among the legal actions:
    the env's masks (:meth:`~uavmulti.envs.coverage.CoverageParallelEnv.action_mask`) where the
    observations do not carry them, as the model was trained."""

    name = "maskable_ppo"

    def act(self, env: CoverageParallelEnv, observations: dict[str, Any]) -> dict[str, int]:
        if observations and not isinstance(next(iter(observations.values())), dict):
            observations = {
                a: {OBS_KEY: obs, MASK_KEY: env.action_mask(a)} for a, obs in observations.items()
            }
        return super().act(env, observations)


def _read_marl(policy: Policy, model: str | Path) -> tuple[Path, dict[str, Any], Any, float]:
    """The BenchMARL model's network (ε 0); the policy is named after its learner."""
    from ..rl.marl_loader import load_marl_model

    loaded = load_marl_model(model)  # tensors and JSON only
    policy.name = loaded.meta["kind"].removeprefix("uavmulti-")
    return loaded.path, loaded.meta, loaded.net, 0.0


class MarlActorPolicy(PPOPolicy):
    """A MAPPO or IPPO model's actor (as :class:`PPOPolicy`)."""

    name = "marl-actor"

    def _read(self, model: str | Path) -> tuple[Path, dict[str, Any], Any, float]:
        return _read_marl(self, model)


class MarlQPolicy(DQNPolicy):
    """A QMIX, VDN or IQL model's agent Q-network: the argmax of its Q-values."""

    name = "marl-q"

    def _read(self, model: str | Path) -> tuple[Path, dict[str, Any], Any, float]:
        return _read_marl(self, model)


@register_policy("learned")
def make_learned(
    model: str | Path | None = None, deterministic: bool = True, **kwargs: Any
) -> Policy:
    """Factory registered as ``learned``: the policy of the model's learner (module docstring)."""
    if model is None:
        raise ValueError("policy 'learned': needs a model file (--model runs/.../model.zip)")
    from ..rl.loader import read_metadata
    from ..rl.model_zip import MODEL_KINDS

    kind = read_metadata(model)["kind"]
    classes = {MODEL_KINDS["ppo"]: PPOPolicy, MODEL_KINDS["dqn"]: DQNPolicy}
    classes[MODEL_KINDS["maskable_ppo"]] = MaskablePPOPolicy
    classes |= {MODEL_KINDS[a]: MarlActorPolicy for a in ("mappo", "ippo")}
    classes |= {MODEL_KINDS[a]: MarlQPolicy for a in ("qmix", "vdn", "iql")}
    cls = classes[kind]
    return cls(model=model, deterministic=deterministic, **kwargs)
