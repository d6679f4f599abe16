"""
# UAV coverage (``uavmulti_coverage_v0``)

K UAV-mounted base stations hover over a square area for T slots and try to cover as many
*distinct* ground users as possible, as early and as fairly as possible (K = 1 is the paper's
setting). The model, term by term, is in ``docs/model.md``; this docstring is the env's reference.

| | |
|---|---|
| Agents | ``uav_0`` … ``uav_{K-1}`` (K = ``uavs.count`` or ``n_uavs``) |
| Action space | ``Discrete(9)``: 0 stay, 1 N (0,+l), 2 NE (+l/2,+l/2), 3 E (+l,0), 4 SE, 5 S, 6 SW, 7 W, 8 NW; with ``uavs.altitudes`` (A > 1 levels) ``Discrete(11)``: also 9 climb (one level up), 10 descend (one level down) |
| Observation space | ``paper`` (default): ``Box(0, 1, (H, 5), float32)``; ``team``: ``Box(-1, 1, (H, 6 + 2(K-1)))`` (low -1 on the relative positions); ``map``: ``Box(0, 1, (5 or 6, n+1, n+1))``; one object shared by every UAV; with A > 1 levels each mode also shows altitudes (below); with ``observation.action_mask`` a ``Dict`` of ``observation`` and ``action_mask`` (below) |
| State space | ``Box(0, 1, (2K + 2 + P,), float32)``; K more with A > 1 levels, K more with ``uavs.energy`` (below) |
| Parallel API | yes; ``uavmulti.env(...)`` is the AEC version |
| Import | ``uavmulti.parallel_env(scenario, n_uavs=None, render_mode=None, **overrides)`` |

## Description
The UAVs move on the hover lattice of the cell corners and centres (P = 221 points for 10×10
cells). In every slot each UAV takes one action, then the users move (if the scenario's clusters
are mobile), then a user is *covered* in the slot if it lies within ``coverage_radius`` of a UAV.
The rules live in :mod:`uavmulti.sim` (:class:`uavmulti.sim.step.WorldRules`, ``env.rules``);
this class checks actions and speaks PettingZoo.

## Altitude (``uavs.altitudes``)
With a list of A ≥ 2 altitudes (the air-to-ground channel, ``coverage.model: a2g``) each UAV flies
at one level, starting at ``scenario.start_level``; action 9 climbs one level and 10 descends one,
keeping the ground hover point (so neither is a new point). A climb at the top or a descent at the
bottom is refused like a move out of the area: the UAV stays and the penalty term applies. A UAV
covers the users within the ground radius of its level (``scenario.radii``; with ``los: random``
per user and slot, :mod:`uavmulti.sim`). The *normalised altitude* shown to agents is
h / max(altitudes) ∈ (0, 1] (0 never means a level, so it can also mark "no UAV"). With one
altitude (or the disk model) there are 9 actions and every space, value and ``info`` is exactly
that of a scenario without altitudes.

## Action masks (``observation.action_mask: true``)
Observations are ``{"observation": <the mode's array>, "action_mask": <int8 (n_actions,)>}`` (one
``Dict`` space) and each ``info`` holds the mask, 1 = legal: the rule the slot refuses by
(:mod:`uavmulti.envs.action_masks`). Off by default; :meth:`action_mask` works either way.

## Observation (per UAV, ``paper`` mode)
H rows (``observation.history``, default 10), newest last:
``(x/L, y/L, users covered by this UAV in that slot / N, visited-before flag, remaining slots / T)``.
Before H slots exist the window repeats its oldest row (the start state). Other modes:
:data:`uavmulti.envs.observations.OBSERVATION_MODES`. Observations are read-only arrays whose
contents never change (copy one to modify it).

## State (``state()``, for centralised critics)
A fresh float32 vector in ``state_space`` (:mod:`uavmulti.envs.global_state`): every UAV's
position, the covered fraction, the remaining energy, a visited flag per hover point, then
every UAV's normalised altitude (with A > 1 levels) and battery fraction left (with
``uavs.energy``). ``uavmulti.env(...).state()`` (AEC) gives the same vector.

## Rewards (the paper's Eq. 1; each term is in ``info[agent]``)
``r = new_users + new_point + fairness + penalty + overlap``:
- ``new_users`` ΔN_t: users covered for the first time by any UAV in this slot; in the default
  ``individual`` mode each is split equally among the UAVs covering it, in ``team`` mode every
  UAV gets the team's total;
- ``new_point`` g·V_t: g (0.2) when no UAV hovered at this point in an earlier slot (the start
  position before slot 1 does not count);
- ``fairness`` F_t: Jain's index of the users' cumulative coverage counts (0 until someone is
  covered), shared by all UAVs (``reward.fairness: false`` drops it);
- ``penalty`` p_t: P (−1) when the action would have left the area; the UAV then stays;
- ``overlap``: ``reward.overlap_penalty`` (default 0) when another UAV hovers at the same point
  (the same ground point, whatever the altitudes).

With A > 1 levels ``info[agent]`` also holds ``altitude`` (metres, after the slot); with
``uavs.capacity`` it holds ``served``, the users this UAV served in the slot (at most the
capacity; the served sets replace the covered sets in every reward term, :mod:`uavmulti.sim`).

## Starting state
Users are drawn i.i.d. from the scenario's Gaussian mixture (truncated to the area by default);
UAVs start at ``uavs.start`` (default the centre). The start is not a coverage slot.

## Episode end
After slot T (``uavs.slots``, default 67) the battery is empty: every UAV *terminates* (a true
terminal state: the remaining energy is part of the observation). There is no truncation.

## Arguments
``scenario`` (a :class:`uavmulti.Scenario`, a path or a bundled name), ``n_uavs`` (overrides
``uavs.count``), ``render_mode`` (``None`` or ``"rgb_array"``), and keyword overrides of scenario
fields (:meth:`uavmulti.Scenario.replace`: ``slots=20``, ``reward_mode="team"``, …).

## Seeding
``reset(seed=s)`` seeds the env's one generator (user draws, random starts, jitter); the same
seed gives the same episode. ``reset()`` without a seed continues the generator.

## Scenario families
``scenario`` may be a scenario family (:class:`uavmulti.scenario.ScenarioFamily`, a family file
or a bundled name such as ``families/mixed``). Each ``reset(seed=s)`` then first draws the
episode's scenario with :func:`uavmulti.scenario.family_rng` (s) (independent of the users'
generator; ``reset()`` continues it), named ``<family>#<s>``, and plays it exactly as the env of
that scenario reset with seed s would. ``env.family`` is the family (``None`` for a scenario);
``env.scenario``, ``n_uavs``, ``n_users``, ``slots``, ``rules`` and ``mixture`` are those of the
current episode (before the first reset, of the family's largest draw, named as the family);
:meth:`episode_info` gives the drawn scenario's key figures. ``possible_agents`` holds the
family's largest team, and each episode's ``agents`` its first K (PettingZoo allows a subset;
SuperSuit does not: to train on a family whose team size varies, fix it with ``n_uavs``, which
fixes ``family.uavs``). Spaces are fixed at construction: a family must not draw a quantity an
observation's shape depends on (``team`` needs a fixed team size; checked when it loads). Keyword
overrides apply to the family (:meth:`uavmulti.scenario.ScenarioFamily.replace`). The action space
and the altitude parts of the spaces are fixed too: a draw with another number of actions or
altitude levels than the family's largest draw is refused (``ValueError``, one line).

## Version history
- v0: initial release; ``state()`` and ``state_space``; observations are read-only.
- v0 (radio): with ``uavs.altitudes`` actions 9 climb and 10 descend, altitudes in every
  observation mode and in the state, ``info`` ``altitude`` and (with a capacity) ``served``;
  scenarios without these keep every space and value.
- v0 (demand rank): the ``demand`` observation gains a last entry, the UAV's rank among the UAVs
  on its node (734 floats on the paper's lattice); models trained on the 733-float vector are
  refused in one line (another observation shape).
- v0 (action masks): ``observation.action_mask: true`` gives dict observations and ``info``
  ``action_mask``; :meth:`CoverageParallelEnv.action_mask`; off by default (nothing changes).
"""

from __future__ import annotations

import copy
from collections.abc import Mapping
from typing import Any

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from ..scenario import Scenario, ScenarioFamily, family_rng, load_scenario
from ..sim.rewards import TERM_NAMES
from ..sim.state import WorldState
from ..sim.step import WorldRules
from .action_masks import add_masks, masked_space
from .altitudes import altitude_fractions, radio_setup, setup_text
from .drawn_lattice import adopt_lattice, point_of_node
from .global_state import GlobalState
from .observations import ObservationMode, make_observation_mode
from .rendering import EpisodeView, render_frame, world_view

__all__ = ["CoverageParallelEnv", "parallel_env", "env", "raw_env"]


class CoverageParallelEnv(ParallelEnv):
    """PettingZoo parallel env of K UAVs covering ground users. See the module docstring."""

    metadata = {
        "name": "uavmulti_coverage_v0",
        "render_modes": ["rgb_array"],
        "is_parallelizable": True,
        "render_fps": 4,
    }

    def __init__(
        self,
        scenario: Scenario | str,
        n_uavs: int | None = None,
        render_mode: str | None = None,
        **overrides: Any,
    ) -> None:
        src = load_scenario(scenario)
        if n_uavs is not None:
            overrides = {"n_uavs": n_uavs, **overrides}
        src = src.replace(**overrides)
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise ValueError(f"render_mode: {render_mode!r} is not one of None, 'rgb_array'")
        #: The scenario family episodes are drawn from (None: one scenario).
        self.family: ScenarioFamily | None = src if isinstance(src, ScenarioFamily) else None
        scn = src.largest() if isinstance(src, ScenarioFamily) else src
        self.render_mode = render_mode
        self._use_rules(scn, WorldRules.from_scenario(scn))
        rules = self.rules
        self.radius = rules.radius
        self.lattice = lat = rules.lattice
        self.coef = rules.coef
        self._family_rng: np.random.Generator | None = None
        self._family_seed: int | None = None
        self._family_draws = 0

        self.possible_agents = [f"uav_{i}" for i in range(self.n_uavs)]
        self.agents: list[str] = []
        self._index = {a: i for i, a in enumerate(self.possible_agents)}
        self.obs_mode: ObservationMode = make_observation_mode(scn, self.n_uavs, lat)
        self.n_actions = rules.n_actions
        self.masked = scn.observation.action_mask  # module docstring, Action masks
        space = self.obs_mode.space
        self._obs_space = masked_space(space, self.n_actions) if self.masked else space
        self._n_levels = rules.n_levels
        self._act_space = spaces.Discrete(self.n_actions)
        self.observation_spaces = {a: self._obs_space for a in self.possible_agents}
        self.action_spaces = {a: self._act_space for a in self.possible_agents}
        self._template = (lat, point_of_node(lat))  # a family's largest lattice, its points
        self._point_of_node = self._template[1]
        self._alt_norm = altitude_fractions(scn)
        self._state = GlobalState(
            self.n_uavs, lat.n_points, self._alt_norm, rules.energy is not None
        )
        self.state_space = self._state.space
        #: the extra ``info`` keys: (altitudes in metres or None, whether ``served`` is reported)
        self._info_altitudes = scn.altitude_levels if self._n_levels > 1 else None
        self._info_served = rules.capacity is not None
        self._extra = self._info_altitudes is not None or self._info_served
        self._radio = radio_setup(scn, rules)  # every family draw must have the same
        self._rng = np.random.default_rng()
        self.world: WorldState | None = None

    def _use_rules(self, scn: Scenario, rules: WorldRules) -> None:
        self.scenario = scn
        self.rules = rules
        self.n_uavs = rules.n_uavs
        self.n_users = rules.n_users
        self.slots = rules.slots
        self.mixture = rules.mixture
        self.moving = rules.moving

    def _draw_scenario(self, seed: int | None) -> None:
        """A family's episode: draw its scenario (module docstring, Scenario families)."""
        fam = self.family
        assert fam is not None
        if seed is not None:
            self._family_rng = family_rng(int(seed))
            self._family_seed, self._family_draws = int(seed), 0
            name = f"{fam.name}#{int(seed)}"
        else:
            if self._family_rng is None:
                self._family_rng = np.random.default_rng()
            self._family_draws += 1
            base = "unseeded" if self._family_seed is None else self._family_seed
            name = f"{fam.name}#{base}+{self._family_draws}"
        scn = fam.draw(self._family_rng, name=name)
        rules = self.rules.for_scenario(scn)
        got = radio_setup(scn, rules)
        if got != self._radio:
            raise ValueError(
                f"{fam.name}: draw {name!r} has {setup_text(got)}, the env was built for "
                f"{setup_text(self._radio)} (spaces are fixed at construction)"
            )
        self._use_rules(scn, rules)
        if rules.lattice != self.lattice:  # a family that draws its lattice
            self.lattice = lat = rules.lattice
            k, space = len(self.possible_agents), self.obs_mode.space
            self._point_of_node, self.obs_mode = adopt_lattice(*self._template, scn, k, lat, space)

    def episode_info(self) -> dict[str, Any]:
        """The drawn scenario's key figures for a family's episode (``scenario``, ``n_clusters``,
        ``n_users``, ``slots``, ``n_uavs``); empty for an env of one scenario."""
        if self.family is None:
            return {}
        scn = self.scenario
        return {
            "scenario": scn.name,
            "n_clusters": len(scn.users.clusters),
            "n_users": self.n_users,
            "slots": self.slots,
            "n_uavs": self.n_uavs,
        }

    # ---------------------------------------------------------------- spaces
    def observation_space(self, agent: str) -> spaces.Space:
        return self.observation_spaces[agent]

    def action_space(self, agent: str) -> spaces.Space:
        return self.action_spaces[agent]

    # ---------------------------------------------------------------- coverage
    def users_at(self, t: int) -> np.ndarray:
        """Users' positions (N, 2) in slot t of the current episode (known in advance: the oracle
        and the greedy look-ahead use this; a real UAV would not know it)."""
        return self._require_state().users_at(t)

    def cover_bits(self, pos: list[tuple[int, int]], t: int, level: int = 0) -> list[int]:
        """Coverage bitsets of hover points ``pos`` (half-cell coordinates) in slot t, for a UAV
        at altitude level ``level`` (0, the only one, without altitude levels)."""
        return self._require_state().coverages[level].points(pos, t)

    # ---------------------------------------------------------------- API
    def reset(self, seed: int | None = None, options: dict | None = None) -> tuple[dict, dict]:
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        if self.family is not None:
            self._draw_scenario(seed)
        self.world = self.rules.reset(self._rng)
        self.agents = self.possible_agents[: self.n_uavs]
        obs = self.obs_mode.reset(self.world)
        observations = {a: obs[i] for i, a in enumerate(self.agents)}
        infos: dict[str, dict[str, Any]] = {a: {} for a in self.agents}
        if self.masked:
            add_masks(self.agents, observations, infos, self.rules.action_masks(self.world))
        return observations, infos

    def _actions_list(self, actions: Mapping[str, Any]) -> list[int]:
        out: list[int] = []
        n_act = self.n_actions
        for a in self.agents:
            act = actions.get(a) if isinstance(actions, dict) else None
            if type(act) is int and 0 <= act < n_act:  # the common case, checked cheaply
                out.append(act)
                continue
            try:
                act = actions[a]
            except KeyError:
                raise ValueError(f"actions: no action for agent {a!r}") from None
            try:
                ai = int(act)
                ok = ai == act and 0 <= ai < n_act
            except (TypeError, ValueError):
                ok = False
            if not ok:
                raise ValueError(
                    f"actions[{a!r}]: expected an integer in 0..{n_act - 1}, got {act!r}"
                )
            out.append(ai)
        if len(actions) != self.n_uavs:
            extra = sorted(set(actions) - set(self.possible_agents))
            if not extra:
                idle = sorted(set(actions) - set(self.agents))
                raise ValueError(f"actions: agents not in this episode {idle}")
            raise ValueError(f"actions: unknown agents {extra}")
        return out

    def step(self, actions: Mapping[str, Any]) -> tuple[dict, dict, dict, dict, dict]:
        st = self.world
        if st is None:
            raise RuntimeError("reset() first")
        if not self.agents:
            raise RuntimeError("step() after the episode ended: call reset()")
        r = self.rules.step(st, self._actions_list(actions))
        obs = self.obs_mode.step(st)

        agents = self.agents
        done = st.t >= self.slots
        if len(agents) == 1:
            a0 = agents[0]
            observations = {a0: obs[0]}
            rewards = {a0: r.total[0]}
            terminations = {a0: done}
            truncations = {a0: False}
            infos = {a0: {name: getattr(r, name)[0] for name in TERM_NAMES}}
        else:
            observations = {a: obs[i] for i, a in enumerate(agents)}
            rewards = dict(zip(agents, r.total, strict=True))
            terminations = dict.fromkeys(agents, done)
            truncations = dict.fromkeys(agents, False)
            terms = [(name, getattr(r, name)) for name in TERM_NAMES]
            infos = {a: {name: term[i] for name, term in terms} for i, a in enumerate(agents)}
        if self._extra:
            self._extra_info(st, infos)
        if self.masked:
            add_masks(agents, observations, infos, self.rules.action_masks(st))
        if done:
            self.agents = []
        return observations, rewards, terminations, truncations, infos

    def _extra_info(self, st: WorldState, infos: dict[str, dict[str, Any]]) -> None:
        """``altitude`` (metres) with altitude levels, ``served`` with a capacity (docstring)."""
        levels, served = self._info_altitudes, self._info_served
        for i, a in enumerate(self.agents):
            info = infos[a]
            if levels is not None:
                info["altitude"] = levels[st.level[i]]
            if served:
                info["served"] = st.last_cov[i].bit_count()

    def action_mask(self, agent: int | str) -> np.ndarray:
        """UAV ``agent``'s legal actions now: int8 (n_actions,), 1 = legal (module docstring)."""
        k = self._index[agent] if isinstance(agent, str) else int(agent)
        return self.rules.action_masks(self._require_state())[k]

    def state(self) -> np.ndarray:
        """The global state (module docstring): a fresh float32 array in ``state_space``."""
        st = self._require_state()
        return self._state.vector(st, self.rules, self.lattice, self._point_of_node)

    # ---------------------------------------------------------------- look-ahead for the greedy baselines
    def action_rewards(
        self, agent: int | str, committed: Mapping[int, int] | None = None
    ) -> list[float]:
        """Eq. 1 reward that UAV ``agent`` would get for each of its actions (9, or 11 with
        altitude levels) in the coming slot.

        :meth:`uavmulti.sim.step.WorldRules.action_rewards` on this env's world: the env's own
        reward code term by term, with the users where they will be in that slot. ``committed``
        maps other UAV indices to the actions they will take (``greedy-seq``); UAVs not in it are
        left out (``greedy``: each UAV scores its actions alone).
        """
        st = self.world
        if st is None:
            raise RuntimeError("reset() first")
        k = self._index[agent] if isinstance(agent, str) else int(agent)
        return self.rules.action_rewards(st, k, committed)

    # ---------------------------------------------------------------- misc
    #: Attributes that are never mutated in place (frozen configs and rules, per-lattice tables):
    #: a deep copy shares them. The world's coverage tables are shared by the world's own copy.
    _SHARED_ON_COPY = frozenset(
        {
            "scenario",
            "family",
            "rules",
            "lattice",
            "coef",
            "mixture",
            "_point_of_node",
            "_act_space",
            "_alt_norm",
            "_state",
            "_info_altitudes",
            "_radio",
        }
    )

    def __deepcopy__(self, memo: dict[int, Any]) -> CoverageParallelEnv:
        """An independent copy (state, generator, observation buffers), sharing the immutable parts
        listed in ``_SHARED_ON_COPY`` (the greedy tests and look-ahead tools copy envs often)."""
        new = self.__class__.__new__(self.__class__)
        memo[id(self)] = new
        d = self.__dict__
        for k in self._SHARED_ON_COPY:
            if k in d:
                memo.setdefault(id(d[k]), d[k])
        for k, v in d.items():
            new.__dict__[k] = v if k in self._SHARED_ON_COPY else copy.deepcopy(v, memo)
        return new

    def _require_state(self) -> WorldState:
        if self.world is None:
            raise RuntimeError("reset() first")
        return self.world

    def episode_view(self, t: int | None = None) -> EpisodeView:
        """What a picture of slot ``t`` (default: now) shows (:mod:`uavmulti.envs.rendering`)."""
        return world_view(
            self.world,
            self.lattice,
            self.radius,
            self.slots,
            scenario=self.scenario.name,
            t=t,
            radii=self.rules.radii,
            altitudes=self.scenario.altitude_levels if self._n_levels > 1 else None,
            no_fly=self.scenario.area.no_fly,
            buildings=self.scenario.buildings,
        )

    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            return None
        return render_frame(self.episode_view())

    def close(self) -> None:
        pass


def parallel_env(
    scenario: Scenario | str,
    n_uavs: int | None = None,
    render_mode: str | None = None,
    **overrides: Any,
) -> CoverageParallelEnv:
    """The PettingZoo parallel env of a scenario (a :class:`Scenario`, path or bundled name)."""
    return CoverageParallelEnv(scenario, n_uavs=n_uavs, render_mode=render_mode, **overrides)


def raw_env(
    scenario: Scenario | str,
    n_uavs: int | None = None,
    render_mode: str | None = None,
    **overrides: Any,
):
    """The AEC version of :func:`parallel_env` (PettingZoo's parallel→AEC conversion)."""
    from pettingzoo.utils.conversions import parallel_to_aec

    return parallel_to_aec(
        parallel_env(scenario, n_uavs=n_uavs, render_mode=render_mode, **overrides)
    )


def env(
    scenario: Scenario | str,
    n_uavs: int | None = None,
    render_mode: str | None = None,
    **overrides: Any,
):
    """The AEC env, wrapped in PettingZoo's order-enforcing wrapper."""
    from pettingzoo.utils import wrappers

    return wrappers.OrderEnforcingWrapper(
        raw_env(scenario, n_uavs=n_uavs, render_mode=render_mode, **overrides)
    )
