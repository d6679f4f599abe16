"""A UAV's capacity: at most C users served by one UAV in a slot (``uavs.capacity``).

The rule (:func:`serve`), applied in every slot after coverage and before the reward: the UAVs
take their turn in index order; UAV k serves at most C of the users it covers that no
lower-indexed UAV serves in this slot. When it covers more than that, it picks the users never
covered (served) before in the episode first, then the nearest (horizontal distance, the squared
float64 distance from its hover point), then the lower user index. A user is therefore served by
at most one UAV in a slot, the lowest-indexed UAV that covers it and has room. The served sets
replace the coverage sets everywhere downstream: the new users ΔN and their credit, the counts
c_n and Jain's index, the distinct users, the ``paper`` observation's count.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .bitsets import bools_of

__all__ = ["serve"]


def _nearest(users: int, m: int, xy_users: np.ndarray, uav: np.ndarray) -> int:
    """The ``m`` users of the bitset ``users`` nearest to ``uav`` (ties: lower index), a bitset."""
    idx = np.flatnonzero(bools_of(users, xy_users.shape[0]))
    d = uav - xy_users[idx]
    d2 = d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1]
    out = 0
    for u in idx[np.argsort(d2, kind="stable")[:m]].tolist():  # stable: equal distances by index
        out |= 1 << u
    return out


def serve(
    cov: Sequence[int],
    covered_before: int,
    capacity: int,
    xy_users: np.ndarray,
    uav_xy: np.ndarray,
) -> list[int]:
    """The users each of K UAVs serves in one slot (bitsets, UAV order), at most ``capacity`` each.

    Args:
        cov: K bitsets, the users each UAV covers in the slot.
        covered_before: bitset of the users covered before this slot in the episode.
        capacity: C ≥ 1.
        xy_users: (N, 2) the users' positions in the slot, metres.
        uav_xy: (K, 2) the UAVs' hover points, metres.

    UAV k's candidates are the users it covers that UAVs 0..k−1 do not serve. At most C of
    them: all when they are C or fewer; else the candidates not covered before (all of them, if
    fewer than C, then the nearest of the others; else the nearest of them), nearest first by the
    squared horizontal distance ``(uav − user)²`` summed over x and y, ties by user index.
    """
    taken = 0
    out: list[int] = []
    for k, c in enumerate(cov):
        cand = c & ~taken
        if cand.bit_count() > capacity:
            fresh = cand & ~covered_before
            nf = fresh.bit_count()
            if nf >= capacity:
                cand = _nearest(fresh, capacity, xy_users, uav_xy[k]) if nf > capacity else fresh
            else:
                cand = fresh | _nearest(cand & covered_before, capacity - nf, xy_users, uav_xy[k])
        taken |= cand
        out.append(cand)
    return out
