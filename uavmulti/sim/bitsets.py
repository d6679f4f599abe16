"""Sets of users as Python ints (user n is bit n), and their conversion to and from numpy masks.

With N ≈ 100 users an AND and a popcount on an int cost tens of nanoseconds, far below one numpy
call: coverage, rewards and the look-ahead all work on bitsets.
"""

from __future__ import annotations

import numpy as np

__all__ = ["bits_of", "bools_of"]


def bits_of(mask: np.ndarray) -> list[int]:
    """(..., N) bool -> flat list of bitsets, one per row (user n = bit n)."""
    mask = np.asarray(mask, dtype=bool)
    n = mask.shape[-1]
    rows = mask.reshape(-1, n)
    packed = np.packbits(rows, axis=-1, bitorder="little")
    return [int.from_bytes(r.tobytes(), "little") for r in packed]


def bools_of(bits: int, n: int) -> np.ndarray:
    """Bitset -> (n,) bool."""
    raw = np.frombuffer(bits.to_bytes((n + 7) // 8, "little"), dtype=np.uint8)
    return np.unpackbits(raw, count=n, bitorder="little").view(bool)
