"""The look-ahead search: a receding-horizon planner over h slots (the ``lookahead`` policy's
core, :class:`uavmulti.policies.lookahead.LookaheadPolicy`; the generalist's demonstrations).

In every slot each UAV enumerates all A^h action sequences of the next h slots (A = 9 moves, or 11
with altitude levels: climb and descend too; the env's move rule: a move that would leave the area,
a climb at the top or a descent at the bottom leaves the UAV where it is), scores each by the
number of distinct not-yet-covered users it would cover within those slots, and carries out the
first action of the best one; the next slot plans again (receding horizon). Near the end of the
battery the horizon shrinks to the slots left.

**Capacity** (at most C users served by one UAV in a slot): a sequence's users in each slot are
those the env would serve of the users it newly covers (all of them, or the C nearest,
:meth:`~uavmulti.planners.planning.PlanningView.serve`), so one UAV's claimed values are exactly
what the env gives. With several UAVs the env serves in UAV order within each slot, and a later
UAV can serve, earlier in the horizon, a user that an earlier UAV's plan counts on; the sequential
search cannot see that, so the plans' ``new_per_slot`` and ``covers`` are then those of the env's
own rules replaying the chosen sequences on a copy of the episode (``env.rules.step``): the
actions are the search's, the reported values the env's, never an estimate.

**Information.** The planner is *privileged* like the greedy baselines and the oracle: it reads
the users' positions in the coming slots (their draws, drift and jitter included) and the set
of users covered so far from the env's state. A real UAV would not know the future positions.

**Ties** decide most slots (far from every uncovered user all sequences score 0), so they are
broken in this order:

1. more users covered *earlier*: lexicographically larger per-slot counts of new users
   (otherwise "wait, then move in" ties with "move in, then wait" and the UAV can wait forever
   one move short of a cluster);
2. ending *nearer* the closest user still uncovered after the sequence, at the users' positions
   in the horizon's last slot (otherwise, with nothing within h moves, the UAV sits still);
   among buildings, the closest that some hover point covers in that slot (an indoor user whom
   no UAV can reach would otherwise hold a UAV beside it for the rest of the episode);
3. the lowest sequence index, i.e. the lowest first action, then the lowest second, ... (so the
   policy draws no random numbers: an episode depends only on its seed through the env).

**Several UAVs** plan one after another (``uav_0`` first), as ``greedy-seq`` decides: each later
UAV treats the users that the earlier UAVs' chosen sequences will cover within the horizon as
already covered, so two UAVs are never credited with the same users. A joint search over all
9^(h·K) combinations would be exact for the team but is out of reach beyond tiny K and h
(K = 4, h = 2 is 9^8 ≈ 43 million sequences per slot); the sequential search costs K·9^h.

Cost: A + A² + … + A^h candidate states per UAV and slot, scored with packed bitsets
(:mod:`uavmulti.planners.planning`). h ≤ :data:`MAX_HORIZON`; h = 4 already scores 7,380
sequences per UAV and slot with 9 actions (16,104 with 11).
"""

from __future__ import annotations

import copy
import numbers
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from .planning import PlanningView, int_of_words, unpack_users, words_of

if TYPE_CHECKING:
    from ..envs.coverage import CoverageParallelEnv

__all__ = [
    "DEFAULT_HORIZON",
    "MAX_HORIZON",
    "Plan",
    "check_horizon",
    "plan_team",
    "replayed",
    "search",
]

DEFAULT_HORIZON = 2
#: Largest accepted horizon (9^5 = 59,049 sequences per UAV and slot; 11^5 = 161,051 with levels).
MAX_HORIZON = 5


@dataclass(frozen=True)
class Plan:
    """One UAV's chosen sequence for the next ``len(actions)`` slots."""

    actions: tuple[int, ...]
    new_per_slot: tuple[int, ...]  # users it covers for the first time in each of those slots
    covers: int  # bitset of those users (not covered before, nor by an earlier UAV's plan)

    @property
    def value(self) -> int:
        """Distinct new users within the horizon (the search's objective)."""
        return sum(self.new_per_slot)


def search(view: PlanningView, node: int, t: int, h: int, taken: np.ndarray) -> Plan:
    """The best of the A^h action sequences of a UAV in state ``node`` (its grid node, plus
    ``level · (n+1)²`` with levels) after slot ``t``.

    ``taken``: (W,) uint64 users that count as covered already (covered so far, plus those the
    earlier UAVs' plans will cover). Objective and tie-breaks: see the module docstring.
    """
    free = ~taken
    n_act = view.n_actions
    nodes = np.array([node], dtype=np.int64)
    seen = np.zeros((1, view.words), dtype=np.uint64)
    counts: list[np.ndarray] = []
    for j in range(h):
        # level j+1 of the sequence tree: each parent's A children are contiguous, so a leaf's
        # index written in base A is its action sequence, first action most significant
        nodes = view.moves[nodes].reshape(-1)
        seen = np.repeat(seen, n_act, axis=0)
        counts = [np.repeat(c, n_act) for c in counts]
        new = view.cov(t + 1 + j)[nodes] & free
        new &= ~seen
        if view.capacity is not None:
            new = view.serve(new, nodes, t + 1 + j)
        seen |= new
        counts.append(np.bitwise_count(new).sum(axis=1, dtype=np.int64))
    total = counts[0].copy()
    for c in counts[1:]:
        total += c
    cand = np.flatnonzero(total == total.max())
    for c in counts[:-1]:  # 1. earlier coverage first (the last slot's count is then fixed)
        if cand.size == 1:
            break
        sub = c[cand]
        cand = cand[sub == sub.max()]
    best = int(cand[0])
    if cand.size > 1:  # 2. end nearer the closest user left uncovered; 3. lowest index
        left = seen[cand] ^ free  # free and not seen
        reach = view.coverable(t + h)
        if reach is not None:  # among buildings: only users some hover point covers
            left &= reach
        remaining = unpack_users(left, view.n_users)
        if remaining.any():
            users = view.users(t + h)
            ends = view.grid_xy[nodes[cand]]
            dx = ends[:, 0:1] - users[:, 0]
            dy = ends[:, 1:2] - users[:, 1]
            d2 = np.where(remaining, dx * dx + dy * dy, np.inf).min(axis=1)
            best = int(cand[int(np.argmin(d2))])
    actions = []
    s = best
    for _ in range(h):
        s, a = divmod(s, n_act)
        actions.append(a)
    return Plan(
        actions=tuple(reversed(actions)),
        new_per_slot=tuple(int(c[best]) for c in counts),
        covers=int_of_words(seen[best]),
    )


def replayed(env: CoverageParallelEnv, plans: list[Plan]) -> list[Plan]:
    """The plans with ``new_per_slot`` and ``covers`` as the env's own rules give them when a copy
    of the episode plays the K sequences together (each UAV credited with the users it serves
    that nobody had served before; the env's served sets of one slot are disjoint)."""
    world = copy.deepcopy(env.world)
    assert world is not None
    per: list[list[int]] = [[] for _ in plans]
    covers = [0] * len(plans)
    for j in range(len(plans[0].actions)):
        before = world.tally.covered
        env.rules.step(world, [p.actions[j] for p in plans])
        for k, served in enumerate(world.last_cov):
            new = served & ~before
            per[k].append(new.bit_count())
            covers[k] |= new
    return [
        Plan(actions=p.actions, new_per_slot=tuple(per[k]), covers=covers[k])
        for k, p in enumerate(plans)
    ]


def check_horizon(value: Any) -> int:
    ok = isinstance(value, numbers.Integral) and not isinstance(value, bool)
    if ok and 1 <= int(value) <= MAX_HORIZON:
        return int(value)
    raise ValueError(
        f"lookahead.horizon: expected an integer from 1 to {MAX_HORIZON}, got {value!r}"
    )


def plan_team(env: CoverageParallelEnv, view: PlanningView, horizon: int) -> list[Plan]:
    """Every UAV's chosen sequence from the env's current state, ``uav_0`` first (each later UAV
    treats what the earlier UAVs' plans cover as covered; with a capacity and several UAVs the
    values are the env's replay, :func:`replayed`)."""
    world = env.world
    assert world is not None
    t = world.t
    if t >= view.slots:
        raise RuntimeError("the episode is over: call reset()")
    h = min(horizon, view.slots - t)
    taken = words_of(view.covered(), view.words)
    plans = []
    for node in view.states():
        p = search(view, node, t, h, taken)
        if p.covers:
            taken = taken | words_of(p.covers, view.words)
        plans.append(p)
    if view.capacity is not None and len(plans) > 1:
        plans = replayed(env, plans)
    return plans
