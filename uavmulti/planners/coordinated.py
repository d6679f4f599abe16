"""The coordinating planner: destinations for the whole team, valued by the users a UAV can
still collect there per slot spent and handed out with claims over each region's users, then
claimed, move-by-move coverage (the ``coordinated`` policy's core,
:class:`uavmulti.policies.coordinated.CoordinatedPolicy`).

Every slot it replans from the env's current state, in three steps.

1. **Demand.** For every UAV state (grid node, and altitude level where there are levels) the
   number of users it would newly cover in the next slot (:class:`~.planning.PlanningView`: the
   episode's own coverage, so the channel, the levels and moving users are the env's).
2. **Destinations.** The hover states with demand, in order of the demand within ``region``
   cells around them (default 1), thinned so that two kept ones are at least ``spacing`` metres apart on the
   ground (default 2R, the diameter of a UAV's footprint), at most
   max(:data:`MIN_DESTINATIONS`, 3K) of them. Destination j's *region* is the uncovered users
   within ``reach`` metres of it (default 300 m) and its demand points within ``reach``
   (same level). A UAV ``d`` slots away (the lattice's moves: ``d = (|Δhx| + |Δhy|) / 2`` in
   half cells, plus the level difference) has ``s = T − t − d + 1`` slots there before the
   battery ends (with ``uavs.energy`` at most the slots its battery leaves there,
   :meth:`uavmulti.sim.energy.EnergyModel.slots_at`); it can collect ``g = min(unclaimed users of the region, the s best demand
   points' counts)`` (nothing when it cannot get there in time) and needs ``w`` slots for them
   (the fewest best points whose counts reach ``g``). Its value is the users per slot spent,
   ``g / (d + w)^power`` (power 1 by default), times ``keep`` within ``region`` cells of the
   UAV's previous destination. The assignment is greedy: the best (UAV, destination) pair
   takes its destination and claims the ``g`` region users nearest it, the other values are
   recomputed with what is left, until every UAV has one or nothing is worth anything. So two
   UAVs share a region only when one cannot collect it before the battery ends, and a far
   target that leaves too few slots there is dropped for a nearer one.
3. **Moves.** UAVs decide one after another (``uav_0`` first); each treats what the earlier ones
   claimed as covered. A UAV takes the best two-slot plan of the look-ahead search
   (:func:`~.lookahead.search`: the most unclaimed users, earlier first, then nearer the closest
   uncovered user) and claims its users when the plan covers someone and either the UAV is
   within ``region`` cells of its destination or the plan pays at least ``detour`` (default
   0.3) times the users per slot it expects at the destination; otherwise it travels: of the
   moves that bring it one slot nearer its destination, the one that covers the most unclaimed
   users on the way (ties: the lowest action), and claims them. A UAV so dwells at its
   destination only while it still covers new users there.

A UAV never idles while some user is still uncovered: every slot it covers new users or gets one
slot nearer a destination; one left without a destination (nothing worth anything before the
battery ends) heads for the nearest uncovered user anyway; only when every user is covered does
it stay.

With a capacity the counts and plans are the users the env would serve
(:meth:`~.planning.PlanningView.serve`). The planner is privileged (it reads every user's
position, as the look-ahead and the greedy baselines do) and draws no random numbers. Regions
are taken at the users' positions of the next slot (moving users are where they are now, not
where they will be when a UAV arrives).

Cost per slot: one pass over the states' coverage words (states × ⌈N/64⌉), a box filter, the
thinning, J × N distances for the regions, K rounds of the greedy assignment over K × J values
and, per UAV, the look-ahead's 9 + 81 candidates.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.ndimage import uniform_filter

from .lookahead import search
from .planning import PlanningView, unpack_users, words_of

__all__ = [
    "CoordinatedPlanner",
    "Decision",
    "DEFAULT_DETOUR",
    "DEFAULT_KEEP",
    "DEFAULT_POWER",
    "DEFAULT_REACH",
    "DEFAULT_REGION",
    "MIN_DESTINATIONS",
]

#: Cells around a point whose demand orders the destinations; "near" a destination.
DEFAULT_REGION = 1
#: The value factor of a destination near the UAV's previous one.
DEFAULT_KEEP = 1.0
#: The exponent of the distance discount of a destination's value.
DEFAULT_POWER = 1.0
#: Metres around a destination whose users count as its region's.
DEFAULT_REACH = 300.0
#: A UAV away from its destination covers on the way only where that pays this share of its rate there.
DEFAULT_DETOUR = 0.3
#: Destinations kept at least (else 3K).
MIN_DESTINATIONS = 48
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
    reach: float = DEFAULT_REACH
    detour: float = DEFAULT_DETOUR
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
        k_max = max(MIN_DESTINATIONS, 3 * len(self.view.states()))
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
        self, states: np.ndarray, dest: np.ndarray, counts: np.ndarray, free: np.ndarray, t: int
    ) -> tuple[list[int | None], np.ndarray]:
        """Each UAV's destination and the users per slot it expects there (module docstring)."""
        k = len(states)
        rates = np.zeros(k)
        if dest.size == 0:
            return [None] * k, rates
        v = self.view
        left = v.slots - t
        users = v.users(t + 1)[unpack_users(free, v.n_users)]
        rho2 = float(self.reach) ** 2
        dxy = self.ground[dest][:, None, :] - users[None, :, :]
        du2 = (dxy * dxy).sum(axis=2)
        member = du2 <= rho2  # (J, n): the users of each region
        near = np.argsort(du2, axis=1, kind="stable")  # nearest first: the order of claims
        # the demand points of each region, best first: what a UAV collects slot by slot
        pts = np.flatnonzero(counts > 0)
        pxy = self.ground[pts][None, :, :] - self.ground[dest][:, None, :]
        inside = ((pxy * pxy).sum(axis=2) <= rho2) & (
            self.level[pts][None, :] == self.level[dest][:, None]
        )
        sweep = np.where(inside, counts[pts][None, :], 0)
        sweep = -np.sort(-sweep, axis=1)
        prefix = np.concatenate([np.zeros((len(dest), 1)), np.cumsum(sweep, axis=1)], axis=1)
        n_pts = inside.sum(axis=1)
        d = self.dist(states[:, None], dest[None, :])  # (K, J)
        dwell_max = np.clip(left - d + 1, 0, None)
        e_left = v.energy_left()
        if e_left is not None and v.energy is not None:  # the slots its battery leaves there
            dwell_max = np.minimum(dwell_max, v.energy.slots_at(np.array(e_left)[:, None], d))
        cap = np.take_along_axis(prefix, np.minimum(dwell_max, n_pts[None, :]).T, axis=1).T
        open_ = np.ones(member.shape[1], dtype=bool)
        todo = np.ones(k, dtype=bool)
        out: list[int | None] = [None] * k
        prev = self.targets if len(self.targets) == k else [None] * k
        bonus = np.ones((k, len(dest)))
        for i, p in enumerate(prev):
            if p is not None and self.keep != 1.0:
                bonus[i, self.dist(np.int64(p), dest) <= self.region] = self.keep
        for _ in range(k):
            g = (member & open_[None, :]).sum(axis=1)  # (J,) users still unclaimed
            gain = np.minimum(g[None, :], cap)
            # slots to collect it: the fewest best points whose counts reach the gain
            dwell = np.empty_like(gain)
            for j in range(len(dest)):
                dwell[:, j] = np.searchsorted(prefix[j], gain[:, j], side="left")
            value = gain / (d + np.maximum(dwell, 1)) ** self.power * bonus
            value[~todo] = -1.0
            i, j = np.unravel_index(int(np.argmax(value)), value.shape)
            if value[i, j] <= 0:
                break
            out[int(i)], rates[i], todo[i] = int(dest[j]), gain[i, j] / max(dwell[i, j], 1), False
            mine = near[j][member[j][near[j]] & open_[near[j]]][: int(gain[i, j])]
            open_[mine] = False
        return out, rates

    def decide(self, t: int) -> list[Decision]:
        """Every UAV's action for slot ``t + 1`` (the env's ``world.t`` is ``t``)."""
        v = self.view
        left = v.slots - t
        states = np.array(v.states(), dtype=np.int64)
        free = ~words_of(v.covered(), v.words)
        counts = self._counts(free, t + 1)
        dest, _ = self._destinations(counts)
        targets, rates = self._assign(states, dest, counts, free, t)
        claimed = np.zeros(v.words, dtype=np.uint64)
        h = min(_HORIZON, left)
        out: list[Decision] = []
        for i, s in enumerate(states.tolist()):
            target = targets[i]
            if target is None:  # the nearest user nobody claimed, else the nearest uncovered one
                target = self._nearest_free(s, free & ~claimed, t + 1)
                target = self._nearest_free(s, free, t + 1) if target is None else target
            if target is None:
                out.append(Decision(0, None, "done"))
                continue
            avail = free & ~claimed
            plan = search(v, s, t, h, ~avail)
            got = sum(plan.new_per_slot)
            if got and (got >= self.detour * rates[i] * h or self.dist(s, target) <= self.region):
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
