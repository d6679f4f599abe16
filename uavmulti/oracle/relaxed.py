"""The oracle on episodes its searches do not model exactly: SINR coverage, batteries, no-fly zones.

The searches of :mod:`uavmulti.oracle.solve` score a plan by the per-node coverage of the
episode's tables and move by the lattice's move table. Three options of the env change what a
plan covers or where it may go; on each the oracle solves a **relaxation** (a problem whose best
value is at least the true one) for its bound, and reports the relaxed plan *replayed by the
env's own rules* (:func:`replay`) as its plan: an honest value a policy could reach, never above
the bound.

* ``coverage.model: sinr`` -- *no interference*. A user covered by SINR lies in its serving
  UAV's interference-free disk (the env requires it, so the subset holds exactly); that disk is
  the per-node coverage the instance is built from (SNR ≥ γ₀, with ``min_rate_bps`` the γ₀ of a
  user alone on its UAV, ``2^(r/B) − 1``: a shared rate ``B/n·log2(1 + SINR)`` is at most
  ``B·log2(1 + SNR)``). Every plan covers by SINR a subset of what it covers by the disks, so
  the disks' optimum bounds the SINR optimum. A landed UAV neither serves nor interferes, which
  can raise another UAV's SINR, but only within that UAV's disk: the bound still holds.
* ``uavs.energy`` -- *no landing after slot S*. A landed UAV covers nobody and only stays. Each
  flying slot draws at least ``e_min``, the cheapest action's energy, and a UAV flies slot s
  only while its battery is not empty after s − 1 slots, so no UAV covers anyone after slot
  ``S = ⌊B / e_min⌋ + 1`` (B the battery; a relative margin of 1e-12 covers the rounding of
  the repeated subtractions). A true trajectory's first S slots are a plan of the episode cut
  to S slots without batteries, covering at least as much (a landed UAV's stays cover its
  point there): the cut episode's optimum is the bound. The plan is searched on the cut episode
  and padded with stays; a plan that lands a UAV before slot S is searched again, once or
  twice, on the episode cut to the slots every UAV flew, and the best by the true rules kept.
  With charging points a UAV may fly longer than one battery lasts (and a landed one may fly
  again), so S = T: the episode without batteries, not cut.
* ``area.no_fly`` -- *zones open*. Zones only refuse moves (the UAV stays); coverage, starts
  (drawn by the env) and everything else are unchanged, so opening the zones can only add
  trajectories: the open episode's optimum is the bound. The plan is searched on the instance
  whose moves into a zone stay put (:func:`closed_moves`, the env's refusal), beside the open
  plan, so it never tries to enter a zone.

Any mix of the three relaxes each part at once. The chosen plan is the best of its candidates
by the true replay (users, then the smaller Σ first-coverage slot); ``optimal`` holds where the
replayed users reach the bound, ``delay_optimal`` never. The bound's label
(``method.split("/")[-1]``, the ``bound_method`` of ``evaluate --gap``) reads e.g.
``relaxed: no interference (lp)``: the relaxation, then the bound that proved the relaxed
problem. Deterministic as the searches are: counted work, no clock unless one is given.
"""

from __future__ import annotations

import copy
import dataclasses
import math
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Protocol, TypeVar

import numpy as np

from .beam import SMALL_BEAM, WIDE_BEAM, beam_search, coordinate_descent
from .clock import Clock
from .instance import Instance, plan_value
from .sequences import LOCAL_EVALS, improve_plan

if TYPE_CHECKING:
    from ..envs.coverage import CoverageParallelEnv

__all__ = [
    "ENERGY_MARGIN",
    "closed_moves",
    "flying_slots",
    "relaxations",
    "replay",
    "solve_relaxed",
]

Plan = list[list[int]]


class Solution(Protocol):
    """What :func:`solve_relaxed` reads of a search's result (an
    :class:`~uavmulti.oracle.solve.OracleSolution`, a dataclass)."""

    actions: Plan
    upper_bound: int
    method: str


S = TypeVar("S", bound=Solution)

#: Relative margin on ``battery / e_min`` in :func:`flying_slots` (float subtraction rounding).
ENERGY_MARGIN = 1e-12
#: Plans the local search by the env's own rules scores (:func:`_true_local`), times ``effort``.
TRUE_EVALS = 300
#: Extra searches on shorter cut episodes when a plan lands a UAV early (``uavs.energy``).
ENERGY_RETRIES = 2


def relaxations(env: CoverageParallelEnv) -> tuple[str, ...]:
    """What the oracle relaxes on ``env``'s episodes (module docstring); ``()``: nothing."""
    rules = env.rules
    out = []
    if rules.sinr is not None:
        out.append("no interference")
    if rules.energy is not None:
        out.append(f"no landing after slot {flying_slots(env)}")
    if rules.no_fly:
        out.append("zones open")
    return tuple(out)


def flying_slots(env: CoverageParallelEnv) -> int:
    """The last slot in which a UAV of ``env`` can still fly (cover), at most T (module
    docstring); T without batteries, and T with charging points (a UAV that charges may fly
    longer than one battery lasts, and a landed one may fly again)."""
    model = env.rules.energy
    if model is None or model.charging:
        return env.slots
    e_min = min(model.per_action)
    return min(env.slots, math.floor(model.battery_j * (1.0 + ENERGY_MARGIN) / e_min) + 1)


def closed_moves(env: CoverageParallelEnv, inst: Instance) -> np.ndarray:
    """``inst.succ`` with every move into a no-fly zone refused (the UAV keeps its state), as the
    env refuses it (every altitude level; :mod:`uavmulti.sim.legality`)."""
    lat = env.lattice
    blocked_nodes = set(env.rules.no_fly)
    blocked = np.array([lat.node(int(x), int(y)) in blocked_nodes for x, y in inst.points])
    here = np.arange(inst.n_points, dtype=np.int64)[:, None]
    return np.where(blocked[inst.succ], here, inst.succ)


def replay(env: CoverageParallelEnv, plan: Sequence[Sequence[int]]) -> tuple[int, int]:
    """(distinct users, Σ first-coverage slot) of ``plan`` played by the env's own rules on a copy
    of the episode (the env itself is not stepped)."""
    world = copy.deepcopy(env.world)
    assert world is not None
    total = 0
    for t, acts in enumerate(plan, start=1):
        env.rules.step(world, list(acts))
        total += t * world.newly[-1].bit_count()
    return world.distinct_users, total


def _legal(env: CoverageParallelEnv, plan: Plan) -> Plan:
    """``plan`` with every action the env would refuse (a move into a zone or out of the area, a
    landed UAV's move) replaced by a stay: the same trajectory, energy and coverage."""
    world = copy.deepcopy(env.world)
    assert world is not None
    out = []
    for acts in plan:
        masks = env.rules.action_masks(world)
        legal = [a if masks[i][a] else 0 for i, a in enumerate(acts)]
        env.rules.step(world, legal)
        out.append(legal)
    return out


class _Replayer:
    """A plan of ``env``'s episode played by the env's rules, with the world before every slot
    kept, so that a plan changed from slot t on is scored by replaying only slots t.. T."""

    def __init__(self, env: CoverageParallelEnv, plan: Plan) -> None:
        self.env = env
        self.set(plan)

    def set(self, plan: Plan) -> None:
        world = copy.deepcopy(self.env.world)
        assert world is not None
        self.plan, self.worlds, self.totals = plan, [], [0]
        for t, acts in enumerate(plan, start=1):
            self.worlds.append(copy.deepcopy(world))
            self.env.rules.step(world, acts)
            self.totals.append(self.totals[-1] + t * world.newly[-1].bit_count())
        self.value = (world.distinct_users, self.totals[-1])

    def score(self, plan: Plan, t0: int) -> tuple[int, int]:
        """(users, Σ first-coverage slot) of ``plan``, equal to the kept plan before slot t0 + 1."""
        world = copy.deepcopy(self.worlds[t0])
        total = self.totals[t0]
        for t in range(t0, len(plan)):
            self.env.rules.step(world, plan[t])
            total += (t + 1) * world.newly[-1].bit_count()
        return world.distinct_users, total


def _true_local(env: CoverageParallelEnv, plan: Plan, evals: int, clock: Clock) -> Plan:
    """First-improvement local search scored by the env's rules: one UAV's action in one slot
    changed at a time (UAV, then slot, then action order), at most ``evals`` plans scored."""
    rep = _Replayer(env, plan)
    n_act = env.rules.n_actions
    for k in range(env.n_uavs):
        for t in range(len(plan)):
            for a in range(n_act):
                if a == rep.plan[t][k]:
                    continue
                if evals <= 0 or clock.expired():
                    return rep.plan
                evals -= 1
                cand = [list(x) for x in rep.plan]
                cand[t][k] = a
                if _key(rep.score(cand, t)) > _key(rep.value):
                    rep.set(cand)
    return rep.plan


def _cut(inst: Instance, slots: int) -> Instance:
    """The episode of ``inst`` cut to its first ``slots`` slots."""
    if slots == inst.slots:
        return inst
    rows = slice(0, slots + 1)
    return dataclasses.replace(
        inst,
        slots=slots,
        cov_int=inst.cov_int[rows] if inst.moving else inst.cov_int,
        cov_words=inst.cov_words[rows] if inst.moving else inst.cov_words,
        users_xy=None if inst.users_xy is None else inst.users_xy[rows],
    )


def _pad(plan: Plan, slots: int, n_uavs: int) -> Plan:
    """``plan`` cut or padded with stays to ``slots`` slots."""
    return [list(a) for a in plan[:slots]] + [[0] * n_uavs for _ in range(slots - len(plan))]


def _flown(env: CoverageParallelEnv, plan: Plan) -> int:
    """Slots every UAV flies when ``plan`` is played by the env's rules (T if none lands)."""
    world = copy.deepcopy(env.world)
    assert world is not None
    for t, acts in enumerate(plan, start=1):
        if any(world.landed()):
            return t - 1
        env.rules.step(world, acts)
    return len(plan)


def _closed_plans(inst: Instance, start: Plan, clock: Clock, effort: float) -> list[Plan]:
    """Plans searched on the instance whose moves into zones stay put (no bound is claimed):
    the beams, coordinate descent and the local search from the best of them and ``start``."""
    plans = [start]
    plans.append(beam_search(inst, width=SMALL_BEAM[0], per_pos=SMALL_BEAM[1]))
    if not clock.expired():
        wide = (max(SMALL_BEAM[0], WIDE_BEAM[0] // inst.n_uavs), WIDE_BEAM[1])
        plans.append(beam_search(inst, width=wide[0], per_pos=wide[1]))
    best = max(plans, key=lambda p: _key(plan_value(inst, p)))
    if inst.n_uavs > 1 and not clock.expired():
        best = coordinate_descent(inst, best, clock=clock)
        plans.append(best)
    if inst.capacity is None and not clock.expired():
        plans.append(improve_plan(inst, best, max(1, int(LOCAL_EVALS * effort)), clock=clock)[0])
    return plans


def _key(value: tuple[int, int]) -> tuple[int, int]:
    return value[0], -value[1]


def solve_relaxed(
    env: CoverageParallelEnv,
    inst: Instance,
    search: Callable[[Instance, list[Plan]], S],
    seeds: Sequence[Plan],
    clock: Clock,
    effort: float,
    at_scale: bool,
) -> S:
    """The oracle's solution of the episode ``env`` was just reset to, by its relaxations
    (module docstring). ``inst`` is the episode's instance (disk coverage, open zones, no
    batteries); ``search(instance, seeds)`` the ordinary searches (:func:`uavmulti.oracle.solve.solve_episode`
    hands them in; the result is a copy of theirs on the relaxed episode); ``seeds`` plans of T slots to start from;
    ``at_scale``: skip the extra plan searches on the zones' instance."""
    what = relaxations(env)
    T, K = inst.slots, inst.n_uavs
    slots = flying_slots(env)
    relaxed = _cut(inst, slots)
    sol = search(relaxed, [_pad(p, slots, K) for p in seeds])
    plan_by = sol.method.split("/")[0]
    cands = [(plan_by, _pad(sol.actions, T, K)), *(("seed", _pad(p, T, K)) for p in seeds)]
    closed = None
    if env.rules.no_fly:
        closed = dataclasses.replace(relaxed, succ=closed_moves(env, relaxed))
        if not at_scale:
            found = _closed_plans(closed, sol.actions, clock, effort)
            cands += [("closed", _pad(p, T, K)) for p in found]
    if env.rules.energy is not None:
        plan, h = cands[0][1], slots
        for _ in range(ENERGY_RETRIES):
            flown = _flown(env, plan)
            if not 1 <= flown < h or clock.expired():
                break
            h = flown
            plan = _pad(search(_cut(relaxed if closed is None else closed, h), []).actions, T, K)
            cands.append((f"cut{h}", plan))
    scored = [(replay(env, p), name, p) for name, p in cands]
    (users, total), plan_by, plan = max(scored, key=lambda c: _key(c[0]))
    if (env.rules.sinr is not None or env.rules.energy is not None) and not at_scale:
        better = _true_local(env, plan, max(1, int(TRUE_EVALS * effort)), clock)
        v = replay(env, better)
        if _key(v) > _key((users, total)):
            (users, total), plan_by, plan = v, plan_by + "+true-local", better
    ub = sol.upper_bound
    bound_by = f"relaxed: {', '.join(what)} ({sol.method.split('/')[-1]})"
    if users > ub:
        raise AssertionError(
            f"oracle: a plan covers {users} users, above the {bound_by} upper bound {ub}; "
            "that relaxation is not one (a bug in the oracle)"
        )
    return dataclasses.replace(  # type: ignore[type-var]
        sol,
        actions=_legal(env, plan),
        distinct_users=users,
        optimal=users == ub,
        avg_delay=total / users if users else math.nan,
        method=f"{plan_by}/{bound_by}",
        delay_optimal=False,
    )
