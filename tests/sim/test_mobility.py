"""Mobility models: seeding, staying in the area, each model's statistics, the reflection rule."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from uavmulti.sim.mobility import ar_scan, draw_track, fold


def rwp(speed=(0.5, 1.5), pause=(0, 5)) -> SimpleNamespace:
    return SimpleNamespace(model="random_waypoint", speed=speed, pause=pause)


def gm(alpha=0.75, speed=1.0, direction=0.5, speed_std=0.3, direction_std=0.4) -> SimpleNamespace:
    return SimpleNamespace(
        model="gauss_markov",
        alpha=alpha,
        speed=speed,
        direction=direction,
        speed_std=speed_std,
        direction_std=direction_std,
    )


def uniform_users(seed: int, n: int, side: float) -> np.ndarray:
    """Uniform start points (a generator of its own: not the track's first waypoints)."""
    return np.random.default_rng([seed, 1]).uniform(0.0, side, size=(n, 2))


def steps_of(track: np.ndarray) -> np.ndarray:
    """Step lengths (T, N)."""
    d = np.diff(track, axis=0)
    return np.hypot(d[..., 0], d[..., 1])


# --- seeding and shape ------------------------------------------------------------------------


@pytest.mark.parametrize("mob", [rwp(), gm()], ids=["rwp", "gm"])
def test_same_seed_same_track_and_row0_is_xy0(mob):
    xy0 = uniform_users(0, 30, 1000.0)
    keep = xy0.copy()
    a = draw_track(np.random.default_rng(5), xy0, mob, 67, 1000.0)
    b = draw_track(np.random.default_rng(5), xy0, mob, 67, 1000.0)
    c = draw_track(np.random.default_rng(6), xy0, mob, 67, 1000.0)
    assert a.shape == (68, 30, 2) and a.dtype == np.float64
    assert np.array_equal(a, b)
    assert not np.array_equal(a[1:], c[1:])
    assert np.array_equal(a[0], xy0)
    assert np.array_equal(xy0, keep)  # the input is not modified


def test_unknown_model_and_bad_parameters_are_refused():
    xy0 = np.zeros((2, 2))
    rng = np.random.default_rng(0)
    with pytest.raises(ValueError, match="unknown mobility model 'drift'"):
        draw_track(rng, xy0, SimpleNamespace(model="drift"), 5, 10.0)
    with pytest.raises(ValueError, match="random_waypoint"):
        draw_track(rng, xy0, rwp(speed=(0.0, 1.0)), 5, 10.0)
    with pytest.raises(ValueError, match="alpha"):
        draw_track(rng, xy0, gm(alpha=1.5), 5, 10.0)


# --- staying in the area ----------------------------------------------------------------------


@settings(max_examples=25, deadline=None)
@given(
    side=st.floats(1.0, 2000.0),
    lo=st.floats(0.01, 3.0),
    span=st.floats(0.0, 2.0),
    pause=st.tuples(st.integers(0, 3), st.integers(0, 3)),
    seed=st.integers(0, 2**32 - 1),
)
def test_random_waypoint_users_stay_in_the_area(side, lo, span, pause, seed):
    # speeds relative to the side, up to three sides per slot
    mob = rwp(speed=(lo * side, (lo + span) * side), pause=(min(pause), max(pause)))
    tr = draw_track(np.random.default_rng(seed), uniform_users(seed, 16, side), mob, 150, side)
    assert np.all((tr >= 0.0) & (tr <= side))


@settings(max_examples=25, deadline=None)
@given(
    side=st.floats(1.0, 2000.0),
    alpha=st.floats(0.0, 1.0),
    speed=st.floats(0.0, 3.0),
    speed_std=st.floats(0.0, 3.0),
    direction=st.floats(-10.0, 10.0),
    direction_std=st.floats(0.0, 5.0),
    seed=st.integers(0, 2**32 - 1),
)
def test_gauss_markov_users_stay_in_the_area(
    side, alpha, speed, speed_std, direction, direction_std, seed
):
    # speeds relative to the side: steps from nothing to several sides long
    mob = gm(alpha, speed * side, direction, speed_std * side, direction_std)
    tr = draw_track(np.random.default_rng(seed), uniform_users(seed, 16, side), mob, 150, side)
    assert np.all((tr >= 0.0) & (tr <= side))


# --- random waypoint --------------------------------------------------------------------------


def rwp_reference(rng, xy0, slots, side, speed, pause):
    """The documented model and draw order, one user and one slot at a time in plain Python."""
    n = len(xy0)
    out = np.empty((slots + 1, n, 2))
    out[0] = xy0
    here = [tuple(map(float, p)) for p in xy0]
    t0 = [1] * n
    while True:
        users = [i for i in range(n) if t0[i] <= slots]
        if not users:
            return out
        ways = rng.uniform(0.0, side, size=(len(users), 2))
        vels = rng.uniform(speed[0], speed[1], size=len(users))
        rests = rng.integers(pause[0], pause[1], size=len(users), endpoint=True)
        for (x, y), v, rest, i in zip(ways, vels, rests, users, strict=True):
            (qx, qy), dist = here[i], math.hypot(x - here[i][0], y - here[i][1])
            legs = max(1, math.ceil(dist / v))
            for k in range(1, legs + int(rest) + 1):
                t = t0[i] + k - 1
                if t > slots:
                    break
                f = min(k * v / dist, 1.0) if dist > 0 and k < legs else 1.0
                out[t, i] = (x, y) if f == 1.0 else (qx + f * (x - qx), qy + f * (y - qy))
            t0[i] += legs + int(rest)
            here[i] = (float(x), float(y))


def test_random_waypoint_matches_the_documented_draw_order():
    side, speed, pause = 30.0, (1.0, 4.0), (0, 3)
    xy0 = uniform_users(1, 12, side)
    rng = np.random.default_rng(9)
    got = draw_track(rng, xy0, rwp(speed, pause), 200, side)
    after = rng.random()
    ref_rng = np.random.default_rng(9)
    ref = rwp_reference(ref_rng, xy0, 200, side, speed, pause)
    assert np.allclose(got, ref, rtol=0.0, atol=1e-9)
    assert ref_rng.random() == after  # the same number of draws
    # the first leg: every user's waypoint and speed are the first two blocks of draws
    rng = np.random.default_rng(9)
    wp = rng.uniform(0.0, side, size=(12, 2))
    v = rng.uniform(*speed, size=12)
    p = rng.integers(*pause, size=12, endpoint=True)
    for n in range(12):
        length = float(np.hypot(*(wp[n] - xy0[n])))
        k = max(1, math.ceil(length / v[n]))  # the slot of arrival
        assert np.array_equal(got[k, n], wp[n])  # lands exactly on its waypoint
        unit = (wp[n] - xy0[n]) / length
        for t in range(1, k):  # straight toward it at its speed
            assert np.allclose(got[t, n], xy0[n] + t * v[n] * unit, atol=1e-9)
        assert np.array_equal(got[k : k + p[n] + 1, n], np.broadcast_to(wp[n], (p[n] + 1, 2)))
        assert not np.array_equal(got[k + p[n] + 1, n], wp[n])  # then the next leg


def runs(moved: np.ndarray) -> list[tuple[bool, int, int]]:
    """(moving, start, stop) runs of one user's per-slot 'moved' flags."""
    out, start = [], 0
    for t in range(1, len(moved) + 1):
        if t == len(moved) or moved[t] != moved[start]:
            out.append((bool(moved[start]), start, t))
            start = t
    return out


def test_random_waypoint_legs_speeds_and_pauses():
    side, (lo, hi), (p_lo, p_hi) = 40.0, (0.5, 2.0), (1, 3)
    tr = draw_track(
        np.random.default_rng(3),
        uniform_users(3, 60, side),
        rwp((lo, hi), (p_lo, p_hi)),
        1500,
        side,
    )
    step = steps_of(tr)
    speeds, pauses = [], []
    for n in range(tr.shape[1]):
        rs = runs(step[:, n] > 0.0)
        assert rs[0][0]  # every user starts with a leg
        for i, (mov, a, b) in enumerate(rs):
            last = i == len(rs) - 1
            if not mov:
                if not last:  # a pause cut by the episode's end is shorter
                    pauses.append(b - a)
                continue
            s = step[a:b, n]
            if not last:
                # one leg (a pause of >= 1 slot follows every arrival): a constant speed in
                # [lo, hi], and a last step of at most that speed onto the waypoint
                v = s[0] if b - a > 1 else None
                if v is not None:
                    assert lo - 1e-9 <= v <= hi + 1e-9
                    assert np.allclose(s[:-1], v, rtol=1e-9)
                    assert s[-1] <= v + 1e-9
                    speeds.append(v)
                # straight: every position of the leg lies on the segment start -> waypoint
                p0, p1 = tr[a, n], tr[b, n]
                u = (p1 - p0) / np.hypot(*(p1 - p0))
                off = tr[a : b + 1, n] - p0
                assert np.allclose(off[:, 0] * u[1] - off[:, 1] * u[0], 0.0, atol=1e-7)
    pauses_a = np.array(pauses)
    assert pauses_a.min() == p_lo and pauses_a.max() == p_hi
    freq = np.bincount(pauses_a, minlength=p_hi + 1)[p_lo:] / pauses_a.size
    assert np.allclose(freq, 1 / 3, atol=0.03)  # uniform over {1, 2, 3}
    # speeds of legs at least two slots long: uniform in [lo, hi] (slightly favouring the slow)
    speeds_a = np.array(speeds)
    assert len(speeds_a) > 2000
    assert abs(speeds_a.mean() - (lo + hi) / 2) < 0.05
    # while moving, the step is at most the top speed
    assert step.max() <= hi + 1e-9


def test_random_waypoint_long_run_mean_speed():
    """Renewal-reward: the mean step over many cycles is E[L] / E[max(1, ⌈L/v⌉) + P]."""
    side, speed, pause = 20.0, (0.5, 2.0), (0, 4)
    tr = draw_track(
        np.random.default_rng(4), uniform_users(4, 100, side), rwp(speed, pause), 3000, side
    )
    measured = steps_of(tr).mean()
    # the expectation by Monte Carlo on independent draws (legs join two uniform points)
    mc = np.random.default_rng(123)
    m = 400_000
    length = np.hypot(*(mc.uniform(0, side, (2, m, 2))[0] - mc.uniform(0, side, (m, 2))).T)
    v = mc.uniform(*speed, m)
    p = mc.integers(pause[0], pause[1], m, endpoint=True)
    expected = length.mean() / (np.maximum(1, np.ceil(length / v)) + p).mean()
    assert abs(measured / expected - 1.0) < 0.015, (measured, expected)  # ⌈L/v⌉ matters: ~4%
    # and below the mean speed of a user that never pauses
    assert measured < np.mean(speed)


def test_random_waypoint_zero_pause_never_stands_still():
    tr = draw_track(
        np.random.default_rng(8), uniform_users(8, 50, 100.0), rwp((1, 1), (0, 0)), 400, 100.0
    )
    step = steps_of(tr)
    assert step.min() > 0.0 and step.max() <= 1.0 + 1e-9


def test_random_waypoint_user_outside_walks_in():
    xy0 = np.array([[-50.0, 30.0], [120.0, 120.0]])
    tr = draw_track(np.random.default_rng(0), xy0, rwp((5, 5), (0, 0)), 200, 100.0)
    assert np.all((tr[60:] >= 0.0) & (tr[60:] <= 100.0))


# --- Gauss–Markov -----------------------------------------------------------------------------


def free_gm(mob, n=400, slots=500, seed=0) -> np.ndarray:
    """A track in an area so large that nobody reaches the border."""
    side = 1e7
    return draw_track(np.random.default_rng(seed), np.full((n, 2), side / 2), mob, slots, side)


def test_gauss_markov_mean_speed_and_memory():
    alpha, s_bar, s_std, d_bar, d_std = 0.75, 2.0, 0.3, 0.3, 0.2
    tr = free_gm(gm(alpha, s_bar, d_bar, s_std, d_std))
    step = steps_of(tr)
    assert abs(step.mean() - s_bar) < 0.02
    assert abs(step.std() - s_std) < 0.02  # the stationary std is σ_s (started at the mean)
    lag1 = np.corrcoef(step[:-1].ravel(), step[1:].ravel())[0, 1]
    assert abs(lag1 - alpha) < 0.03
    d = np.diff(tr, axis=0)
    ang = np.arctan2(d[..., 1], d[..., 0])
    assert abs(ang.mean() - d_bar) < 0.01 and abs(ang.std() - d_std) < 0.01


def test_gauss_markov_alpha_zero_is_memoryless():
    s_bar, s_std, d_bar, d_std = 3.0, 0.5, -1.0, 0.3
    tr = free_gm(gm(0.0, s_bar, d_bar, s_std, d_std))
    step = steps_of(tr)
    assert abs(step.mean() - s_bar) < 0.01 and abs(step.std() - s_std) < 0.01
    assert abs(np.corrcoef(step[:-1].ravel(), step[1:].ravel())[0, 1]) < 0.02
    d = np.diff(tr, axis=0)
    ang = np.arctan2(d[..., 1], d[..., 0])
    assert abs(ang.mean() - d_bar) < 0.01 and abs(ang.std() - d_std) < 0.01
    assert abs(np.corrcoef(ang[:-1].ravel(), ang[1:].ravel())[0, 1]) < 0.02


def test_gauss_markov_speed_is_clipped_at_zero():
    # mean 0, α = 0: the speed is max(0, N(0, σ²)): half the slots stand still
    tr = free_gm(gm(0.0, 0.0, 0.0, 2.0, 1.0), n=200, slots=500)
    step = steps_of(tr)
    assert abs((step == 0.0).mean() - 0.5) < 0.01
    assert abs(step.mean() - 2.0 / math.sqrt(2 * math.pi)) < 0.02


def test_gauss_markov_alpha_one_keeps_the_initial_velocity():
    s_bar, d_bar = 1.5, 2.0
    tr = free_gm(gm(1.0, s_bar, d_bar, 5.0, 5.0), n=5, slots=300)  # the noise has no effect
    t = np.arange(301)[:, None]
    want = tr[0, :, None, :] + (t * s_bar)[None, :, :] * np.array(
        [math.cos(d_bar), math.sin(d_bar)]
    )
    assert np.allclose(tr, want.transpose(1, 0, 2), rtol=0.0, atol=1e-6)


def one_user(xy, speed, direction, slots, side=10.0) -> np.ndarray:
    mob = gm(1.0, speed, direction, 1.0, 1.0)
    return draw_track(np.random.default_rng(0), np.array([xy], float), mob, slots, side)[:, 0]


def test_reflection_hand_worked_on_one_user():
    # x: 9 -> 12 is folded to 8 and the heading turns to π; 2 -> -1 is folded to 1 and turns
    # back to 0; 7 -> 10 ends on the border (inside: no turn); 10 -> 13 folds to 7
    tr = one_user((9.0, 5.0), 3.0, 0.0, 8)
    assert np.allclose(tr[:, 0], [9, 8, 5, 2, 1, 4, 7, 10, 7], atol=1e-12)
    assert np.allclose(tr[:, 1], 5.0, atol=1e-12)
    # y: 1 -> -3 folds to 3 (heading up), 7 -> 11 folds to 9 (heading down)
    tr = one_user((5.0, 1.0), 4.0, -math.pi / 2, 4)
    assert np.allclose(tr[:, 1], [1, 3, 7, 9, 5], atol=1e-12)
    assert np.allclose(tr[:, 0], 5.0, atol=1e-12)
    # a corner: both coordinates fold in one step, the heading reverses
    tr = one_user((9.0, 9.0), 2.0 * math.sqrt(2), math.pi / 4, 3)
    assert np.allclose(tr, [[9, 9], [9, 9], [7, 7], [5, 5]], atol=1e-12)


def test_reflection_of_steps_longer_than_the_side():
    # 1 + 25 = 26: bounces at 10 and at 0, ends at 6 still heading +x; 6 + 25 = 31: one more
    # bounce in all -> 9 heading -x; 9 - 25 = -16: two bounces -> 4 still heading -x;
    # 4 - 25 = -21: three -> 1 heading +x; 1 + 25 -> 6
    tr = one_user((1.0, 5.0), 25.0, 0.0, 5)
    assert np.allclose(tr[:, 0], [1, 6, 9, 4, 1, 6], atol=1e-12)


def test_fold_table():
    p = np.array([-21.0, -16.0, -3.0, 0.0, 4.0, 10.0, 12.0, 20.0, 26.0, 31.0, -1e-300])
    assert fold(p, 10.0).tolist() == [1, 4, 3, 0, 4, 10, 8, 0, 6, 9, 1e-300]
    inside = np.random.default_rng(0).uniform(0.0, 10.0, 1000)
    assert np.array_equal(fold(inside, 10.0), inside)  # bit for bit


def test_reflection_mirrors_the_mean_heading_too():
    # α = 0, no noise: the heading is the (user's own) mean heading in every slot; after the
    # wall at x = 10 the user keeps walking away from it instead of pressing against it
    mob = gm(alpha=0.0, speed=1.0, direction=0.0, speed_std=0.0, direction_std=0.0)
    tr = draw_track(np.random.default_rng(0), np.array([[8.5, 5.0]]), mob, 6, 10.0)[:, 0]
    assert np.allclose(tr[:, 0], [8.5, 9.5, 9.5, 8.5, 7.5, 6.5, 5.5], atol=1e-12)


def test_ar_scan_matches_the_recursion():
    a = np.random.default_rng(1).standard_normal((37, 3))
    for alpha in (0.0, 0.4, 0.9, 1.0):
        y, want = np.full(3, 2.0), []
        for t in range(37):
            y = alpha * y + a[t]
            want.append(y)
        assert np.allclose(ar_scan(a, alpha, 2.0), want, rtol=0, atol=1e-12)


def test_gauss_markov_user_outside_is_folded_in():
    xy0 = np.array([[-3.0, 5.0], [5.0, 14.0]])
    tr = draw_track(np.random.default_rng(0), xy0, gm(0.5, 0.5, 0.0, 0.1, 0.1), 20, 10.0)
    assert np.all((tr[1:] >= 0.0) & (tr[1:] <= 10.0))


@pytest.mark.parametrize(
    "mobility",
    [
        {"model": "random_waypoint", "speed": [0.5, 1.5], "pause": [0, 5]},
        {"model": "gauss_markov", "alpha": 0.5, "speed": 1.0, "direction": 0.2},
    ],
)
def test_the_scenario_mobility_section_drives_a_track(mobility):
    from uavmulti.scenario import Scenario

    scn = Scenario.model_validate(
        {
            "name": "t/m",
            "users": {
                "clusters": [{"weight": 1.0, "mean": [500, 500], "std": 50}],
                "mobility": mobility,
            },
        }
    )
    xy0 = uniform_users(0, 20, scn.area.side)
    tr = draw_track(np.random.default_rng(0), xy0, scn.users.mobility, 67, scn.area.side)
    assert tr.shape == (68, 20, 2) and np.all((tr >= 0) & (tr <= scn.area.side))
    assert steps_of(tr).max() > 0.0
