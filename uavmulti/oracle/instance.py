"""One episode as the oracle sees it: UAV states, moves, coverage bitsets, and plan values.

An :class:`Instance` is built once per episode from a reset env (:func:`build_instance`); every
search of the oracle reads it and nothing else.

**States.** A UAV's state is a hover point and an altitude level. With ``L`` levels and ``P``
hover points there are ``S = L·P`` states, numbered level-major: state ``l·P + p`` is hover point
``p`` (the lattice's point order) at level ``l``. With one level (every disk scenario) the states
*are* the hover points, and every array is the one the oracle has always used. ``succ`` is the
move rule per state: the 9 lattice moves keep the level; with several levels action 9 climbs one
level and action 10 descends one, a climb at the top or a descent at the bottom leaving the UAV
where it is (as the env refuses them). The fewest actions between two states is the planar
distance ``(|dx| + |dy|) / 2`` in half cells plus the level difference (an action changes either
the hover point or the level, never both).

**Coverage** of each state in each slot comes from the episode's own tables
(``world.coverages[l]``, the ones the env steps with: disk or air-to-ground radius per level,
random line of sight, users on tracks), kept twice: as Python integers (one bit per user, for the
sequence searches) and as uint64 words (for the vectorised beam). One row serves every slot when
the episode's coverage is static (stationary users, no random line of sight); otherwise there is
a row per slot (row 0, the start, covers nobody).

**Capacity** (``capacity``: at most C users served by one UAV in a slot): the searches that
honour it read ``capacity`` and the users' positions; the others need ``capacity=None`` (the
uncapacitated instance, :meth:`Instance.uncapacitated`), whose best value bounds the
capacitated one from above because the users a UAV serves are a subset of those it covers.

Also here: :func:`plan_value`, which scores a plan as the env does (capacity included), and
:func:`trivial_bound`, the reachability upper bound every other bound starts from.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..lattice import move_table
from ..sim.slot import level_move_targets

if TYPE_CHECKING:
    from ..envs.coverage import CoverageParallelEnv

__all__ = [
    "Instance",
    "build_instance",
    "nearest_new",
    "plan_value",
    "serve_words",
    "trivial_bound",
]

_WORD = 64


@dataclass
class Instance:
    """One episode as arrays: UAV states, moves, and who each state covers in each slot."""

    n_uavs: int
    slots: int
    n_users: int
    points: np.ndarray  # (S, 2) half-cell coordinates of each state's hover point
    start: list[int]  # K state indices
    succ: np.ndarray  # (S, A) state index after each action (the env's move rule)
    moving: bool  # one coverage row per slot (the episode's coverage is not static)
    cov_int: list[list[int]]  # [t][s] coverage bitsets (Python ints); one row when static
    cov_words: np.ndarray  # (rows, S, words) uint64, the same bitsets
    levels: np.ndarray | None = None  # (S,) level of each state; None: one level
    capacity: int | None = None  # users one UAV serves in a slot at most; None: no limit
    xy_states: np.ndarray | None = None  # (S, 2) metres of each state's hover point (capacity)
    users_xy: list[np.ndarray] | None = None  # [t] (N, 2) users in slot t, t = 0..T (capacity)

    @property
    def n_points(self) -> int:
        """Number of states (hover points × levels)."""
        return int(self.points.shape[0])

    @property
    def n_actions(self) -> int:
        return int(self.succ.shape[1])

    @property
    def n_levels(self) -> int:
        return 1 if self.levels is None else int(self.levels.max()) + 1

    def row(self, t: int) -> int:
        """Row of the coverage tables for slot t."""
        return t if self.moving else 0

    def uncapacitated(self) -> Instance:
        """The same episode without the capacity limit (its values bound the capacitated ones)."""
        return dataclasses.replace(self, capacity=None)

    def dist_from(self, p: int) -> np.ndarray:
        """(S,) fewest actions from state ``p`` to every state.

        On the lattice an axial move changes one half-cell coordinate by 2 and a diagonal one both
        by 1, so the fewest moves between two points is ``(|dx| + |dy|) / 2``; a level change is
        one more action per level.
        """
        d = np.abs(self.points - self.points[p]).sum(axis=1)
        d = d // 2
        if self.levels is not None:
            d += np.abs(self.levels - self.levels[p])
        return d

    def distances(self, idx: list[int] | None = None) -> list[list[int]]:
        """Pairwise fewest actions between the states ``idx`` (default all), as nested lists."""
        pts = self.points if idx is None else self.points[idx]
        d = np.abs(pts[:, None, :] - pts[None, :, :]).sum(axis=2) // 2
        if self.levels is not None:
            lv = self.levels if idx is None else self.levels[idx]
            d += np.abs(lv[:, None] - lv[None, :])
        return d.tolist()

    def reach_distance(self) -> np.ndarray:
        """(S,) fewest actions from the nearest UAV start to each state (reachable in slot t: ≤ t)."""
        return np.min([self.dist_from(s) for s in self.start], axis=0)


def _words(bits: list[int], nw: int) -> np.ndarray:
    mask = (1 << _WORD) - 1
    return np.array([[(b >> (_WORD * w)) & mask for w in range(nw)] for b in bits], dtype=np.uint64)


def build_instance(env: CoverageParallelEnv) -> Instance:
    """The instance of the episode ``env`` was just reset to (the env is not stepped)."""
    st = env.world
    if st is None:
        raise RuntimeError("oracle: reset() the env first")
    rules = env.rules
    lat = env.lattice
    pts = lat.points()
    pos_list = [(int(x), int(y)) for x, y in pts]
    index = {lat.node(x, y): i for i, (x, y) in enumerate(pos_list)}  # grid node -> point
    target = move_table(lat.n).target  # the lattice's move rule, per grid node
    succ = np.array(
        [[index[q] for q in target[lat.node(x, y)]] for x, y in pos_list], dtype=np.int64
    )
    n_levels = rules.n_levels
    coverages = (st.coverage,) if n_levels == 1 else st.coverages
    moving = not all(c.static for c in coverages)
    rows = range(env.slots + 1) if moving else [1]
    if n_levels == 1:
        cov_int = [coverages[0].points(pos_list, t) for t in rows]
        levels = None
        points = pts
    else:
        succ = level_move_targets(succ, n_levels)
        cov_int = [[b for c in coverages for b in c.points(pos_list, t)] for t in rows]
        levels = np.repeat(np.arange(n_levels, dtype=np.int64), len(pts))
        points = np.tile(pts, (n_levels, 1))
    if moving:
        cov_int[0] = [0] * len(cov_int[0])  # the start is not a coverage slot
    nw = max(1, -(-env.n_users // _WORD))
    cov_words = np.stack([_words(r, nw) for r in cov_int])
    n_p = len(pts)
    start = [
        lv * n_p + index[lat.node(int(x), int(y))]
        for (x, y), lv in zip(st.pos, st.level, strict=True)
    ]
    capacity = rules.capacity
    xy_states = users_xy = None
    if capacity is not None:
        xy_states = points * lat.half
        users_xy = [st.users_at(t) for t in range(env.slots + 1)]
    return Instance(
        n_uavs=env.n_uavs,
        slots=env.slots,
        n_users=env.n_users,
        points=points,
        start=start,
        succ=succ,
        moving=moving,
        cov_int=cov_int,
        cov_words=cov_words,
        levels=levels,
        capacity=capacity,
        xy_states=xy_states,
        users_xy=users_xy,
    )


def nearest_new(inst: Instance, new: int, state: int, t: int) -> int:
    """The users a UAV in ``state`` serves in slot t out of ``new`` (the users it covers that are
    not served yet): all of them when at most ``capacity``, else the ``capacity`` nearest
    (horizontal distance, float64 squared, then the lower user index), the env's rule."""
    cap = inst.capacity
    if cap is None or new.bit_count() <= cap:
        return new
    assert inst.xy_states is not None and inst.users_xy is not None
    idx = []
    b = new
    while b:
        low = b & -b
        idx.append(low.bit_length() - 1)
        b ^= low
    users = inst.users_xy[t][idx]
    x, y = inst.xy_states[state]
    dx = users[:, 0] - x
    dy = users[:, 1] - y
    d2 = dx * dx + dy * dy
    out = 0
    for i in np.argsort(d2, kind="stable")[:cap].tolist():
        out |= 1 << idx[i]
    return out


#: Rows of bool users per block in :func:`serve_words` (bounds its temporary arrays).
_SERVE_BLOCK = 4096


def serve_words(
    new: np.ndarray, uav_xy: np.ndarray, users_xy: np.ndarray, capacity: int | None
) -> np.ndarray:
    """Vectorised :func:`nearest_new`: ``new`` (m, W) uint64, the users each of m UAV positions
    ``uav_xy`` (m, 2) metres covers and nobody has served yet -> the users it serves, all of
    them when at most ``capacity``, else the ``capacity`` nearest to it among ``users_xy``
    (N, 2) (horizontal distance, float64 squared, then the lower user index). Rows within the
    capacity are returned unchanged; ``new`` itself is not modified."""
    if capacity is None:
        return new
    cnt = np.bitwise_count(new).sum(axis=-1)
    over = np.flatnonzero(cnt > capacity)
    if over.size == 0:
        return new
    out = new.copy()
    n, nw = users_xy.shape[0], new.shape[1]
    for lo in range(0, over.size, _SERVE_BLOCK):
        rows = over[lo : lo + _SERVE_BLOCK]
        raw = np.ascontiguousarray(new[rows], dtype="<u8").view(np.uint8)
        mask = np.unpackbits(raw, axis=-1, count=n, bitorder="little").astype(bool)
        xy = uav_xy[rows]
        dx = users_xy[:, 0] - xy[:, 0:1]
        dy = users_xy[:, 1] - xy[:, 1:2]
        d2 = dx * dx + dy * dy  # the same float operations as nearest_new and the env
        d2[~mask] = np.inf
        keep = np.argsort(d2, axis=1, kind="stable")[:, :capacity]
        chosen = np.zeros((rows.size, nw * 64), dtype=bool)
        np.put_along_axis(chosen, keep, True, axis=1)
        packed = np.packbits(chosen, axis=1, bitorder="little")
        out[rows] = np.ascontiguousarray(packed).view("<u8").astype(np.uint64)
    return out


def plan_value(inst: Instance, actions: list[list[int]]) -> tuple[int, int]:
    """(distinct users, Σ first-coverage slot) of a plan, computed as the env does.

    With a capacity, UAVs serve in index order, each at most ``capacity`` of the users it covers
    that nobody has served yet (:func:`nearest_new`); users a UAV serves again do not change the
    two numbers.
    """
    pos = list(inst.start)
    covered, total = 0, 0
    capped = inst.capacity is not None
    for t, acts in enumerate(actions, start=1):
        row = inst.cov_int[inst.row(t)]
        if capped:
            before = covered
            for k, a in enumerate(acts):
                pos[k] = s = int(inst.succ[pos[k], a])
                covered |= nearest_new(inst, row[s] & ~covered, s, t)
            total += t * (covered & ~before).bit_count()
            continue
        now = 0
        for k, a in enumerate(acts):
            pos[k] = int(inst.succ[pos[k], a])
            now |= row[pos[k]]
        new = now & ~covered
        total += t * new.bit_count()
        covered |= now
    return covered.bit_count(), total


def trivial_bound(inst: Instance) -> int:
    """Users covered by some state reachable by some UAV in some slot (an upper bound).

    A state is reachable in slot t when its distance from a UAV's start is at most t. With a
    capacity, also at most ``capacity`` users per UAV and slot (``K·T·C``). Whenever a plan reaches
    this number it is optimal.
    """
    dmin = inst.reach_distance()
    u = 0
    cap = inst.slots * inst.n_uavs * inst.capacity if inst.capacity is not None else inst.n_users
    if not inst.moving:
        for p in np.flatnonzero(dmin <= inst.slots):
            u |= inst.cov_int[0][p]
        return min(u.bit_count(), cap)
    for t in range(1, inst.slots + 1):
        row = inst.cov_int[t]
        for p in np.flatnonzero(dmin <= t):
            u |= row[p]
    return min(u.bit_count(), cap)
