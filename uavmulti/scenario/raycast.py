"""Ray casting through buildings: whether the straight line between a ground user and a UAV is
blocked, as numpy arrays (no geometry library).

A building is a prism: a footprint (a simple polygon, metres) from the ground up to its height
``H``. A user stands at ``(x_u, y_u)`` at :data:`USER_HEIGHT_M`; a UAV hovers at ``(x_p, y_p)``
at altitude ``h`` (above the user's height). The link is **blocked** when some point of the
segment between them lies in a building at or below its roof: inside the closed footprint
(boundary included) at a height ``z ≤ H``. So a ray that touches a wall, an edge or a corner
below the roof, or the roof's edge itself, is blocked; a ray that passes strictly above the roof
or strictly beside the footprint is clear. A user inside a footprint is blocked by that building
(an indoor user has no line of sight).

Along the segment the height grows linearly from ``z_u`` at the user to ``h`` at the UAV, so the
points at or below ``H`` are those of the first fraction ``t = (H − z_u) / (h − z_u)`` (clipped to
[0, 1]; none when ``H < z_u``): the link is blocked by that building exactly when the *ground*
segment from the user to ``user + t·(uav − user)`` meets the closed footprint. That is a 2-D test:
the user inside the footprint (even-odd rule), or the segment meeting one of its edges (exact
orientation tests, collinear overlaps included). Raising a building only lengthens that segment,
so it never turns a blocked link into a clear one.

:class:`Footprints` holds the buildings as padded edge arrays; :func:`blocked_pairs` tests rows
of (user, UAV, building) and :func:`line_of_sight` every building for rows of (user, UAV).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

__all__ = ["USER_HEIGHT_M", "Footprints", "blocked_pairs", "line_of_sight", "segments_meet"]

#: The height of a ground user's antenna, metres.
USER_HEIGHT_M = 1.5


def _side(ox: np.ndarray, oy: np.ndarray, ax, ay, bx, by) -> np.ndarray:  # type: ignore[no-untyped-def]
    """z of (a − o) × (b − o)."""
    return (ax - ox) * (by - oy) - (ay - oy) * (bx - ox)


def segments_meet(ax, ay, bx, by, cx, cy, dx, dy) -> np.ndarray:  # type: ignore[no-untyped-def]
    """Whether the closed segments AB and CD share a point (element-wise; a segment may be a
    single point): exact orientation signs, and for collinear segments their boxes overlapping."""
    d1 = _side(cx, cy, dx, dy, ax, ay)
    d2 = _side(cx, cy, dx, dy, bx, by)
    d3 = _side(ax, ay, bx, by, cx, cy)
    d4 = _side(ax, ay, bx, by, dx, dy)
    apart = ((d1 > 0) & (d2 > 0)) | ((d1 < 0) & (d2 < 0))
    apart |= ((d3 > 0) & (d4 > 0)) | ((d3 < 0) & (d4 < 0))
    line = (d1 == 0) & (d2 == 0) & (d3 == 0) & (d4 == 0)
    overlap = (
        (np.minimum(ax, bx) <= np.maximum(cx, dx))
        & (np.minimum(cx, dx) <= np.maximum(ax, bx))
        & (np.minimum(ay, by) <= np.maximum(cy, dy))
        & (np.minimum(cy, dy) <= np.maximum(ay, by))
    )
    return ~apart & (~line | overlap)


@dataclass(frozen=True, eq=False)
class Footprints:
    """Buildings as arrays: ``edges`` the four (B, E) arrays of each edge's ``x0, y0, x1, y1``
    (a footprint with fewer than E edges is padded with zero-length edges at its last vertex,
    which change no test), ``heights`` (B,), ``boxes`` the four (B,) arrays ``xmin, ymin, xmax,
    ymax``."""

    rings: tuple[tuple[tuple[float, float], ...], ...]
    heights: np.ndarray
    edges: tuple[np.ndarray, ...] = field(init=False, repr=False)
    boxes: tuple[np.ndarray, ...] = field(init=False, repr=False)

    @classmethod
    def of(
        cls, rings: Sequence[Sequence[tuple[float, float]]], heights: Sequence[float]
    ) -> Footprints:
        """From footprints (vertex lists, no closing vertex) and heights (metres)."""
        return cls(
            tuple(tuple((float(x), float(y)) for x, y in r) for r in rings),
            np.array(heights, dtype=np.float64).reshape(-1),
        )

    def __post_init__(self) -> None:
        if len(self.rings) != self.heights.size:
            raise ValueError(f"{len(self.rings)} footprints, {self.heights.size} heights")
        e = max((len(r) for r in self.rings), default=0)
        edges = np.zeros((len(self.rings), e, 4), dtype=np.float64)
        boxes = np.zeros((len(self.rings), 4), dtype=np.float64)
        for i, ring in enumerate(self.rings):
            v = np.array(ring, dtype=np.float64).reshape(-1, 2)
            w = np.roll(v, -1, axis=0)
            edges[i, : len(v), :2], edges[i, : len(v), 2:] = v, w
            edges[i, len(v) :, :] = np.tile(v[-1], 2)
            boxes[i] = (*v.min(axis=0), *v.max(axis=0))
        object.__setattr__(
            self, "edges", tuple(np.ascontiguousarray(edges[..., i]) for i in range(4))
        )
        object.__setattr__(
            self, "boxes", tuple(np.ascontiguousarray(boxes[:, i]) for i in range(4))
        )

    def __len__(self) -> int:
        return len(self.rings)

    def __eq__(self, other: object) -> bool:  # by value (a pickled or copied scenario is equal)
        if not isinstance(other, Footprints):
            return NotImplemented
        return self.rings == other.rings and self.heights.tolist() == other.heights.tolist()

    def __hash__(self) -> int:
        return hash((self.rings, tuple(self.heights.tolist())))

    @property
    def tallest(self) -> float:
        """The greatest height, metres (0.0 without buildings)."""
        return float(self.heights.max(initial=0.0))


def reach_fraction(height: np.ndarray, uav_h: np.ndarray | float) -> np.ndarray:
    """``t = (H − z_u) / (h − z_u)`` clipped to at most 1: the fraction of the segment from the
    user that lies at or below the roof (negative: none of it)."""
    z = USER_HEIGHT_M
    return np.minimum((height - z) / (np.asarray(uav_h, dtype=np.float64) - z), 1.0)


def blocked_pairs(
    fp: Footprints,
    building: np.ndarray,
    ux: np.ndarray,
    uy: np.ndarray,
    px: np.ndarray,
    py: np.ndarray,
    uav_h: np.ndarray | float,
) -> np.ndarray:
    """(S,) bool: whether building ``building[s]`` blocks the link of row s between the user at
    ``(ux[s], uy[s])`` and the UAV at ``(px[s], py[s])``, altitude ``uav_h`` (one, or (S,))
    (module docstring)."""
    if building.size == 0:
        return np.zeros(0, dtype=bool)
    t = reach_fraction(fp.heights[building], uav_h)
    f = np.maximum(t, 0.0)
    qx = ux + f * (px - ux)
    qy = uy + f * (py - uy)
    x0, y0, x1, y1 = (e[building] for e in fp.edges)  # (S, E) each
    ux2, uy2, qx2, qy2 = ux[:, None], uy[:, None], qx[:, None], qy[:, None]
    hit = segments_meet(ux2, uy2, qx2, qy2, x0, y0, x1, y1).any(axis=1)
    spans = (y0 > uy2) != (y1 > uy2)  # even-odd crossings of a ray from the user towards +x
    with np.errstate(divide="ignore", invalid="ignore"):
        x_at = x0 + (uy2 - y0) * (x1 - x0) / (y1 - y0)
    inside = np.bitwise_xor.reduce(spans & (ux2 < x_at), axis=1)
    return (hit | inside) & (t >= 0.0)


def line_of_sight(
    fp: Footprints, user_xy: np.ndarray, uav_xy: np.ndarray, uav_h: np.ndarray | float
) -> np.ndarray:
    """(P,) bool: whether no building blocks the link of row p between ``user_xy[p]`` and the UAV
    at ``uav_xy[p]``, altitude ``uav_h`` (one, or (P,)): every building tested (the definition;
    :mod:`uavmulti.sim.shading` culls first and gives the same answers)."""
    user_xy = np.asarray(user_xy, dtype=np.float64).reshape(-1, 2)
    uav_xy = np.asarray(uav_xy, dtype=np.float64).reshape(-1, 2)
    p, b = len(user_xy), len(fp)
    h = np.broadcast_to(np.asarray(uav_h, dtype=np.float64), (p,))
    rows = np.repeat(np.arange(p), b)
    bld = np.tile(np.arange(b), p)
    u, q = user_xy[rows], uav_xy[rows]
    blocked = blocked_pairs(fp, bld, u[:, 0], u[:, 1], q[:, 0], q[:, 1], h[rows])
    return ~blocked.reshape(p, b).any(axis=1) if b else np.ones(p, dtype=bool)
