"""The fixed layers of a picture of the world (:mod:`uavmulti.envs.rendering`): the no-fly zones
and the buildings, drawn under everything else.

- **No-fly zones** (``area.no_fly``): translucent red polygons with a solid edge.
- **Buildings** (``area.buildings``): footprints filled in shades of slate blue, darker for
  taller buildings (the scale runs from 0 m to the tallest building of the map, written in the
  legend), with a thin dark edge so that neighbouring blocks stay apart.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

__all__ = ["BUILDING_LOW", "BUILDING_TALL", "building_colours", "draw_buildings", "draw_no_fly"]

Ring = Sequence[tuple[float, float]]

#: RGB of a building of height 0 and of the tallest building of the map.
BUILDING_LOW = (0.86, 0.89, 0.94)
BUILDING_TALL = (0.20, 0.27, 0.42)


def draw_no_fly(ax: Any, zones: Sequence[Ring]) -> None:
    """The no-fly zones: translucent red polygons with a solid edge (one legend entry)."""
    from matplotlib.patches import Polygon

    for i, ring in enumerate(zones):
        ax.add_patch(
            Polygon(
                ring,
                closed=True,
                facecolor=(0.84, 0.15, 0.16, 0.18),
                edgecolor=(0.7, 0.1, 0.1, 0.8),
                linewidth=1.0,
                zorder=0.5,
                label="no-fly zone" if i == 0 else "_nolegend_",
            )
        )


def building_colours(heights: Sequence[float]) -> list[tuple[float, float, float]]:
    """The fill of each building: from :data:`BUILDING_LOW` at 0 m to :data:`BUILDING_TALL` at
    the tallest height, linearly in the height."""
    top = max(heights, default=0.0) or 1.0
    return [
        tuple(lo + (hi - lo) * h / top for lo, hi in zip(BUILDING_LOW, BUILDING_TALL, strict=True))
        for h in heights
    ]  # type: ignore[misc]


def draw_buildings(ax: Any, rings: Sequence[Ring], heights: Sequence[float], dense: bool) -> None:
    """The buildings' footprints shaded by height (one legend entry naming the tallest)."""
    if not rings:
        return
    from matplotlib.collections import PolyCollection

    ax.add_collection(
        PolyCollection(
            [list(r) for r in rings],
            facecolors=building_colours(heights),
            edgecolors=(0.15, 0.18, 0.25, 0.9),
            linewidths=0.2 if dense else 0.4,
            zorder=0.4,
            label=f"buildings (darker taller, ≤ {max(heights):g} m)",
        )
    )
