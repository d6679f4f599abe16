"""Visit sequences: one UAV's useful hover points in order, their evaluation and local search.

A UAV's *visit sequence* is the list of states (hover point and level,
:mod:`uavmulti.oracle.instance`), in order, where it first adds users; between two of them it flies
a shortest path (first the level changes, then diagonal moves while both coordinates differ, then
axial ones), and after the last it stays. :class:`_SeqEval` scores a sequence (stationary users:
each point's users count at its arrival slot; moving users, or other UAVs' coverage as a
background: slot by slot, as the env does). :func:`improve_sequence` searches the neighbourhood
of a sequence (insertion of points that add users, removal, 2-opt, relocation, swap), first for
(users, −tour length) to make room, then for (users, −Σ delay); :func:`improve_plan` runs it for
each UAV in turn, the others' coverage fixed. Work is bounded by counted evaluations.

Coverage gains here are sets of covered users, so these searches need an instance without a
capacity (:meth:`~uavmulti.oracle.instance.Instance.uncapacitated`); given one with a capacity they
raise ``ValueError`` rather than score plans wrongly.
"""

from __future__ import annotations

from ..lattice import MOVES
from ..sim.slot import CLIMB, DESCEND
from .clock import NO_CLOCK, Clock
from .instance import Instance, plan_value

__all__ = [
    "LOCAL_EVALS",
    "improve_plan",
    "improve_sequence",
    "plan_sequence",
    "sequence_actions",
    "sequence_plan",
]

#: Visit-sequence evaluations per UAV and local-search call.
LOCAL_EVALS = 20_000


def _no_capacity(inst: Instance) -> None:
    if inst.capacity is not None:
        raise ValueError("visit-sequence searches need an instance without a capacity")


def _path_actions(inst: Instance, a: int, b: int) -> list[int]:
    """Actions of a shortest path from state ``a`` to state ``b`` (empty if a == b): the level
    changes first, then the planar moves."""
    x, y = (int(v) for v in inst.points[a])
    bx, by = (int(v) for v in inst.points[b])
    lut = {(int(dx), int(dy)): i for i, (dx, dy) in enumerate(MOVES)}
    out = []
    if inst.levels is not None:
        dl = int(inst.levels[b]) - int(inst.levels[a])
        out.extend([CLIMB] * dl if dl > 0 else [DESCEND] * -dl)
    while (x, y) != (bx, by):
        dx, dy = bx - x, by - y
        if dx and dy:
            m = (1 if dx > 0 else -1, 1 if dy > 0 else -1)
        elif dx:
            m = (2 if dx > 0 else -2, 0)
        else:
            m = (0, 2 if dy > 0 else -2)
        out.append(lut[m])
        x, y = x + m[0], y + m[1]
    return out


def _path_points(inst: Instance, a: int, b: int) -> list[int]:
    """States after each step of a shortest path from ``a`` to ``b`` (empty if a == b)."""
    out, cur = [], a
    for act in _path_actions(inst, a, b):
        cur = int(inst.succ[cur, act])
        out.append(cur)
    return out


def plan_sequence(inst: Instance, plan: list[list[int]], k: int = 0) -> list[int]:
    """UAV ``k``'s states that add users (first visits, in order)."""
    pos, covered, seq = inst.start[k], 0, []
    for t, acts in enumerate(plan, start=1):
        pos = int(inst.succ[pos, acts[k]])
        g = inst.cov_int[inst.row(t)][pos] & ~covered
        if g:
            if pos not in seq:
                seq.append(pos)
            covered |= g
    return seq


class _SeqEval:
    """Evaluates one UAV's visit sequences; arrival times by lattice shortest paths.

    Stationary users: a point's users count at its arrival time. Mobile users (or a background
    of other UAVs' coverage, ``bg[t]``): the realized trajectory (paths, then staying at the last
    point) is scored slot by slot, as the env does.
    """

    def __init__(self, inst: Instance, bg: list[int] | None = None, uav: int = 0) -> None:
        _no_capacity(inst)
        self.inst = inst
        self.dist = inst.distances()
        self.exact_slots = inst.moving or bg is not None
        self.bg = bg if bg is not None else [0] * (inst.slots + 1)
        self.start = inst.start[uav]
        self.T = inst.slots
        self.paths: dict[tuple[int, int], list[int]] = {}
        if inst.moving:
            anyc = [0] * inst.n_points
            for t in range(1, inst.slots + 1):
                for p, b in enumerate(inst.cov_int[t]):
                    anyc[p] |= b
            self.cov_any = anyc
        else:
            self.cov_any = inst.cov_int[0]

    def path(self, a: int, b: int) -> list[int]:
        key = (a, b)
        if key not in self.paths:
            self.paths[key] = _path_points(self.inst, a, b)
        return self.paths[key]

    def __call__(self, seq: list[int]) -> tuple[int, int, int, list[int], int]:
        """(users, Σ delay, arrival at the last point, the sequence kept, covered bitset)."""
        if self.exact_slots:
            return self._slots(seq)
        cur, t, covered, total = self.start, 0, 0, 0
        kept = []
        dist, row = self.dist, self.inst.cov_int[0]
        for p in seq:
            g = row[p] & ~covered
            if not g:
                continue
            t2 = t + max(1, dist[cur][p])
            if t2 > self.T:
                break
            t, cur = t2, p
            covered |= g
            total += t * g.bit_count()
            kept.append(p)
        return covered.bit_count(), total, t, kept, covered

    def _slots(self, seq: list[int]) -> tuple[int, int, int, list[int], int]:
        inst, T, bg = self.inst, self.T, self.bg
        cur, t, covered, total = self.start, 0, 0, 0
        kept = []
        for p in seq:
            if p in kept:
                continue
            steps = self.path(cur, p) or [p]
            if t + len(steps) > T:
                break
            for q in steps:
                t += 1
                g = (inst.cov_int[inst.row(t)][q] | bg[t]) & ~covered
                covered |= g
                total += t * g.bit_count()
            cur = p
            kept.append(p)
        end = t
        while t < T:
            t += 1
            g = (inst.cov_int[inst.row(t)][cur] | bg[t]) & ~covered
            covered |= g
            total += t * g.bit_count()
        return covered.bit_count(), total, end, kept, covered


def improve_sequence(
    inst: Instance,
    seq: list[int],
    max_evals: int = LOCAL_EVALS,
    bg: list[int] | None = None,
    uav: int = 0,
    clock: Clock = NO_CLOCK,
) -> tuple[list[int], int]:
    """Local search on UAV ``uav``'s visit sequence: insertions, removals, 2-opt, relocations, swaps.

    First for (users, −length) to make room for more users, then for (users, −Σ delay).
    ``bg[t]``: the users the other UAVs cover in slot t. First improvement; stops after
    ``max_evals`` sequence evaluations (or at a local optimum, or when ``clock`` expires).
    Returns the sequence and the evaluations used.
    """
    ev = _SeqEval(inst, bg, uav)
    anyc = ev.cov_any
    d0 = inst.dist_from(ev.start)
    useful = [p for p in range(inst.n_points) if anyc[p] and d0[p] <= inst.slots]

    def key(v: tuple[int, int, int, list[int], int], mode: int) -> tuple[int, int]:
        return (v[0], -v[2]) if mode == 0 else (v[0], -v[1])

    def neighbours(s: list[int], covered: int):  # noqa: ANN202 - a generator of sequences
        n = len(s)
        extra = [p for p in useful if anyc[p] & ~covered]
        for p in extra:
            for i in range(n + 1):
                yield s[:i] + [p] + s[i:]
        for i in range(n):
            yield s[:i] + s[i + 1 :]
        for i in range(n - 1):
            for j in range(i + 2, n + 1):
                yield s[:i] + s[i:j][::-1] + s[j:]
        for i in range(n):
            rest = s[:i] + s[i + 1 :]
            for j in range(n):
                if j != i:
                    yield rest[:j] + [s[i]] + rest[j:]
        for i in range(n):
            rest = s[:i] + s[i + 1 :]
            for p in extra:
                for j in range(n):
                    yield rest[:j] + [p] + rest[j:]

    cur = ev(seq)
    evals = 1
    for mode in (0, 1):
        improved = True
        while improved and evals < max_evals and not clock.expired():
            improved = False
            k0 = key(cur, mode)
            for cand in neighbours(cur[3], cur[4]):
                v = ev(cand)
                evals += 1
                if key(v, mode) > k0:
                    cur, improved = v, True
                    break
                if evals >= max_evals or (evals & 255 == 0 and clock.expired()):
                    break
    return cur[3], evals


def sequence_actions(inst: Instance, seq: list[int], uav: int = 0) -> list[int]:
    """UAV ``uav``'s T actions visiting the points ``seq`` as early as possible, then staying."""
    acts: list[int] = []
    cur = inst.start[uav]
    for p in seq:
        path = _path_actions(inst, cur, p)
        acts.extend(path if path else [0])
        cur = p
    acts = acts[: inst.slots]
    acts.extend([0] * (inst.slots - len(acts)))
    return acts


def sequence_plan(inst: Instance, seq: list[int]) -> list[list[int]]:
    """The one-UAV plan of :func:`sequence_actions`."""
    return [[a] for a in sequence_actions(inst, seq)]


def improve_plan(
    inst: Instance,
    plan: list[list[int]],
    max_evals: int = LOCAL_EVALS,
    rounds: int = 2,
    clock: Clock = NO_CLOCK,
) -> tuple[list[list[int]], int]:
    """Local search on each UAV's visit sequence in turn, the others' coverage fixed.

    ``max_evals`` sequence evaluations per UAV and round. Returns the plan and the evaluations used.
    """
    _no_capacity(inst)
    K, T = inst.n_uavs, inst.slots
    best = plan_value(inst, plan)
    used = 0
    for _ in range(rounds if K > 1 else 1):
        improved = False
        for k in range(K):
            if clock.expired():
                return plan, used
            bg = None
            if K > 1:
                bg = [0] * (T + 1)
                pos = [inst.start[j] for j in range(K)]
                for t in range(1, T + 1):
                    row = inst.cov_int[inst.row(t)]
                    for j in range(K):
                        if j != k:
                            pos[j] = int(inst.succ[pos[j], plan[t - 1][j]])
                            bg[t] |= row[pos[j]]
            seq, n = improve_sequence(inst, plan_sequence(inst, plan, k), max_evals, bg, k, clock)
            used += n
            acts = sequence_actions(inst, seq, k)
            cand = [[acts[t] if j == k else plan[t][j] for j in range(K)] for t in range(T)]
            v = plan_value(inst, cand)
            if (v[0], -v[1]) > (best[0], -best[1]):
                plan, best, improved = cand, v, True
        if not improved:
            break
    return plan, used
