"""Drawing an episode like the paper's Fig. 1: area, hover points, users, coverage, trajectories.

Rendering works on plain episode data, never on the env class:

- :class:`EpisodeView` is what one picture shows (metres throughout); :func:`world_view` builds
  it from a :class:`~uavmulti.sim.state.WorldState`, the lattice and the coverage radius at slot
  t (default: the current slot), so a finished episode can be replayed slot by slot;
- anything with an ``episode_view(t=None)`` method (an :class:`EpisodeSource`, e.g. the env) can
  be passed where a view is expected; :func:`episode_view` calls it;
- :func:`draw_episode` draws a view onto a matplotlib ``Axes``;
- :func:`render_frame` is what the env's ``render()`` returns for ``render_mode="rgb_array"``:
  an (H, W, 3) uint8 image;
- :func:`save_episode_png` / :func:`save_episode_gif` write a still or an animation atomically.

With altitude levels (``uavs.altitudes``) every footprint is drawn at the ground radius of the
level the UAV flew at in that slot (``scenario.radii``), and each UAV's current altitude is written
beside its marker and in the legend. With a random line of sight (``coverage.los: random``) a
footprint is the mean radius of its level: the per-user radius varies from slot to slot.
No-fly zones (``area.no_fly``) and buildings (``area.buildings``, shaded by height) are drawn
under everything else (:mod:`uavmulti.envs.map_layers`).

Everything is drawn on a fresh :class:`matplotlib.figure.Figure` with the Agg canvas (no pyplot,
no global matplotlib state), so the same state gives the same pixels.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from ..io import atomic_path, new_figure, save_figure
from ..lattice import Lattice
from ..scenario.raycast import Footprints
from ..sim.state import WorldState
from .map_layers import draw_buildings, draw_no_fly

__all__ = [
    "EpisodeSource",
    "EpisodeView",
    "UAV_COLOURS",
    "draw_episode",
    "episode_view",
    "render_frame",
    "save_episode_gif",
    "save_episode_png",
    "world_view",
]

#: Beyond this many cells a side, the finer marks of a city-scale map.
DENSE_CELLS = 20
#: One colour per UAV (cycled); green and red are kept for users and hover points.
UAV_COLOURS: tuple[str, ...] = (
    "tab:blue",
    "tab:orange",
    "tab:purple",
    "tab:brown",
    "tab:pink",
    "tab:olive",
    "tab:cyan",
    "navy",
)
COVERED = "tab:green"
UNCOVERED = "0.45"
HOVER = "tab:red"


@dataclass(frozen=True)
class EpisodeView:
    """What one picture shows: the world at slot ``t`` of an episode (metres throughout)."""

    side: float
    cells: int
    radius: float
    points_m: np.ndarray  # (P, 2) hover points
    t: int  # slots played
    slots: int  # T
    users_xy: np.ndarray  # (N, 2) users in slot t
    users_start: np.ndarray | None  # (N, 2) before slot 1, for mobile users; else None
    covered: np.ndarray  # (N,) bool: covered in some slot ≤ t
    trajectory: np.ndarray  # (t + 1, K, 2): the start and each slot's hover points
    scenario: str = ""
    started: bool = True  # False: before the first reset (area and hover points only)
    #: (t + 1, K) ground coverage radius of each UAV in each slot (altitude levels), else None:
    #: every footprint has ``radius``
    radii: np.ndarray | None = None
    #: (t + 1, K) altitude of each UAV in each slot, metres (altitude levels), else None
    altitudes: np.ndarray | None = None
    #: the no-fly zones' polygons, each a tuple of (x, y) vertices in metres (``()``: none)
    no_fly: tuple[tuple[tuple[float, float], ...], ...] = ()
    #: the buildings' footprints (as ``no_fly``) and heights, metres (``()``: none)
    buildings: tuple[tuple[tuple[float, float], ...], ...] = ()
    building_heights: tuple[float, ...] = ()

    @property
    def n_users(self) -> int:
        return int(self.users_xy.shape[0])

    @property
    def n_uavs(self) -> int:
        return int(self.trajectory.shape[1]) if self.trajectory.ndim == 3 else 0

    @property
    def distinct(self) -> int:
        return int(self.covered.sum())


class EpisodeSource(Protocol):
    """Anything that can say what a picture of its slot ``t`` shows (the env is one)."""

    def episode_view(self, t: int | None = None) -> EpisodeView: ...


def world_view(
    world: WorldState | None,
    lattice: Lattice,
    radius: float,
    slots: int,
    scenario: str = "",
    t: int | None = None,
    radii: Sequence[float] | None = None,
    altitudes: Sequence[float] | None = None,
    no_fly: Sequence[Sequence[Sequence[float]]] | None = None,
    buildings: Footprints | None = None,
) -> EpisodeView:
    """The view of an episode's state at slot ``t`` (0 = before slot 1; default: now).

    ``world`` None (before the first reset): the area and hover points only. ``radii`` and
    ``altitudes``: per altitude level the ground radius and the altitude (metres); with more than
    one level the view gives each UAV's radius and altitude per slot (``world.levels_trajectory``).
    ``no_fly``: the scenario's ``area.no_fly`` polygons (metres), drawn as zones; ``buildings``:
    its buildings (``Scenario.buildings``).
    """
    points = lattice.points_m()
    zones = tuple(tuple((float(x), float(y)) for x, y in poly) for poly in no_fly or ())
    maps = {"no_fly": zones}
    if buildings is not None:
        maps.update(buildings=buildings.rings, building_heights=tuple(buildings.heights.tolist()))
    if world is None:
        empty = np.zeros((0, 2))
        return EpisodeView(
            side=lattice.side,
            cells=lattice.cells,
            radius=radius,
            points_m=points,
            t=0,
            slots=slots,
            users_xy=empty,
            users_start=None,
            covered=np.zeros(0, dtype=bool),
            trajectory=np.zeros((1, 0, 2)),
            scenario=scenario,
            started=False,
            **maps,
        )
    t = world.t if t is None else int(t)
    if not 0 <= t <= world.t:
        raise ValueError(f"t: expected a slot in 0..{world.t}, got {t}")
    first = world.first_slot()
    traj = np.asarray(world.trajectory[: t + 1], dtype=np.float64).reshape(t + 1, -1, 2)
    radius_per, alt_per = None, None
    if radii is not None and len(radii) > 1:
        lv = np.asarray(world.levels_trajectory[: t + 1], dtype=np.int64).reshape(t + 1, -1)
        radius_per = np.asarray(radii, dtype=np.float64)[lv]
        if altitudes is not None:
            alt_per = np.asarray(altitudes, dtype=np.float64)[lv]
    return EpisodeView(
        side=lattice.side,
        cells=lattice.cells,
        radius=radius,
        points_m=points,
        t=t,
        slots=world.slots,
        users_xy=np.asarray(world.users_at(t), dtype=np.float64),
        users_start=np.asarray(world.xy0, dtype=np.float64) if world.moving else None,
        covered=(first > 0) & (first <= t),
        trajectory=traj * lattice.half,
        scenario=scenario,
        radii=radius_per,
        altitudes=alt_per,
        **maps,
    )


def episode_view(source: EpisodeView | EpisodeSource, t: int | None = None) -> EpisodeView:
    """The view of ``source`` at slot ``t`` (default: its current slot; a view is returned as is)."""
    if isinstance(source, EpisodeView):
        return source
    return source.episode_view(t)


def _limits(view: EpisodeView) -> tuple[float, float, float, float]:
    pad = 0.04 * view.side
    lo = np.array([0.0, 0.0])
    hi = np.array([view.side, view.side])
    for arr in (view.users_xy, view.users_start):
        if arr is not None and arr.size:
            lo = np.minimum(lo, arr.min(axis=0))
            hi = np.maximum(hi, arr.max(axis=0))
    return lo[0] - pad, hi[0] + pad, lo[1] - pad, hi[1] + pad


def draw_episode(
    ax: Any,
    source: EpisodeView | EpisodeSource,
    t: int | None = None,
    title: str | None = None,
    legend: bool = True,
    show_start: bool = True,
) -> None:
    """Draw the world of ``source`` (a view, or a source such as the env at slot ``t``) onto ``ax``.

    Area and cell grid; the hover points (small red crosses); users in their positions of slot
    t, covered so far (green) or not (grey), for mobile users also their faint start positions
    (``show_start``); coverage circles of radius R at every hover point a UAV visited in slots
    1..t (with altitude levels: of the radius of the level it flew at there); each UAV's
    trajectory in its own colour, a square at the start and a triangle now (with its altitude
    written beside it when the view has altitudes); the no-fly zones and the buildings
    (:mod:`~uavmulti.envs.map_layers`).
    """
    view = episode_view(source, t)
    # a city-scale lattice: thousands of hover points and dozens of UAVs; finer marks keep the
    # map legible (the grid shows the lattice, so the hover-point crosses are left out)
    dense = view.cells > DENSE_CELLS
    _draw_area(ax, view, dense)
    _draw_coverage(ax, view)
    _draw_hover_points(ax, view, dense)
    _draw_users(ax, view, dense, show_start)
    for k in range(view.n_uavs):
        _draw_uav(ax, view, k, dense)
    _draw_labels(ax, view, title, legend)


def _draw_area(ax: Any, view: EpisodeView, dense: bool) -> None:
    """The axes' limits, the cell grid and the area's border."""
    from matplotlib.collections import LineCollection
    from matplotlib.patches import Rectangle

    L = view.side
    x0, x1, y0, y1 = _limits(view)
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal")
    cell = L / view.cells
    ticks = [i * cell for i in range(view.cells + 1)]
    grid = [[(x, 0.0), (x, L)] for x in ticks] + [[(0.0, y), (L, y)] for y in ticks]
    ax.add_collection(
        LineCollection(
            grid, colors="0.93" if dense else "0.88", linewidths=0.3 if dense else 0.5, zorder=0
        )
    )
    ax.add_patch(Rectangle((0, 0), L, L, fill=False, edgecolor="black", linewidth=1.0, zorder=1))
    draw_buildings(ax, view.buildings, view.building_heights, dense)
    draw_no_fly(ax, view.no_fly)


def _draw_coverage(ax: Any, view: EpisodeView) -> None:
    """The coverage circles at the hover points visited in slots 1..t, per UAV."""
    from matplotlib.collections import PatchCollection
    from matplotlib.patches import Circle

    for k in range(view.n_uavs):
        colour = UAV_COLOURS[k % len(UAV_COLOURS)]
        if view.radii is None:
            pts = np.unique(view.trajectory[1:, k, :], axis=0) if view.t > 0 else np.zeros((0, 2))
            circles = [Circle((float(x), float(y)), view.radius) for x, y in pts]
        else:  # one circle per (hover point, radius) flown, at that level's radius
            xyr = np.column_stack([view.trajectory[1:, k, :], view.radii[1:, k]])
            pts = np.unique(xyr, axis=0)
            circles = [Circle((float(x), float(y)), float(r)) for x, y, r in pts]
        if pts.size:
            ax.add_collection(
                PatchCollection(
                    circles,
                    facecolor=colour,
                    edgecolor=colour,
                    alpha=0.13,
                    linewidth=0.8,
                    zorder=2,
                )
            )


def _draw_hover_points(ax: Any, view: EpisodeView, dense: bool) -> None:
    """The hover points as small crosses (none on a dense lattice: its grid shows them)."""
    ax.scatter(
        view.points_m[: 0 if dense else None, 0],
        view.points_m[: 0 if dense else None, 1],
        marker="x",
        s=9,
        c=HOVER,
        linewidths=0.6,
        alpha=0.55,
        zorder=3,
        label=None if dense else "hover points",
    )


def _draw_users(ax: Any, view: EpisodeView, dense: bool, show_start: bool) -> None:
    """The users in slot t, covered so far or not, and (``show_start``) mobile users' starts."""
    if show_start and view.users_start is not None and view.n_users:
        ax.scatter(
            view.users_start[:, 0],
            view.users_start[:, 1],
            s=5,
            c="0.7",
            alpha=0.5,
            linewidths=0,
            zorder=3,
            label="users at the start",
        )
    if view.n_users:
        cov = view.covered
        ax.scatter(
            view.users_xy[~cov, 0],
            view.users_xy[~cov, 1],
            s=3 if dense else 12,
            c=UNCOVERED,
            linewidths=0,
            zorder=4,
            label=f"not covered ({int((~cov).sum())})",
        )
        ax.scatter(
            view.users_xy[cov, 0],
            view.users_xy[cov, 1],
            s=3 if dense else 14,
            c=COVERED,
            linewidths=0,
            zorder=4,
            label=f"covered ({int(cov.sum())})",
        )


def _draw_uav(ax: Any, view: EpisodeView, k: int, dense: bool) -> None:
    """UAV ``k``'s trajectory in its colour: a square at the start, a triangle now (with its
    altitude written beside it when the view has altitudes)."""
    colour = UAV_COLOURS[k % len(UAV_COLOURS)]
    path = view.trajectory[:, k, :]
    now_alt = None if view.altitudes is None else float(view.altitudes[-1, k])
    ax.plot(
        path[:, 0],
        path[:, 1],
        "-",
        color=colour,
        linewidth=0.8 if dense else 1.6,
        alpha=0.75 if dense else 0.9,
        zorder=5,
        marker="" if dense else "o",
        markersize=2.5,
    )
    ax.plot(
        path[0, 0],
        path[0, 1],
        "s",
        color=colour,
        markersize=5 if dense else 8,
        markeredgecolor="black",
        zorder=6,
        label=(
            f"UAV {k} (■ start, ▲ now" + ("" if now_alt is None else f", {now_alt:g} m") + ")"
            if view.n_uavs <= 6
            else None
        ),
    )
    ax.plot(
        path[-1, 0],
        path[-1, 1],
        "^",
        color=colour,
        markersize=6 if dense else 9,
        markeredgecolor="black",
        zorder=6,
    )
    if now_alt is not None:
        ax.annotate(
            f"{now_alt:g} m",
            (float(path[-1, 0]), float(path[-1, 1])),
            xytext=(6, 6),
            textcoords="offset points",
            fontsize=7,
            color=colour,
            zorder=7,
        )


def _draw_labels(ax: Any, view: EpisodeView, title: str | None, legend: bool) -> None:
    """The axis labels, the title (by default: distinct users covered, the slot) and the legend."""
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    if title is None:
        title = (
            f"{view.scenario} — {view.distinct}/{view.n_users} users, slot {view.t}/{view.slots}"
        )
    ax.set_title(title, fontsize=10)
    if legend:
        ax.legend(
            loc="upper left",
            bbox_to_anchor=(1.01, 1.0),
            fontsize=8,
            frameon=False,
            borderaxespad=0.0,
        )


def _figure(width: float, height: float, dpi: int):
    return new_figure(width, height, dpi)


def _episode_figure(
    source: EpisodeView | EpisodeSource,
    t: int | None,
    title: str | None,
    dpi: int,
    legend: bool = True,
):
    fig = _figure(8.4 if legend else 6.4, 6.4, dpi)
    ax = fig.add_axes((0.1, 0.08, 0.62 if legend else 0.86, 0.84))
    draw_episode(ax, source, t=t, title=title, legend=legend)
    return fig


def render_frame(
    source: EpisodeView | EpisodeSource, dpi: int = 80, legend: bool = True
) -> np.ndarray:
    """A view (or a source's current slot) as an (H, W, 3) uint8 RGB image (``rgb_array``)."""
    fig = _episode_figure(source, None, None, dpi, legend)
    fig.canvas.draw()
    img = np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()
    fig.clf()
    return img


def save_episode_png(
    source: EpisodeView | EpisodeSource,
    path: str | os.PathLike[str],
    title: str | None = None,
    dpi: int = 110,
) -> Path:
    """Draw the episode (a view, or a source such as the env at its current slot) and write a PNG
    atomically."""
    target = Path(path)
    fig = _episode_figure(source, None, title, dpi)
    return save_figure(fig, target)


def save_episode_gif(
    source: EpisodeSource | Sequence[EpisodeView],
    path: str | os.PathLike[str],
    title: str | None = None,
    fps: int = 4,
    dpi: int = 80,
) -> Path:
    """Animate an episode slot by slot into a GIF atomically: the views of a source's (finished or
    running) episode at slots 0..t, or the given views in order.

    ``title`` may contain ``{t}``, ``{slots}``, ``{users}`` and ``{n_users}``, filled per frame.
    """
    from matplotlib.animation import FuncAnimation, PillowWriter

    if isinstance(source, Sequence):
        views = list(source)
    else:
        now = source.episode_view()
        views = [source.episode_view(t) for t in range(now.t + 1)] if now.started else []
    if not views:
        raise RuntimeError("save_episode_gif: reset() and play the episode first")
    fig = _figure(8.4, 6.4, dpi)
    ax = fig.add_axes((0.1, 0.08, 0.62, 0.84))

    def frame(i: int) -> list:
        ax.clear()
        v = views[i]
        ttl = (
            None
            if title is None
            else title.format(t=v.t, slots=v.slots, users=v.distinct, n_users=v.n_users)
        )
        draw_episode(ax, v, title=ttl)
        return []

    anim = FuncAnimation(
        fig, frame, frames=len(views), interval=1000 / fps, blit=False, repeat=False
    )
    target = Path(path)
    with atomic_path(target, suffix=".gif") as tmp:
        anim.save(str(tmp), writer=PillowWriter(fps=fps))
    fig.clf()
    return target
