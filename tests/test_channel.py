"""The air-to-ground channel: path loss by hand, the radii of the presets, the radius as the exact
boundary of the covered disk, the LoS inversion, and the optimal altitude against brute force
and against the published optimum of the model's source."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from uavmulti.channel import (
    ENVIRONMENTS,
    SPEED_OF_LIGHT,
    Channel,
    elevation_deg,
    fspl_db,
    ground_radii,
    ground_radius,
    los_distance,
    los_nlos_loss_db,
    los_probability,
    los_probability_at,
    optimal_altitude,
    optimal_angle,
    path_loss_db,
)

URBAN = Channel.preset("urban", 2.0e9, 100.0)


def test_path_loss_by_hand():
    # Urban (a = 9.61, b = 0.16, η_LoS = 1, η_NLoS = 20 dB), f = 2 GHz, h = 100 m, r = 100 m:
    #   4π·f/c = 4π · 2e9 / 299 792 458 = 83.83380   -> 20·log10 = 38.46838 dB
    #   d = √(100² + 100²) = 141.42136 m              -> 20·log10 = 43.01030 dB
    #   FSPL = 38.46838 + 43.01030 = 81.47868 dB
    #   θ = atan2(100, 100) = 45°
    #   P_LoS = 1 / (1 + 9.61·exp(−0.16·(45 − 9.61))) = 1 / (1 + 9.61·0.0034742) = 0.967692
    #   excess = 0.967692·1 + 0.032308·20 = 1.61385 dB
    #   mean path loss = 81.47868 + 1.61385 = 83.09254 dB
    assert float(fspl_db(141.42136, 2.0e9)) == pytest.approx(81.47868, abs=1e-4)
    assert float(los_probability(45.0, 9.61, 0.16)) == pytest.approx(0.967692, abs=1e-6)
    assert float(path_loss_db(100.0, 100.0, URBAN)) == pytest.approx(83.09254, abs=1e-4)
    assert float(path_loss_db(100.0, 100.0, URBAN, "los")) == pytest.approx(82.47868, abs=1e-4)
    assert float(path_loss_db(100.0, 100.0, URBAN, "nlos")) == pytest.approx(101.47868, abs=1e-4)


def test_second_point_by_hand():
    # Suburban (4.88, 0.43, 0.1, 21), f = 1 GHz, h = 50 m, r = 0 (directly below):
    #   θ = 90°; P_LoS = 1 / (1 + 4.88·exp(−0.43·85.12)) = 1 − 6.1e-16 (1 to float precision)
    #   FSPL = 20·log10(4π · 50 · 1e9 / 299 792 458) = 20·log10(2095.845) = 66.42718 dB
    #   mean = 66.42718 + 0.1 = 66.52718 dB
    ch = Channel.preset("suburban", 1.0e9, 100.0)
    assert float(path_loss_db(0.0, 50.0, ch)) == pytest.approx(66.52718, abs=1e-4)


@pytest.mark.parametrize(
    "env, expected",
    [("suburban", 546.0), ("urban", 261.0), ("dense_urban", 178.0), ("highrise_urban", 48.0)],
)
def test_preset_radii_at_100_m(env, expected):
    ch = Channel.preset(env, 2.0e9, 100.0)
    assert abs(ground_radius(100.0, ch) - expected) <= 1.0


@pytest.mark.parametrize("env", sorted(ENVIRONMENTS))
@pytest.mark.parametrize("kind", ["mean", "los", "nlos"])
@pytest.mark.parametrize("h", [20.0, 100.0, 400.0])
def test_radius_is_the_boundary(env, kind, h):
    ch = Channel.preset(env, 2.0e9, 105.0)
    r = ground_radius(h, ch, kind)
    if float(path_loss_db(0.0, h, ch, kind)) > ch.threshold_db:
        assert r == 0.0  # nobody covered: the documented convention
        return
    assert r > 0.0
    assert float(path_loss_db(r, h, ch, kind)) <= ch.threshold_db
    assert float(path_loss_db(np.nextafter(r, math.inf), h, ch, kind)) > ch.threshold_db
    # and a coarser step beyond it is out, one inside is in
    assert float(path_loss_db(r * (1 + 1e-9), h, ch, kind)) > ch.threshold_db
    assert float(path_loss_db(r * (1 - 1e-9), h, ch, kind)) <= ch.threshold_db


@pytest.mark.parametrize("env", sorted(ENVIRONMENTS))
@pytest.mark.parametrize("kind", ["mean", "los", "nlos"])
def test_many_altitudes_at_once_equal_one_at_a_time(env, kind):
    ch = Channel.preset(env, 2.0e9, 105.0)
    hs = [1e-70, 1e-3, *np.linspace(1.0, 3000.0, 97).tolist(), 1e5]
    assert ground_radii(hs, ch, kind) == tuple(ground_radius(h, ch, kind) for h in hs)
    assert ground_radii([], ch, kind) == ()


def test_nobody_covered_gives_zero():
    ch = Channel.preset("urban", 2.0e9, 60.0)  # FSPL at 100 m alone is 78.5 dB
    assert ground_radius(100.0, ch) == 0.0


@settings(max_examples=200, deadline=None)
@given(
    env=st.sampled_from(sorted(ENVIRONMENTS)),
    h=st.floats(1.0, 2000.0),
    r1=st.floats(0.0, 1e4),
    dr=st.floats(1e-6, 1e4),
    kind=st.sampled_from(["mean", "los", "nlos"]),
)
def test_path_loss_grows_with_ground_distance(env, h, r1, dr, kind):
    ch = Channel.preset(env, 2.0e9, 100.0)
    near, far = float(path_loss_db(r1, h, ch, kind)), float(path_loss_db(r1 + dr, h, ch, kind))
    assert near <= far
    if math.hypot(r1 + dr, h) > math.hypot(r1, h) * (1 + 1e-12):  # a step floats can see
        assert near < far


@settings(max_examples=200, deadline=None)
@given(env=st.sampled_from(sorted(ENVIRONMENTS)), h=st.floats(1.0, 1000.0), r=st.floats(0.5, 5e3))
def test_los_distance_inverts_the_los_probability(env, h, r):
    ch = Channel.preset(env, 2.0e9, 100.0)
    u = float(los_probability(elevation_deg(r, h), ch.a, ch.b))
    # where P_LoS is within 1e-6 of 1 the draw u itself is rounded too coarsely to invert well
    assume(1.0 - u > 1e-6)
    back = los_distance(u, h, ch)
    assert back == pytest.approx(r, rel=1e-6)
    # LoS holds for r < los_distance(u): just inside is LoS for this u, just outside is not
    for q, los in ((r * (1 - 1e-6), True), (r * (1 + 1e-6), False)):
        assert (u < float(los_probability(elevation_deg(q, h), ch.a, ch.b))) is los


def test_los_distance_extremes_and_arrays():
    p90 = float(los_probability(90.0, URBAN.a, URBAN.b))
    assert los_distance(0.0, 100.0, URBAN) == math.inf  # u = 0: LoS everywhere
    assert los_distance(min(1.0, p90 + 1e-9), 100.0, URBAN) == 0.0  # never LoS
    u = np.array([[0.1, 0.5], [0.9, 0.0]])
    out = los_distance(u, 100.0, URBAN)
    assert out.shape == (2, 2)
    assert out[0, 0] > out[0, 1] > out[1, 0] > 0 and out[1, 1] == math.inf
    for i in range(2):
        for j in range(2):
            assert out[i, j] == los_distance(float(u[i, j]), 100.0, URBAN)


@pytest.mark.parametrize("env", sorted(ENVIRONMENTS))
def test_optimal_altitude_agrees_with_a_brute_force_scan(env):
    ch = Channel.preset(env, 2.0e9, 110.0)
    h_star, r_star = optimal_altitude(ch)
    hs = np.linspace(1.0, 5000.0, 2500)
    radii = [ground_radius(float(h), ch) for h in hs]
    best = int(np.argmax(radii))
    # no altitude of the scan beats the optimum; the scan's best lies within one step of h*
    assert max(radii) <= r_star * (1 + 1e-9)
    assert abs(hs[best] - h_star) <= 2 * (hs[1] - hs[0])
    # a finer local scan around h* (1 mm steps) does not beat it either
    local = [ground_radius(h_star + dh, ch) for dh in np.linspace(-0.5, 0.5, 1001)]
    assert max(local) <= r_star * (1 + 1e-12)


def test_optimum_against_the_published_model():
    """The letter of Al-Hourani, Kandeepan and Lardner (2014) shows that the best elevation angle
    depends only on the environment (not on the threshold) and gives it per environment; the
    values below are those angles as we read them (20.34°, 42.44°, 54.62°, 75.52°). Its figure
    of the maximum radius against the threshold is checked by shape, not by read-off numbers:
    R* grows with the threshold (10× per 20 dB, the free-space law), the environments keep the
    order suburban > urban > dense urban > highrise urban, and h* = R*·tan θ*."""
    published = {
        "suburban": 20.34,
        "urban": 42.44,
        "dense_urban": 54.62,
        "highrise_urban": 75.52,
    }
    for env, theta in published.items():
        for thr in (90.0, 110.0, 130.0):
            ch = Channel.preset(env, 2.0e9, thr)
            assert optimal_angle(ch) == pytest.approx(theta, abs=0.01)
            h_star, r_star = optimal_altitude(ch)
            assert h_star == pytest.approx(r_star * math.tan(math.radians(optimal_angle(ch))))
    for thr in (90.0, 110.0, 130.0):
        order = [optimal_altitude(Channel.preset(e, 2.0e9, thr))[1] for e in published]
        assert order == sorted(order, reverse=True)
    for env in published:
        rs = [optimal_altitude(Channel.preset(env, 2.0e9, t))[1] for t in (90.0, 100.0, 110.0)]
        assert rs[0] < rs[1] < rs[2]
        # a 20 dB higher threshold reaches 10× farther (the free-space law)
        assert rs[2] / rs[0] == pytest.approx(10.0, rel=1e-6)


def test_radius_rises_then_falls_with_altitude():
    hs = np.linspace(10.0, 3000.0, 300)
    radii = np.array([ground_radius(float(h), URBAN) for h in hs])
    peak = int(np.argmax(radii))
    assert 0 < peak < len(hs) - 1
    assert np.all(np.diff(radii[: peak + 1]) > 0) and np.all(np.diff(radii[peak:]) <= 0)
    assert radii[-1] == 0.0  # far too high: nobody covered


def test_custom_channel_and_bad_kind():
    ch = Channel(9.61, 0.16, 1.0, 20.0, 2.0e9, 100.0)
    assert ch == URBAN
    with pytest.raises(ValueError, match="kind"):
        path_loss_db(1.0, 1.0, ch, "median")  # type: ignore[arg-type]


# --------------------------------------------------------------- the formulas, bit for bit
# The module works in place on fresh arrays; these are its formulas written out plainly, one
# temporary per operation: the results must be the same floats (computed here, on this CPU).


def _plain_fspl(d, f):
    return 20.0 * np.log10(4.0 * math.pi * np.asarray(d, dtype=np.float64) * f / SPEED_OF_LIGHT)


def _plain_los_p(theta, a, b):
    with np.errstate(over="ignore"):
        return 1.0 / (1.0 + a * np.exp(-b * (np.asarray(theta, dtype=np.float64) - a)))


def _plain_losses(r, h, ch):
    r, h = np.asarray(r, dtype=np.float64), np.asarray(h, dtype=np.float64)
    free = _plain_fspl(np.hypot(r, h), ch.frequency_hz)
    p = _plain_los_p(np.degrees(np.arctan2(h, r)), ch.a, ch.b)
    mean = free + p * ch.eta_los_db + (1.0 - p) * ch.eta_nlos_db
    return {"mean": mean, "los": free + ch.eta_los_db, "nlos": free + ch.eta_nlos_db}, p


def _same_floats(x, y) -> bool:
    x, y = np.asarray(x), np.asarray(y)
    return x.shape == y.shape and x.dtype == y.dtype and x.tobytes() == y.tobytes()


@settings(max_examples=150, deadline=None)
@given(
    env=st.sampled_from(sorted(ENVIRONMENTS)),
    f=st.sampled_from([7e8, 2.0e9, 5.8e9]),
    seed=st.integers(0, 2**32 - 1),
    k=st.integers(1, 5),
    m=st.integers(1, 40),
)
def test_losses_are_the_plain_formulas_bit_for_bit(env, f, seed, k, m):
    ch = Channel.preset(env, f, 100.0)
    rng = np.random.default_rng(seed)
    r = rng.random((k, m)) * 3000.0  # a (K, M) block against (K, 1) altitudes, as the SINR slot
    r[0, 0] = 0.0
    h = rng.random((k, 1)) * 500.0 + 1.0
    plain, p = _plain_losses(r, h, ch)
    for kind, want in plain.items():
        assert _same_floats(path_loss_db(r, h, ch, kind), want)
    lo, nl = los_nlos_loss_db(r, h, ch)
    assert _same_floats(lo, plain["los"]) and _same_floats(nl, plain["nlos"])
    assert _same_floats(los_probability_at(r, h, ch), p)
    theta = np.degrees(np.arctan2(h, r))
    assert _same_floats(elevation_deg(r, h), theta)
    assert _same_floats(los_probability(theta, ch.a, ch.b), p)
    assert _same_floats(fspl_db(r + 1.0, f), _plain_fspl(r + 1.0, f))


def test_scalars_give_numpy_floats_and_inputs_are_left_alone():
    plain, p = _plain_losses(120.0, 80.0, URBAN)
    for kind, want in plain.items():
        got = path_loss_db(120.0, 80.0, URBAN, kind)
        assert type(got) is np.float64 and got == want
    assert type(los_probability(30.0, 9.61, 0.16)) is np.float64
    assert type(fspl_db(100.0, 2e9)) is np.float64 and type(elevation_deg(1.0, 1.0)) is np.float64
    d = np.array([10.0, 100.0])
    theta = np.array([10.0, 80.0])
    fspl_db(d, 2e9), los_probability(theta, 9.61, 0.16)
    assert d.tolist() == [10.0, 100.0] and theta.tolist() == [10.0, 80.0]


def test_a_steep_channel_overflows_to_no_line_of_sight_silently():
    # −b·(θ − a) reaches a·b = 800 > 709.78 at the horizon: exp overflows, P_LoS is its limit 0
    # (overhead, θ = 90°: exp(−100), P_LoS = 1 to float precision)
    ch = Channel(80.0, 10.0, 1.0, 20.0, 2e9, 100.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert los_probability_at(1e6, 1.0, ch) == 0.0
        assert los_probability(-80.0, ch.a, ch.b) == 0.0
        mean = path_loss_db(np.array([1e6, 0.0]), 1.0, ch)
    assert mean[0] == path_loss_db(1e6, 1.0, ch, "nlos")
    assert mean[1] == pytest.approx(path_loss_db(0.0, 1.0, ch, "los"))
