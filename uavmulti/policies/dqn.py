"""``dqn``: a trained stable-baselines3 DQN model (one network shared by all UAVs).

``make_policy("dqn", model="runs/x/model.zip")``. The model is read by
:func:`uavmulti.rl.loader.load_model`: only its ``uavmulti.json`` and its tensors, nothing in
the file is unpickled (``docs/security.md``). At ``reset`` the policy refuses, with a one-line
ValueError naming the file, an env whose scenario, observation mode or shape, action count,
(for observations sized by the team) number of UAVs, or scenario settings (``--set`` overrides
such as ``slots=20``) differ from what the model was trained on; ``allow_other_scenario`` keeps
only the checks without which the network cannot run.

A model trained on a scenario family (:mod:`uavmulti.scenario.family`) is accepted, instead, on
any scenario inside the family (:meth:`~uavmulti.scenario.ScenarioFamily.contains`: another
lattice, a cluster count or a team size beyond the family's ranges is outside) and refused in
one line naming what is outside. The family is the metadata's ``family`` (the family's
definition, as the training run used it) or, where that is absent, the bundled family named by
``scenario`` with the recorded ``overrides``. On an env of a family every episode's drawn
scenario is checked.
The policy sees only the observations: with ``observation.action_mask: true`` (dict
observations, :mod:`uavmulti.envs.action_masks`) it feeds the network the ``observation`` part
and takes the argmax over the legal actions (ε-exploration draws among them too); the option is
the observation's format, not the model's scenario, so it is never a reason to refuse a model.
Without masks its actions are exactly those of the plain argmax. One batched forward pass over
the UAVs per slot.

``team_decode``: ``"argmax"`` (the default) lets every UAV take its own argmax; ``"distinct"``
decodes the team's Q-values so that no two UAVs go to one hover point in a slot
(:func:`uavmulti.rl.greedy.distinct_actions`: the UAVs choose in turn, the most decided first,
each its best action whose destination is still free). The network is the same; the decoding
needs every UAV's position and the move rule, so it is a team acting together (as the
planners do), not each UAV on its own observation. A UAV alone acts the same either way.
Left out, the option is the model's own: the decoding its training run flew it with (its
``team_decode``, recorded in the metadata; ``argmax`` for a model that records none).

``no_back`` (``true``/``false``; left out: false): no UAV takes the move that would undo its
last one, back to the hover point it left in the last slot (its Q-value set to −inf before the
decoding, :func:`uavmulti.rl.greedy.without_back`); a UAV that stayed, or whose move was
refused, is free. A deterministic network that rates two hover points alike otherwise can fly
back and forth between them for the rest of an episode while nothing new is covered. A rule
on the network's choices, like the decoding: it reads the UAVs' last two hover points.

It leaves torch's global settings alone: the thread count is the caller's (a
conv network's Q-values for a batch of several UAVs can differ in the last bits between thread
counts, so scripts that compare runs bit for bit fix it, as the CLI does).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..envs.action_masks import MASK_KEY, OBS_KEY
from ..rl.greedy import TEAM_DECODES, TeamDecoding, check_team_decode
from ..scenario import (
    Scenario,
    ScenarioError,
    ScenarioFamily,
    bundled_families,
    bundled_scenarios,
    load_scenario,
)
from ..scenario.family import build_family
from .base import Policy, register_policy

if TYPE_CHECKING:
    from ..envs.coverage import CoverageParallelEnv

__all__ = [
    "TEAM_DECODES",
    "DQNPolicy",
    "batch_observations",
    "check_compatible",
    "scenario_difference",
    "trained_family",
]


# fields that may differ between training and evaluation: the description is prose; the team
# size is checked on its own (a shared network can fly another team when its observation does
# not depend on the team size), and a start list follows the team size; action masks change
# only the observation's format
_FREE_FIELDS = ("description",)
_TEAM_FIELDS = (("uavs", "count"), ("uavs", "start"))
_FORMAT_FIELDS = (("observation", "action_mask"),)


def _trained_scenario(meta: dict[str, Any]) -> dict[str, Any] | None:
    """The scenario a model was trained on, as plain JSON data; None where it cannot be known.

    From the metadata's ``scenario_config`` where recorded, else rebuilt from the bundled
    scenario of that name with the recorded team size and overrides (never from a file path
    named in the model)."""
    recorded = meta.get("scenario_config")
    if isinstance(recorded, dict):
        # read again with today's schema, so that fields added since the model was saved
        # (with their defaults) compare equal; a record the schema refuses is compared as is
        try:
            return Scenario.model_validate(recorded).model_dump(mode="json")
        except (ValueError, TypeError):
            return recorded
    name = meta.get("scenario")
    if name not in bundled_scenarios():
        return None
    overrides = meta.get("overrides") or {}
    try:
        scn = load_scenario(name).replace(**{"n_uavs": meta.get("n_uavs"), **overrides})
    except (ValueError, TypeError):
        return None
    return scn.model_dump(mode="json")


def trained_family(meta: dict[str, Any], path: str | Path = "model") -> ScenarioFamily | None:
    """The scenario family a model was trained on (module docstring); None for a model of one
    scenario. A recorded family that is not valid is a one-line ValueError."""
    recorded = meta.get("family")
    if recorded is not None:
        try:
            return build_family(recorded, source=f"model {path}: its recorded family")
        except ScenarioError as exc:
            raise ValueError(str(exc)) from None
    name = meta.get("scenario")
    if not isinstance(name, str) or name not in bundled_families():
        return None
    fam = load_scenario(name)
    assert isinstance(fam, ScenarioFamily)
    try:
        return fam.replace(**(meta.get("overrides") or {}))
    except (ValueError, TypeError):
        raise ValueError(
            f"model {path}: its recorded overrides do not apply to the family {name!r}"
        ) from None


def _first_difference(a: Any, b: Any, where: tuple[str, ...] = ()) -> tuple[str, Any, Any] | None:
    if isinstance(a, dict) and isinstance(b, dict):
        for key in sorted(set(a) | set(b)):
            if not where and key in _FREE_FIELDS:
                continue
            diff = _first_difference(a.get(key), b.get(key), (*where, key))
            if diff is not None:
                return diff
        return None
    if isinstance(a, list) and isinstance(b, list) and len(a) == len(b):
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            diff = _first_difference(x, y, (*where, str(i)))
            if diff is not None:
                return diff
        return None
    return None if a == b else (".".join(where), a, b)


def scenario_difference(meta: dict[str, Any], env: CoverageParallelEnv) -> str | None:
    """The first scenario setting in which ``env`` differs from the model's training scenario
    (``"uavs.slots: trained with 20, the env has 67"``), or None."""
    env_data = json.loads(json.dumps(env.scenario.model_dump(mode="json")))
    trained = _trained_scenario(meta)
    if trained is None:  # an unknown base scenario: at least the recorded settings must hold
        try:
            trained = env.scenario.replace(**(meta.get("overrides") or {})).model_dump(mode="json")
        except (ValueError, TypeError):
            return "its recorded overrides do not apply to this scenario"
        if type(meta.get("slots")) is int:
            trained["uavs"]["slots"] = meta["slots"]
    trained = json.loads(json.dumps(trained))
    free = _FORMAT_FIELDS + (_TEAM_FIELDS if meta.get("n_uavs") != env.n_uavs else ())
    for section, field in free:
        for data in (trained, env_data):
            if isinstance(data.get(section), dict):
                data[section].pop(field, None)
    diff = _first_difference(trained, env_data)
    if diff is None:
        return None
    where, was, now = diff
    return f"{where}: trained with {json.dumps(was)}, the env has {json.dumps(now)}"


def check_compatible(
    meta: dict[str, Any],
    env: CoverageParallelEnv,
    path: str | Path,
    allow_other_scenario: bool = False,
) -> None:
    """A one-line ValueError when the model described by ``meta`` does not fit ``env``.

    A model trained on another scenario, or on the same one with other settings (``--set
    slots=20``), is refused too (it would run, but answer another question) unless
    ``allow_other_scenario`` (CLI ``--allow-other-scenario``): then only the observation mode
    and shape, the action set and the team size must fit (transfer studies).
    """
    agent = env.possible_agents[0]
    family = trained_family(meta, path)
    if family is not None:
        why = None if allow_other_scenario else family.contains(env.scenario)
        if why is not None:
            raise ValueError(
                f"model {path}: trained on the scenario family {family.name!r}; scenario "
                f"{env.scenario.name!r} is outside it ({why}; pass --allow-other-scenario to "
                "evaluate it there anyway)"
            )
    elif not allow_other_scenario and meta.get("scenario") != env.scenario.name:
        raise ValueError(
            f"model {path}: made for scenario {meta.get('scenario')!r}, the env is "
            f"{env.scenario.name!r} (pass --allow-other-scenario to evaluate it there anyway)"
        )
    space = env.obs_mode.space  # the mode's own space (inside the dict with action masks)
    mode = env.scenario.observation.mode
    shape = [int(s) for s in space.shape]
    n_act = int(env.action_space(agent).n)
    if meta.get("obs_mode") != mode:
        made = meta.get("obs_mode")
        hint = (
            f" (pass --set obs={made} to evaluate it with its own)" if isinstance(made, str) else ""
        )
        raise ValueError(
            f"model {path}: made for observation mode {made!r}, the env uses {mode!r}{hint}"
        )
    if list(meta.get("obs_shape", [])) != shape:
        raise ValueError(
            f"model {path}: made for observations of shape {tuple(meta.get('obs_shape', []))}, "
            f"the env gives {tuple(shape)} (scenario {env.scenario.name!r})"
        )
    if int(meta.get("n_actions", -1)) != n_act:
        raise ValueError(
            f"model {path}: made for {meta.get('n_actions')} actions, the env has {n_act}"
        )
    if meta.get("obs_shape_depends_on_n_uavs") and int(meta.get("n_uavs", -1)) != env.n_uavs:
        raise ValueError(
            f"model {path}: its observation mode {mode!r} depends on the team size; made for "
            f"{meta.get('n_uavs')} UAVs, the env has {env.n_uavs}"
        )
    if not allow_other_scenario and family is None:
        diff = scenario_difference(meta, env)
        if diff is not None:
            raise ValueError(
                f"model {path}: trained on other scenario settings ({diff}; pass "
                "--allow-other-scenario to evaluate it there anyway)"
            )


def batch_observations(
    observations: dict[str, Any],
) -> tuple[list[str], np.ndarray, np.ndarray | None]:
    """``(agents, observations stacked, action masks stacked or None)`` of one slot's
    observations (dicts with the masks under ``observation.action_mask``)."""
    agents = list(observations)
    if not agents or not isinstance(observations[agents[0]], dict):  # no masks
        return agents, np.stack([observations[a] for a in agents]), None
    obs = np.stack([observations[a][OBS_KEY] for a in agents])
    return agents, obs, np.stack([observations[a][MASK_KEY] for a in agents])


class DQNPolicy(Policy):
    """Greedy (argmax-Q) actions of a trained DQN; ``deterministic=False`` acts ε-greedily with
    the model's final ε, drawn from the policy's own generator."""

    name = "dqn"
    privileged = False

    def __init__(
        self,
        model: str | Path | None = None,
        deterministic: bool = True,
        allow_other_scenario: bool = False,
        device: str = "cpu",
        team_decode: str | None = None,
        no_back: bool | None = None,
    ) -> None:
        if model is None:
            raise ValueError("policy 'dqn': needs a model file (--model runs/.../model.zip)")
        if team_decode is not None:
            check_team_decode(team_decode, f"policy {self.name!r}: team_decode")
        from ..rl.device import resolve_device

        self.device = resolve_device(device)  # auto, cpu or cuda; any model loads on any device
        # tensors and JSON only: nothing in the file is unpickled
        self.path, self.meta, net, self.epsilon = self._read(model)
        if team_decode is None:  # the model's own (its training run's), else argmax
            config = self.meta.get("config")
            recorded = config.get("team_decode", "argmax") if isinstance(config, dict) else "argmax"
            team_decode = check_team_decode(recorded, f"{self.path}: config.team_decode")
        if no_back is not None and not isinstance(no_back, bool):
            raise ValueError(
                f"policy {self.name!r}: no_back: expected true or false, got {no_back!r}"
            )
        self._decoding = TeamDecoding(team_decode, no_back=bool(no_back))
        self.q_net = net.to(self.device)
        self.deterministic = bool(deterministic)
        self.allow_other_scenario = bool(allow_other_scenario)
        self._checked: Any = None  # the env last checked (an object, not its id: ids are reused)

    def _read(self, model: str | Path) -> tuple[Path, dict[str, Any], Any, float]:
        """``(path, metadata, network, ε)`` of the model file, read safely: the network's
        argmax is the greedy action."""
        from ..rl.loader import load_model

        loaded = load_model(model)
        return loaded.path, loaded.meta, loaded.q_net, loaded.epsilon

    def env_overrides(self, scenario: Any) -> dict[str, Any]:
        """Scenario overrides an env needs to feed this model: for a model trained on a scenario
        family (a generalist), the family's observation mode when ``scenario`` uses another one
        (the observation is the model's input format, not part of the scenario's world;
        :func:`uavmulti.analysis.evaluation.evaluate` and ``uavmulti render`` apply it; an env
        built by hand needs ``obs=...``). Empty for a model of one scenario, which must be
        evaluated as it was trained."""
        mode = self.meta.get("obs_mode")
        if self.meta.get("family") is None or not isinstance(mode, str):
            return {}
        current = getattr(getattr(scenario, "observation", None), "mode", None)
        return {} if current == mode else {"obs": mode}

    def reset(self, env: CoverageParallelEnv, seed: int | None) -> None:
        super().reset(env, seed)
        # an env of a family draws another scenario every episode: check each one
        if self._checked is not env or getattr(env, "family", None) is not None:
            check_compatible(self.meta, env, self.path, self.allow_other_scenario)
            self._checked = env

    def act(self, env: CoverageParallelEnv, observations: dict[str, np.ndarray]) -> dict[str, int]:
        from ..rl.greedy import q_values

        agents, obs, masks = batch_observations(observations)
        q = q_values(self.q_net, obs, self.device, masks)
        acts = self._decoding.actions(q, env, agents)
        if not self.deterministic:
            explore = self.rng.random(len(agents)) < self.epsilon
            if masks is None:
                drawn = self.rng.integers(0, self.meta["n_actions"], len(agents))
            else:  # a uniform legal action: the k-th 1 of each row, k drawn
                k = self.rng.integers(0, masks.sum(axis=1))
                drawn = np.array([np.flatnonzero(m)[i] for m, i in zip(masks, k, strict=True)])
            acts = np.where(explore, drawn, acts)
        return {a: int(x) for a, x in zip(agents, acts, strict=True)}

    @property
    def team_decode(self) -> str:
        """How the team's actions are read from the Q-values (module docstring)."""
        return self._decoding.mode

    def describe(self) -> dict[str, Any]:
        keys = (
            "scenario",
            "net",
            "preset",
            "seed",
            "obs_mode",
            "obs_shape",
            "uavmulti_version",
            "episodes_done",
        )
        return {
            "name": self.name,
            "model": str(self.path),
            "deterministic": self.deterministic,
            **({"team_decode": self.team_decode} if self.team_decode != "argmax" else {}),
            **({"no_back": True} if self._decoding.no_back else {}),
            **{k: self.meta.get(k) for k in keys},
        }


@register_policy("dqn")
def make_dqn(
    model: str | Path | None = None, deterministic: bool = True, **kwargs: Any
) -> DQNPolicy:
    """Factory registered as ``dqn``."""
    return DQNPolicy(model=model, deterministic=deterministic, **kwargs)
