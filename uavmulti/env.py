"""
# UAV coverage (``uavmulti_coverage_v0``)

K UAV-mounted base stations hover over a square area for T slots and try to cover as many
*distinct* ground users as possible, as early and as fairly as possible (the paper in
``shared/paper``; K = 1 is the paper's setting). Model and interface: SPEC.md.

| | |
|---|---|
| Agents | ``uav_0`` … ``uav_{K-1}`` (K = ``uavs.count`` or ``n_uavs``) |
| Action space | ``Discrete(9)``: 0 stay, 1 N (0,+l), 2 NE (+l/2,+l/2), 3 E (+l,0), 4 SE, 5 S, 6 SW, 7 W, 8 NW |
| Observation space | ``paper`` mode: ``Box(0, 1, (H, 5), float32)``, the same object for every UAV |
| Parallel API | yes; ``uavmulti.env(...)`` is the AEC version |
| Import | ``uavmulti.parallel_env(scenario, n_uavs=None, render_mode=None, **overrides)`` |

## Description
The UAVs move on the hover lattice of the cell corners and centres (221 points for 10×10 cells).
In every slot each UAV takes one action, then the users move (if the scenario's clusters are
mobile), then a user is *covered* in the slot if it lies within ``coverage_radius`` of a UAV.

## Observation (per UAV, ``paper`` mode)
H rows (``observation.history``, default 10), newest last:
``(x/L, y/L, users covered by this UAV in that slot / N, visited-before flag, remaining slots / T)``.
Before H slots exist the window repeats its oldest row (the start state). Other modes:
``uavmulti.observations.OBSERVATION_MODES``.

## Rewards (paper Eq. 1; each term is in ``info[agent]``)
``r = new_users + new_point + fairness + penalty + overlap``:
- ``new_users`` ΔN_t: users covered for the first time by any UAV in this slot; in the default
  ``individual`` mode each is split equally among the UAVs covering it, in ``team`` mode every
  UAV gets the team's total;
- ``new_point`` g·V_t: g (0.2) when no UAV hovered at this point in an earlier slot (the start
  position before slot 1 does not count);
- ``fairness`` F_t: Jain's index of the users' cumulative coverage counts (0 until someone is
  covered), shared by all UAVs (``reward.fairness: false`` drops it);
- ``penalty`` p_t: P (−1) when the action would have left the area; the UAV then stays;
- ``overlap``: ``reward.overlap_penalty`` (default 0) when another UAV hovers at the same point.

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

## Version history
- v0: initial release.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from .config import Scenario, load_scenario
from .observations import ObservationMode, WorldState, make_observation_mode
from .rewards import RewardCoefficients, Tally, bits_of, candidate_totals, overlap_flags, slot_rewards
from .users import jitter_offsets, mixture_of, sample_users, users_at
from .world import N_ACTIONS, Lattice, apply_moves, coverage, coverage_table

__all__ = ["CoverageParallelEnv", "parallel_env", "env", "raw_env"]


class CoverageParallelEnv(ParallelEnv):
    """PettingZoo parallel env of K UAVs covering ground users. See the module docstring."""

    metadata = {"name": "uavmulti_coverage_v0", "render_modes": ["rgb_array"], "is_parallelizable": True, "render_fps": 4}

    def __init__(
        self,
        scenario: Scenario | str,
        n_uavs: int | None = None,
        render_mode: str | None = None,
        **overrides: Any,
    ) -> None:
        scn = load_scenario(scenario)
        if n_uavs is not None:
            overrides = {"n_uavs": n_uavs, **overrides}
        scn = scn.replace(**overrides)
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise ValueError(f"render_mode: {render_mode!r} is not one of None, 'rgb_array'")
        self.scenario = scn
        self.render_mode = render_mode
        self.n_uavs = scn.uavs.count
        self.n_users = scn.users.count
        self.slots = scn.uavs.slots
        self.radius = scn.coverage_radius
        self.lattice = Lattice(scn.area.side, scn.area.cells_per_side)
        self.coef = RewardCoefficients.from_config(scn.reward)
        self.mixture = mixture_of(scn)
        self.moving = self.mixture.moving

        self.possible_agents = [f"uav_{i}" for i in range(self.n_uavs)]
        self.agents: list[str] = []
        self._index = {a: i for i, a in enumerate(self.possible_agents)}
        self.obs_mode: ObservationMode = make_observation_mode(scn, self.n_uavs, self.lattice)
        self._obs_space = self.obs_mode.space
        self._act_space = spaces.Discrete(N_ACTIONS)
        self.observation_spaces = {a: self._obs_space for a in self.possible_agents}
        self.action_spaces = {a: self._act_space for a in self.possible_agents}

        n = self.lattice.n
        self._grid_xy = self.lattice.grid_h() * self.lattice.half  # ((n+1)², 2) metres, node order
        self._points_h = [tuple(map(int, p)) for p in self.lattice.points()]
        st = scn.uavs.start
        self._start_h: list[tuple[int, int]] | None = None
        if isinstance(st, list):
            pts = [tuple(map(int, p)) for p in self.lattice.to_half(np.array(st, dtype=np.float64))]
            self._start_h = pts * self.n_uavs if len(pts) == 1 else pts
        elif st == "center":
            self._start_h = [(n // 2, n // 2)] * self.n_uavs
        self._rng = np.random.default_rng()
        self.state: WorldState | None = None
        self._cov_table: list[int] | None = None  # stationary users: coverage bitset per grid node

    # ---------------------------------------------------------------- spaces
    def observation_space(self, agent: str) -> spaces.Space:
        return self.observation_spaces[agent]

    def action_space(self, agent: str) -> spaces.Space:
        return self.action_spaces[agent]

    # ---------------------------------------------------------------- coverage
    def users_at(self, t: int) -> np.ndarray:
        """Users' positions (N, 2) in slot t of the current episode (known in advance: the oracle
        and the greedy look-ahead use this; a real UAV would not know it)."""
        st = self._require_state()
        return users_at(st.xy0, st.velocity, t, st.jitter_cum)

    def cover_bits(self, pos: list[tuple[int, int]], t: int) -> list[int]:
        """Coverage bitsets of hover points ``pos`` (half-cell coordinates) in slot t."""
        if self._cov_table is not None:
            n1 = self.lattice.n + 1
            table = self._cov_table
            return [table[x * n1 + y] for x, y in pos]
        xy = np.array(pos, dtype=np.float64).reshape(-1, 2) * self.lattice.half
        return bits_of(coverage(xy, self.users_at(t), self.radius))

    # ---------------------------------------------------------------- API
    def reset(self, seed: int | None = None, options: dict | None = None) -> tuple[dict, dict]:
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        rng = self._rng
        k, n_users, T = self.n_uavs, self.n_users, self.slots
        xy0, comp = sample_users(rng, n_users, self.mixture)
        if self._start_h is None:  # random start: a uniform hover point per UAV
            pos = [self._points_h[i] for i in rng.integers(0, len(self._points_h), size=k)]
        else:
            pos = list(self._start_h)
        velocity = self.mixture.velocities[comp] if self.moving else None
        jitter = jitter_offsets(rng, n_users, T, self.mixture.jitter_std) if self.moving else None
        self._cov_table = None if self.moving else coverage_table(self.lattice, xy0, self.radius)
        n1 = self.lattice.n + 1
        self.state = WorldState(
            t=0, slots=T, pos=pos, nodes=[x * n1 + y for x, y in pos], xy0=xy0, velocity=velocity,
            jitter_cum=jitter, cluster=comp, visited=set(), tally=Tally(n_users), newly=[], curve=[],
            last_cov=[], last_revisit=[False] * k, trajectory=[pos],
        )
        self.agents = self.possible_agents[:]
        obs = self.obs_mode.reset(self.state)
        return {a: obs[i] for i, a in enumerate(self.agents)}, {a: {} for a in self.agents}

    def _actions_list(self, actions: Mapping[str, Any]) -> list[int]:
        out: list[int] = []
        for a in self.possible_agents:
            try:
                act = actions[a]
            except KeyError:
                raise ValueError(f"actions: no action for agent {a!r}") from None
            try:
                ai = int(act)
                ok = ai == act and 0 <= ai < N_ACTIONS
            except (TypeError, ValueError):
                ok = False
            if not ok:
                raise ValueError(f"actions[{a!r}]: expected an integer in 0..{N_ACTIONS - 1}, got {act!r}")
            out.append(ai)
        if len(actions) != self.n_uavs:
            extra = sorted(set(actions) - set(self.possible_agents))
            raise ValueError(f"actions: unknown agents {extra}")
        return out

    def step(self, actions: Mapping[str, Any]) -> tuple[dict, dict, dict, dict, dict]:
        st = self._require_state()
        if not self.agents:
            raise RuntimeError("step() after the episode ended: call reset()")
        act = self._actions_list(actions)
        # 1. UAVs move (an out-of-area action is not carried out); 2. users move (slot t)
        pos, out = apply_moves(st.pos, act, self.lattice.n)
        t = st.t + 1
        n1 = self.lattice.n + 1
        nodes = [x * n1 + y for x, y in pos]
        # 3. this slot's coverage and reward
        cov = self.cover_bits(pos, t)
        visited = st.visited
        new_point = [p not in visited for p in nodes]
        overlap = overlap_flags(nodes) if self.n_uavs > 1 else None
        r = slot_rewards(cov, new_point, out, overlap, st.tally, self.coef)
        # 4. book-keeping
        st.tally = st.tally.add(r.covered_now)
        visited.update(nodes)
        st.newly.append(r.newly)
        st.curve.append(st.tally.covered.bit_count())
        st.t, st.pos, st.nodes, st.last_cov = t, pos, nodes, cov
        st.last_revisit = [not v for v in new_point]
        st.trajectory.append(pos)
        obs = self.obs_mode.step(st)

        agents = self.agents
        done = t >= self.slots
        observations = {a: obs[i] for i, a in enumerate(agents)}
        rewards = dict(zip(agents, r.total))
        terminations = dict.fromkeys(agents, done)
        truncations = dict.fromkeys(agents, False)
        infos = {
            a: {
                "new_users": r.new_users[i],
                "new_point": r.new_point[i],
                "fairness": r.fairness[i],
                "penalty": r.penalty[i],
                "overlap": r.overlap[i],
            }
            for i, a in enumerate(agents)
        }
        if done:
            self.agents = []
        return observations, rewards, terminations, truncations, infos

    # ---------------------------------------------------------------- look-ahead for the greedy baselines
    def action_rewards(self, agent: int | str, committed: Mapping[int, int] | None = None) -> list[float]:
        """Eq. 1 reward that UAV ``agent`` would get for each of the 9 actions in the coming slot.

        Computed by :func:`uavmulti.rewards.slot_rewards`, the env's own reward code, on the state
        at the start of the slot (users where they will be in that slot). ``committed`` maps
        other UAV indices to the actions they will take (``greedy-seq``); UAVs not in it are
        left out (``greedy``: each UAV scores its actions alone).
        """
        st = self._require_state()
        k = self._index[agent] if isinstance(agent, str) else int(agent)
        others = sorted(j for j in (committed or {}) if j != k)
        t = st.t + 1
        n, n1 = self.lattice.n, self.lattice.n + 1
        o_pos, o_out = apply_moves([st.pos[j] for j in others], [committed[j] for j in others], n)  # type: ignore[index]
        o_nodes = [x * n1 + y for x, y in o_pos]
        c_pos, c_out = apply_moves([st.pos[k]] * N_ACTIONS, range(N_ACTIONS), n)
        c_nodes = [x * n1 + y for x, y in c_pos]
        cov = self.cover_bits(o_pos + c_pos, t)
        m = len(others)
        visited = st.visited
        return candidate_totals(
            cov[:m], [p not in visited for p in o_nodes], o_out, o_nodes,
            cov[m:], [p not in visited for p in c_nodes], c_out, c_nodes, st.tally, self.coef,
        )

    # ---------------------------------------------------------------- misc
    def _require_state(self) -> WorldState:
        if self.state is None:
            raise RuntimeError("reset() first")
        return self.state

    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            return None
        from .rendering import render_frame

        return render_frame(self)

    def close(self) -> None:
        pass


def parallel_env(
    scenario: Scenario | str, n_uavs: int | None = None, render_mode: str | None = None, **overrides: Any
) -> CoverageParallelEnv:
    """The PettingZoo parallel env of a scenario (a :class:`Scenario`, path or bundled name)."""
    return CoverageParallelEnv(scenario, n_uavs=n_uavs, render_mode=render_mode, **overrides)


def raw_env(scenario: Scenario | str, n_uavs: int | None = None, render_mode: str | None = None, **overrides: Any):
    """The AEC version of :func:`parallel_env` (PettingZoo's parallel→AEC conversion)."""
    from pettingzoo.utils.conversions import parallel_to_aec

    return parallel_to_aec(parallel_env(scenario, n_uavs=n_uavs, render_mode=render_mode, **overrides))


def env(scenario: Scenario | str, n_uavs: int | None = None, render_mode: str | None = None, **overrides: Any):
    """The AEC env, wrapped in PettingZoo's order-enforcing wrapper."""
    from pettingzoo.utils import wrappers

    return wrappers.OrderEnforcingWrapper(raw_env(scenario, n_uavs=n_uavs, render_mode=render_mode, **overrides))
