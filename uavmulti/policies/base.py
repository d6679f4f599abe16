"""The policy interface shared by every baseline, the DQN and the oracle."""

from __future__ import annotations

import importlib
from collections.abc import Callable
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

if TYPE_CHECKING:
    from ..envs.coverage import CoverageParallelEnv
    from ..scenario import Scenario, ScenarioFamily

__all__ = [
    "Policy",
    "POLICIES",
    "register_policy",
    "make_policy",
    "policy_names",
    "policy_rng",
    "with_policy_overrides",
]

#: Distinguishes a policy's random stream from the env's when both are seeded with one episode seed.
_POLICY_STREAM = 0x9A11C7


def policy_rng(seed: int | None) -> np.random.Generator:
    """The generator a policy uses in an episode reset with ``seed`` (independent of the env's)."""
    if seed is None:
        return np.random.default_rng()
    return np.random.default_rng(np.random.SeedSequence([int(seed), _POLICY_STREAM]))


class Policy:
    """Chooses every UAV's action in each slot.

    ``reset(env, seed)`` is called after ``env.reset(seed=seed)`` and before the first ``act``;
    ``act(env, observations)`` returns ``{agent: action}``. Policies may read the env's state
    (the greedy baselines and the oracle are *privileged*: they use knowledge a UAV would not
    have); learned policies use only the observations. ``episode_info()`` returns extra
    per-episode fields for the results file (the oracle's bound, say).
    """

    name: ClassVar[str] = "policy"
    #: Whether the policy sees more than the observations (the env's users).
    privileged: ClassVar[bool] = False

    def reset(self, env: CoverageParallelEnv, seed: int | None) -> None:
        self.rng = policy_rng(seed)

    def act(self, env: CoverageParallelEnv, observations: dict[str, np.ndarray]) -> dict[str, int]:
        raise NotImplementedError

    def episode_info(self) -> dict[str, Any]:
        return {}

    def env_overrides(self, scenario: Scenario | ScenarioFamily) -> dict[str, Any]:
        """Scenario overrides an env of ``scenario`` needs to feed this policy (a model's
        observation mode, say; applied by :func:`with_policy_overrides`). None by default."""
        return {}

    def describe(self) -> dict[str, Any]:
        """What the results file records about this policy."""
        return {"name": self.name}


def with_policy_overrides(
    policy: Policy, scenario: Scenario | ScenarioFamily, overrides: dict[str, Any] | None
) -> dict[str, Any]:
    """The overrides of an env of ``scenario`` that ``policy`` acts in: the policy's
    (:meth:`Policy.env_overrides`) under ``overrides`` (the caller's win)."""
    return {**policy.env_overrides(scenario), **(overrides or {})}


#: name -> factory (kwargs such as ``model=`` pass through).
POLICIES: dict[str, Callable[..., Policy]] = {}
#: Policies defined in modules that are imported only when asked for (heavy dependencies).
_LAZY = {
    "city-generalist": "uavmulti.policies.generalist",
    "dqn": "uavmulti.policies.dqn",
    "generalist": "uavmulti.policies.generalist",
    "learned": "uavmulti.policies.learned",
    "oracle": "uavmulti.policies.oracle",
}


def register_policy(name: str) -> Callable[[Callable[..., Policy]], Callable[..., Policy]]:
    def deco(factory: Callable[..., Policy]) -> Callable[..., Policy]:
        POLICIES[name] = factory
        return factory

    return deco


def policy_names() -> list[str]:
    return sorted(set(POLICIES) | set(_LAZY))


def make_policy(name: str, **kwargs: Any) -> Policy:
    """A policy by name: ``random``, ``greedy``, ``greedy-seq``, ``dqn`` (``model=...``), ``oracle``."""
    if name not in POLICIES and name in _LAZY:
        try:
            importlib.import_module(_LAZY[name])
        except ModuleNotFoundError as exc:
            if exc.name and exc.name.startswith("uavmulti"):
                raise ValueError(f"policy {name!r} is not available in this version") from None
            raise
    try:
        factory = POLICIES[name]
    except KeyError:
        raise ValueError(f"unknown policy {name!r} (known: {', '.join(policy_names())})") from None
    return factory(**kwargs)
