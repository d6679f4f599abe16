"""A scenario family that draws its lattice (``family.cells_per_side``): what the env adopts per draw.

Every draw keeps the family's cell side and the origin (0, 0), so the hover points of a drawn
lattice are hover points of the family's largest one at the same half-cell coordinates. The env's
spaces stay those of the largest draw: the global state's hover-point flags are laid out in the
largest lattice's point order (a smaller area leaves the flags outside it 0), and the observation
mode is rebuilt for the drawn lattice, which must give the same space (``paper`` and ``team``
and ``demand_pyramid`` do; the family refuses ``map`` and ``demand`` when it loads).
"""

from __future__ import annotations

import numpy as np
from gymnasium import spaces

from ..lattice import Lattice, node_id
from ..scenario import Scenario
from .observations import ObservationMode, make_observation_mode

__all__ = ["adopt_lattice", "point_of_node"]


def point_of_node(lattice: Lattice) -> np.ndarray:
    """Grid node -> index in ``lattice.points()`` (-1 for nodes that are no hover point)."""
    pts = lattice.points()
    out = np.full(lattice.n_nodes, -1, dtype=np.int64)
    out[node_id(pts[:, 0], pts[:, 1], lattice.n)] = np.arange(len(pts))
    out.setflags(write=False)
    return out


def adopt_lattice(
    template: Lattice,
    template_points: np.ndarray,
    scenario: Scenario,
    n_uavs: int,
    lattice: Lattice,
    space: spaces.Space,
) -> tuple[np.ndarray, ObservationMode]:
    """For a draw on ``lattice``: its grid node -> the index of the same point in the
    ``template``'s points, and its observation mode (``ValueError`` when the space differs)."""
    if not (lattice.cell == template.cell and lattice.cells <= template.cells):
        raise ValueError(
            f"{scenario.name}: a {lattice.cells}×{lattice.cells} lattice of {lattice.cell:g} m "
            f"cells does not fit the env's {template.cells}×{template.cells} of {template.cell:g} m"
        )
    pts = lattice.points()
    out = np.full(lattice.n_nodes, -1, dtype=np.int64)
    out[node_id(pts[:, 0], pts[:, 1], lattice.n)] = template_points[
        node_id(pts[:, 0], pts[:, 1], template.n)
    ]
    out.setflags(write=False)
    mode = make_observation_mode(scenario, n_uavs, lattice)
    if mode.space != space:
        raise ValueError(
            f"{scenario.name}: the {scenario.observation.mode} observation on a "
            f"{lattice.cells}×{lattice.cells} lattice has another space than the env's"
        )
    return out, mode
