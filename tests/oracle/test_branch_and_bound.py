"""The visit-sequence branch and bound (uavmulti.oracle.branch_and_bound) on hand-built
instances: the delay bound worked by hand (it proves a tied incumbent optimal at the root, in one
node), and the search against brute force over every visit sequence of small random worlds."""

from __future__ import annotations

import itertools
import random

import numpy as np
import pytest

from uavmulti.oracle.branch_and_bound import sequence_search
from uavmulti.oracle.instance import Instance


def line_world(cover: list[int], slots: int) -> Instance:
    """One UAV at state 0 of a row of states one move apart (state i is i moves from state 0);
    ``cover[i]``: the users state i covers (a bitset), static, no capacity."""
    return hand_world([(2 * i, 0) for i in range(len(cover))], cover, slots)


def hand_world(points: list[tuple[int, int]], cover: list[int], slots: int) -> Instance:
    """One UAV at state 0; ``points`` in half cells (fewest moves: (|dx| + |dy|) / 2)."""
    n_users = max(cover).bit_length()
    s = len(points)
    return Instance(
        n_uavs=1,
        slots=slots,
        n_users=n_users,
        points=np.array(points, dtype=np.int64),
        start=[0],
        succ=np.zeros((s, 9), dtype=np.int64),  # not read by the sequence search
        moving=False,
        cov_int=[list(cover)],
        cov_words=np.array([[[c] for c in cover]], dtype=np.uint64),
    )


#: State 1 (one move away) covers users 0 and 1, state 2 (two moves) users 1 and 2; 2 slots.
#: Best plan: state 1 in slot 1 (users 0, 1), state 2 in slot 2 (user 2): 3 users, Σ delay 4.
#: The root's delay bound: users 0, 1 no earlier than slot 1, user 2 (user 1 already counted)
#: no earlier than slot 2: 1 + 1 + 2 = 4, the optimum itself.
OVERLAP = ([0b000, 0b011, 0b110], 2)


def test_the_delay_bound_proves_a_tied_incumbent_at_the_root() -> None:
    """An incumbent with the optimum's users and delay: the users bound ties (3), the delay bound
    (4, by hand above) is not below the incumbent's, so the root is cut: one node, finished,
    nothing better. A bound that counts user 1 twice, or none of the users, or subtracts the
    arrivals, cannot cut there."""
    inst = line_world(*OVERLAP)
    assert sequence_search(inst, (3, 4)) == ((3, 4), None, True, 1)
    # one node is all the proof needs
    assert sequence_search(inst, (3, 4), node_limit=1) == ((3, 4), None, True, 1)


def test_the_delay_bound_lets_a_better_delay_through() -> None:
    """One more unit of incumbent delay (5): the bound (4) is below it, the search goes on and
    finds the plan that attains the bound."""
    inst = line_world(*OVERLAP)
    (users, total), seq, finished, nodes = sequence_search(inst, (3, 5))
    assert (users, total) == (3, 4) and seq == [1, 2] and finished and nodes > 1


def test_the_delay_bound_counts_only_the_users_still_needed() -> None:
    """One slot, state 1 covers users 0, 1 and state 2 (also one move away, the other side)
    users 2, 3, 4: at most 3 users (the largest gain). Needed 3: the two of state 1 and one more,
    each no earlier than slot 1, so Σ delay ≥ 3 — the incumbent (3, 3) is proved at the root;
    (3, 4) is beaten by state 2 (3 users in slot 1)."""
    inst = hand_world([(0, 0), (2, 0), (-2, 0)], [0, 0b00011, 0b11100], 1)
    assert sequence_search(inst, (3, 3)) == ((3, 3), None, True, 1)
    assert sequence_search(inst, (3, 4))[:3] == ((3, 3), [2], True)


def brute_force(inst: Instance) -> tuple[int, int]:
    """Best (users, −Σ delay) over every visit sequence of the covering states, each leg by
    the fewest moves (a first visit of the start's own point costs one slot, a stay)."""
    d = inst.distances()
    row = inst.cov_int[0]
    s0 = inst.start[0]
    useful = [p for p in range(inst.n_points) if row[p]]
    best = (0, 0)
    for r in range(1, len(useful) + 1):
        for seq in itertools.permutations(useful, r):
            t, covered, total, cur = 0, 0, 0, s0
            for p in seq:
                t += max(1, d[cur][p]) if cur == s0 and t == 0 else d[cur][p]
                if t > inst.slots:
                    break
                new = row[p] & ~covered
                total += t * new.bit_count()
                covered |= new
                cur = p
            else:
                best = max(best, (covered.bit_count(), -total))
    return best[0], -best[1]


@pytest.mark.parametrize("seed", range(40))
def test_the_search_matches_brute_force_from_any_incumbent(seed: int) -> None:
    """Small random worlds (≤ 6 states on a 3 × 3 patch of half cells, ≤ 6 users, ≤ 4 slots):
    from nothing, from the optimum, and from the optimum's users with one more unit of delay, the
    finished search returns the brute-force optimum, and a plan only when it beats the incumbent."""
    rng = random.Random(seed)
    cells = [(x, y) for x in range(0, 5, 2) for y in range(0, 5, 2)]
    points = rng.sample(cells, rng.randint(2, 6))
    n_users = rng.randint(1, 6)
    cover = [0] + [rng.getrandbits(n_users) for _ in points[1:]]
    cover[-1] |= 1 << (n_users - 1)  # n_users bits in use
    inst = hand_world(points, cover, rng.randint(1, 4))
    users, total = brute_force(inst)
    (u, tot), seq, finished, _ = sequence_search(inst, (0, 0))
    assert finished and (u, tot) == (users, total)
    assert (seq is not None) == (users > 0)
    (u, tot), seq, finished, nodes = sequence_search(inst, (users, total))
    assert finished and (u, tot) == (users, total) and seq is None
    if users:
        (u, tot), seq, finished, _ = sequence_search(inst, (users, total + 1))
        assert finished and (u, tot) == (users, total) and seq is not None
