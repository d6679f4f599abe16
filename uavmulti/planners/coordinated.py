"""The coordinating planner: destinations for the whole team by a min-cost assignment, then
claimed, move-by-move coverage (the ``coordinated`` policy's core,
:class:`uavmulti.policies.coordinated.CoordinatedPolicy`).

Every slot it replans from the env's current state, in three steps.

1. **Demand.** For every UAV state (grid node, and altitude level where there are levels) the
   number of users it would newly cover in the next slot (:class:`~.planning.PlanningView`: the
   episode's own coverage, so the channel, the levels and moving users are the env's). The
   *regional mass* of a state is the sum of those counts over the hover points within
   ``region`` cells (a box, at the same level): a UAV sent there finds that much to cover
   around it, not only under it.
2. **Destinations.** The hover states with demand, in order of regional mass, thinned so that
   two kept ones are at least ``spacing`` metres apart on the ground (default 2R, the diameter
   of a UAV's footprint: two UAVs there never cover the same user), at most ``3K`` of them. UAV i
   values destination j at ``M_j / (1 + d_ij)``: its mass discounted by the slots ``d_ij`` the
   UAV needs to get there (the lattice's moves: ``d = (|Δhx| + |Δhy|) / 2`` in half cells, plus
   the level difference), zero when it cannot get there before the battery ends; a destination
   within ``region`` cells of the UAV's previous one is worth ``keep`` times more (so that a UAV
   does not turn back and forth between two equal regions). Destinations are repeated when there
   are fewer than K (the k-th copy worth 1/k), and
   ``scipy.optimize.linear_sum_assignment`` gives each UAV one, maximising the total value.
3. **Moves.** UAVs decide one after another (``uav_0`` first); each treats what the earlier ones
   claimed as covered. A UAV within ``region`` cells of its destination covers: it takes the
   best two-slot plan of the look-ahead search (:func:`~.lookahead.search`: the most unclaimed
   users, earlier first, then nearer the closest uncovered user) and claims the users of that
   plan. A UAV farther away, or whose plan covers nobody, travels: of the moves that bring it
   one slot nearer its destination, the one that covers the most unclaimed users on the way
   (ties: the lowest action), and claims them.

A UAV never idles while some user is still uncovered: every slot it covers new users or gets one
slot nearer a destination with demand; when no user is reachable before the battery ends it
heads for the nearest uncovered user anyway; only when every user is covered does it stay.

With a capacity the counts and plans are the users the env would serve
(:meth:`~.planning.PlanningView.serve`). The planner is privileged (it reads every user's
position, as the look-ahead and the greedy baselines do) and draws no random numbers.

Cost per slot: one pass over the states' coverage words (states × ⌈N/64⌉), a box filter, the
thinning, a K × 3K assignment and, per UAV, the look-ahead's 9 + 81 candidates.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.ndimage import uniform_filter
from scipy.optimize import linear_sum_assignment

from .lookahead import search
from .planning import PlanningView, unpack_users, words_of

__all__ = ["CoordinatedPlanner", "Decision", "DEFAULT_KEEP", "DEFAULT_POWER", "DEFAULT_REGION"]

#: Cells around a destination that count as its region (its mass, "near it").
DEFAULT_REGION = 1
#: The value factor of a destination near the UAV's previous one.
DEFAULT_KEEP = 1.0
#: The exponent of the distance discount of a destination's value.
DEFAULT_POWER = 2.0
#: Slots of the look-ahead plan a UAV near its destination takes.
_HORIZON = 2


@dataclass(frozen=True)
class Decision:
    """One UAV's choice in a slot."""

    action: int
    target: int | None  # its destination state (None: no user left)
    mode: str  # "cover", "travel" or "done"


@dataclass
class CoordinatedPlanner:
    """The planner of one episode (module docstring): :meth:`decide` once per slot."""

    view: PlanningView
    region: int = DEFAULT_REGION
    keep: float = DEFAULT_KEEP
    spacing: float | None = None  # metres; None: 2R
    radius: float = 0.0
    power: float = DEFAULT_POWER
    targets: list[int | None] = field(default_factory=list)

    def __post_init__(self) -> None:
        v = self.view
        g = v.n_nodes
        side = math.isqrt(g)
        self.side_nodes = side
        states = np.arange(v.moves.shape[0], dtype=np.int64)
        node = states % g
        self.level = states // g
        self.hx, self.hy = node // side, node % side
        #: hover points: corners and centres (both half coordinates of one parity), outside
        #: the no-fly zones
        self.valid = ((self.hx - self.hy) % 2 == 0) & ~v.forbidden
        self.ground = v.grid_xy
        if self.spacing is None:
            self.spacing = 2.0 * self.radius

    # ------------------------------------------------------------------ geometry
    def dist(self, a: np.ndarray | int, b: np.ndarray | int) -> np.ndarray:
        """Slots from state(s) ``a`` to state(s) ``b`` (broadcast)."""
        return (np.abs(self.hx[a] - self.hx[b]) + np.abs(self.hy[a] - self.hy[b])) // 2 + np.abs(
            self.level[a] - self.level[b]
        )

    # ------------------------------------------------------------------ the slot
    def _counts(self, avail: np.ndarray, t: int) -> np.ndarray:
        v = self.view
        new = v.cov(t) & avail
        if v.capacity is not None:
            new = v.serve(new, np.arange(new.shape[0]), t)
        counts = np.bitwise_count(new).sum(axis=1, dtype=np.int64)
        counts[~self.valid] = 0
        return counts

    def _destinations(self, counts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Candidate destinations (states) and their regional masses, thinned."""
        side, levels = self.side_nodes, self.view.n_levels
        grid = counts.reshape(levels, side, side).astype(np.float64)
        w = 4 * self.region + 1  # ``region`` cells each way, in half cells
        mass = uniform_filter(grid, size=(1, w, w), mode="constant") * (w * w)
        mass = mass.reshape(-1)
        mass[counts == 0] = 0.0
        order = np.flatnonzero(mass > 0)
        order = order[np.argsort(-mass[order], kind="stable")]
        k_max = 3 * len(self.view.states())
        picked: list[int] = []
        xy = self.ground
        sp2 = float(self.spacing) ** 2
        blocked = np.zeros(len(order), dtype=bool)
        cand_xy = xy[order]
        for i in range(len(order)):
            if blocked[i]:
                continue
            picked.append(int(order[i]))
            if len(picked) >= k_max:
                break
            d = cand_xy[i + 1 :] - cand_xy[i]
            blocked[i + 1 :] |= (d * d).sum(axis=1) < sp2
        sel = np.array(picked, dtype=np.int64)
        return sel, mass[sel]

    def _assign(
        self, states: np.ndarray, dest: np.ndarray, mass: np.ndarray, left: int
    ) -> list[int | None]:
        k = len(states)
        if dest.size == 0:
            return [None] * k
        copies = max(1, -(-k // dest.size))
        d = self.dist(states[:, None], dest[None, :])  # (K, J)
        value = mass[None, :] / (1.0 + d) ** self.power
        value[d > left] = 0.0
        for i, prev in enumerate(self.targets[:k] if self.targets else []):
            if prev is not None:
                near = self.dist(np.int64(prev), dest) <= self.region
                value[i, near] *= self.keep
        if copies > 1:
            value = np.concatenate([value / (c + 1) for c in range(copies)], axis=1)
        rows, cols = linear_sum_assignment(value, maximize=True)
        out: list[int | None] = [None] * k
        for r, c in zip(rows, cols, strict=True):
            if value[r, c] > 0:
                out[int(r)] = int(dest[c % dest.size])
        return out

    def decide(self, t: int) -> list[Decision]:
        """Every UAV's action for slot ``t + 1`` (the env's ``world.t`` is ``t``)."""
        v = self.view
        left = v.slots - t
        states = np.array(v.states(), dtype=np.int64)
        free = ~words_of(v.covered(), v.words)
        counts = self._counts(free, t + 1)
        dest, mass = self._destinations(counts)
        targets = self._assign(states, dest, mass, left)
        claimed = np.zeros(v.words, dtype=np.uint64)
        h = min(_HORIZON, left)
        out: list[Decision] = []
        for i, s in enumerate(states.tolist()):
            target = targets[i]
            if target is None:
                target = self._nearest_free(s, free & ~claimed, t + 1)
            if target is None:
                out.append(Decision(0, None, "done"))
                continue
            avail = free & ~claimed
            plan = search(v, s, t, h, ~avail)
            if plan.covers:
                claimed |= words_of(plan.covers, v.words)
                out.append(Decision(plan.actions[0], target, "cover"))
                continue
            action, got = self._travel(s, target, avail, t + 1)
            claimed |= got
            out.append(Decision(action, target, "travel"))
        self.targets = [d.target for d in out]
        return out

    def _travel(self, s: int, target: int, avail: np.ndarray, t: int) -> tuple[int, np.ndarray]:
        """The move one slot nearer ``target`` that covers the most unclaimed users."""
        v = self.view
        nxt = v.moves[s]
        d = self.dist(nxt, target)
        ok = np.flatnonzero(d < self.dist(s, target))
        if ok.size == 0:  # at the destination: the best move from here
            ok = np.arange(len(nxt))
        new = v.cov(t)[nxt[ok]] & avail
        if v.capacity is not None:
            new = v.serve(new, nxt[ok], t)
        gain = np.bitwise_count(new).sum(axis=1)
        j = int(np.argmax(gain))
        return int(ok[j]), new[j]

    def _nearest_free(self, s: int, avail: np.ndarray, t: int) -> int | None:
        """The hover state nearest the nearest uncovered user (None: nobody left)."""
        v = self.view
        left = unpack_users(avail, v.n_users)
        if not left.any():
            return None
        users = v.users(t)[left]
        here = self.ground[s]
        u = users[int(np.argmin(((users - here) ** 2).sum(axis=1)))]
        same = np.flatnonzero(self.valid & (self.level == self.level[s]))
        return int(same[int(np.argmin(((self.ground[same] - u) ** 2).sum(axis=1)))])
