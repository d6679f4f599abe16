"""Ground users: sampling from a (truncated) Gaussian mixture, cluster drift, and tracks.

Pure functions over stacked arrays; every random draw comes from the generator passed in.
Users are stored as their positions before slot 1 (``xy0``, shape (N, 2)) plus a per-user
velocity (N, 2) inherited from the cluster and, when ``jitter_std > 0``, a cumulative random-walk
offset drawn for the whole episode at reset. The position in slot t is then
``xy0 + t·v + jitter_cum[t]`` (:func:`users_at`): exact, random-access (the oracle and the greedy
look-ahead read future slots) and the same for every consumer. Users of the other mobility
models (random waypoint, Gauss–Markov: :mod:`uavmulti.sim.mobility`) have no velocity; their
whole paths are drawn at reset as a track (T+1, N, 2), and the position in slot t is
``track[min(t, T)]``.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from ..scenario import Scenario
from ..scenario.limits import MAX_RESAMPLE_ROUNDS

__all__ = ["Mixture", "mixture_of", "sample_users", "jitter_offsets", "users_at"]


@dataclass(frozen=True)
class Mixture:
    """A scenario's Gaussian mixture as arrays. K components."""

    weights: np.ndarray  # (K,)
    means: np.ndarray  # (K, 2) metres
    sigmas: np.ndarray  # (K, 2) standard deviations, metres
    velocities: np.ndarray  # (K, 2) m per slot
    jitter_std: float
    side: float
    out_of_area: str

    @property
    def moving(self) -> bool:
        return bool(np.any(self.velocities != 0.0) or self.jitter_std > 0.0)

    @functools.cached_property
    def cum_weights(self) -> np.ndarray:
        """Cumulative weights, normalised to end at 1 (component draw by ``searchsorted``)."""
        cum = np.cumsum(self.weights)
        return cum / cum[-1]


def mixture_of(scenario: Scenario) -> Mixture:
    """Arrays of the scenario's mixture, velocities resolved per cluster."""
    u = scenario.users
    clusters = u.clusters
    default_v = (0.0, 0.0)
    jitter = 0.0
    if u.mobility is not None and u.mobility.model == "drift":
        m = u.mobility
        default_v = (m.speed * math.cos(m.direction), m.speed * math.sin(m.direction))
        jitter = m.jitter_std
    vel = [c.velocity if c.velocity is not None else default_v for c in clusters]
    return Mixture(
        weights=np.array([c.weight for c in clusters], dtype=np.float64),
        means=np.array([c.mean for c in clusters], dtype=np.float64),
        sigmas=np.array([c.sigma for c in clusters], dtype=np.float64),
        velocities=np.array(vel, dtype=np.float64),
        jitter_std=float(jitter),
        side=float(scenario.area.side),
        out_of_area=u.out_of_area,
    )


def _draw(rng: np.random.Generator, n: int, mix: Mixture) -> tuple[np.ndarray, np.ndarray]:
    cum = mix.cum_weights
    comp = np.minimum(np.searchsorted(cum, rng.random(n), side="right"), len(cum) - 1)
    xy = mix.means[comp] + rng.standard_normal((n, 2)) * mix.sigmas[comp]
    return xy, comp


def sample_users(rng: np.random.Generator, n: int, mix: Mixture) -> tuple[np.ndarray, np.ndarray]:
    """Draw ``n`` users i.i.d. from the mixture.

    Returns positions (n, 2) float64 and cluster indices (n,). ``out_of_area``: ``resample`` redraws
    (component and position) every user outside [0, L]², which samples the truncated mixture;
    ``clip`` moves them onto the boundary; ``keep`` leaves them where they fell.

    ``resample`` gives up after :data:`~uavmulti.scenario.limits.MAX_RESAMPLE_ROUNDS` rounds with
    a ``RuntimeError``; loading a scenario already refuses a mixture with so little mass inside
    the area that this could happen (``uavmulti.scenario.checks``), so only a hand-made
    :class:`Mixture` gets here.
    """
    xy, comp = _draw(rng, n, mix)
    if mix.out_of_area == "clip":
        np.clip(xy, 0.0, mix.side, out=xy)
    elif mix.out_of_area == "resample":
        side = mix.side
        bad = np.flatnonzero(((xy < 0.0) | (xy > side)).any(axis=1))
        for _ in range(MAX_RESAMPLE_ROUNDS):
            if bad.size == 0:
                break
            new_xy, new_comp = _draw(rng, bad.size, mix)
            xy[bad], comp[bad] = new_xy, new_comp
            # only the redrawn users can still be outside (the same set as re-checking everyone)
            bad = bad[((new_xy < 0.0) | (new_xy > side)).any(axis=1)]
        else:
            raise RuntimeError(
                "users.out_of_area=resample: the mixture puts almost no mass inside the area"
            )
    return xy, comp


def jitter_offsets(rng: np.random.Generator, n: int, slots: int, std: float) -> np.ndarray | None:
    """Cumulative random-walk offsets (slots + 1, n, 2), row 0 zero; ``None`` when ``std == 0``."""
    if std <= 0.0:
        return None
    steps = rng.standard_normal((slots, n, 2)) * std
    out = np.zeros((slots + 1, n, 2))
    np.cumsum(steps, axis=0, out=out[1:])
    return out


def users_at(
    xy0: np.ndarray,
    velocity: np.ndarray | None,
    t: int,
    jitter_cum: np.ndarray | None = None,
    track: np.ndarray | None = None,
) -> np.ndarray:
    """User positions (N, 2) in slot ``t`` (t = 0 is before the first slot).

    Users on a ``track`` (T+1, N, 2) (a mobility model's paths, drawn at reset) are at
    ``track[min(t, T)]``; otherwise at ``xy0 + t·velocity (+ jitter_cum[t])``."""
    if track is not None:
        return track[min(t, track.shape[0] - 1)]
    if velocity is None:
        return xy0
    xy = xy0 + t * velocity
    if jitter_cum is not None:
        xy = xy + jitter_cum[t]
    return xy
