"""SINR coverage and rates (:mod:`uavmulti.sim.sinr`): hand-worked two-UAV worlds, the slot rule
in the env's step, the subset property against the interference-free coverage, and the rate
figures of an episode.

The hand-worked worlds use a channel without excess loss (η_LoS = η_NLoS = 0) at the frequency
f = c / (4π), where the free-space loss is ``20·log10(4π·d·f / c) = 20·log10(d)``: a 3-D distance
of 100 m is a loss of 40 dB. UAVs fly at h = 100 m and transmit 0 dBm.

- UAV A at ground (0, 0), UAV B at (300, 0).
- User 1 at (0, 0): d_A = 100 m, PL 40 dB, P_A = −40 dBm = 1e-4 mW;
  d_B = √(300² + 100²) = √100000, PL = 10·log10(1e5) = 50 dB, P_B = 1e-5 mW.
- User 2 at (300, 0): the mirror image (P_B = 1e-4, P_A = 1e-5).
- User 3 at (150, 0): d = √(150² + 100²) = √32500 to both, PL = 10·log10(32500) = 45.1188 dB,
  P = 1/32500 = 3.0769e-5 mW from each.
"""

from __future__ import annotations

import copy
import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from radio_worlds import hand_world, radio_scenario

from uavmulti.channel import SPEED_OF_LIGHT, Channel
from uavmulti.envs.coverage import CoverageParallelEnv
from uavmulti.oracle import solve_episode
from uavmulti.policies.oracle import OraclePolicy
from uavmulti.sim.sinr import (
    SinrLog,
    SinrModel,
    SlotSinr,
    associate,
    dbm_to_mw,
    interference_matrix,
    pair_loss_db,
    served_rates,
    sinr,
    slot_sinr,
)
from uavmulti.sim.step import WorldRules

F_UNIT = SPEED_OF_LIGHT / (4.0 * math.pi)  # FSPL = 20·log10(d)
CH = Channel(9.61, 0.16, 0.0, 0.0, F_UNIT, 50.0)
UAVS = np.array([[0.0, 0.0], [300.0, 0.0]])
H = np.array([100.0, 100.0])
USERS = np.array([[0.0, 0.0], [300.0, 0.0], [150.0, 0.0]])
P3 = 1.0 / 32500.0  # mW, user 3 from either UAV


def model(reuse: int = 1, noise_dbm: float = -50.0, **crit: float) -> SinrModel:
    crit = crit or {"min_sinr_db": 0.0}
    return SinrModel(
        channel=CH,
        altitudes=(100.0,),
        tx_dbm=0.0,
        noise_mw=float(dbm_to_mw(noise_dbm)),
        bandwidth_hz=1e6,
        reuse=reuse,
        min_sinr_db=crit.get("min_sinr_db"),
        min_rate_bps=crit.get("min_rate_bps"),
    )


ALL = (1 << 3) - 1  # every user in both interference-free disks


def test_dbm_to_mw() -> None:
    assert dbm_to_mw(0.0) == 1.0
    assert dbm_to_mw(30.0) == pytest.approx(1000.0, rel=1e-12)
    assert dbm_to_mw(-104.0) == pytest.approx(10**-10.4, rel=1e-12)


def test_pair_loss_is_the_free_space_loss_of_the_hand_world() -> None:
    loss = pair_loss_db(UAVS, H, USERS, CH)
    assert loss.shape == (2, 3)
    np.testing.assert_allclose(loss[:, 0], [40.0, 50.0], rtol=1e-12)
    np.testing.assert_allclose(loss[:, 1], [50.0, 40.0], rtol=1e-12)
    np.testing.assert_allclose(loss[:, 2], [10 * math.log10(32500)] * 2, rtol=1e-12)


def test_pair_loss_with_los_draws_picks_los_or_nlos_per_pair() -> None:
    ch = Channel(9.61, 0.16, 1.0, 20.0, F_UNIT, 50.0)
    # user 1: below A (θ = 90°, P_LoS ≈ 1), from B θ = atan(100/300) = 18.43° (P_LoS ≈ 0.44)
    u = np.array([0.6, 0.0, 0.999999])
    loss = pair_loss_db(UAVS, H, USERS, ch, u)
    assert loss[0, 0] == pytest.approx(40.0 + 1.0)  # LoS: 0.6 < P_LoS(90°)
    assert loss[1, 0] == pytest.approx(50.0 + 20.0)  # NLoS: 0.6 ≥ P_LoS(18.43°)
    assert loss[1, 1] == pytest.approx(40.0 + 1.0)  # u = 0: always LoS
    assert loss[0, 2] == pytest.approx(10 * math.log10(32500) + 20.0)  # u ≈ 1: NLoS


def test_sinr_one_channel_two_uavs() -> None:
    # noise −50 dBm = 1e-5 mW. User 1: SINR_A = 1e-4 / (1e-5 + 1e-5) = 5 (6.99 dB),
    # SINR_B = 1e-5 / (1e-5 + 1e-4) = 1/11. User 3: P / (1e-5 + P) = 0.7547 from both.
    rx = dbm_to_mw(0.0 - pair_loss_db(UAVS, H, USERS, CH))
    on = np.array([True, True])
    mix = interference_matrix(np.array([0, 0]), on)
    assert mix.tolist() == [[0.0, 1.0], [1.0, 0.0]]
    s = sinr(rx, mix, on, 1e-5)
    np.testing.assert_allclose(s[:, 0], [5.0, 1.0 / 11.0], rtol=1e-12)
    np.testing.assert_allclose(s[:, 1], [1.0 / 11.0, 5.0], rtol=1e-12)
    np.testing.assert_allclose(s[:, 2], [P3 / (1e-5 + P3)] * 2, rtol=1e-12)
    best, best_s = associate(s)
    assert best.tolist() == [0, 1, 0]  # user 3: a tie, the lower index
    np.testing.assert_allclose(best_s, [5.0, 5.0, 0.7547169811320755], rtol=1e-12)


def test_sinr_two_channels_and_an_inactive_uav() -> None:
    rx = dbm_to_mw(0.0 - pair_loss_db(UAVS, H, USERS, CH))
    # reuse 2: no interference, SINR = SNR: user 1 from A 1e-4 / 1e-5 = 10, user 3 P / 1e-5
    on = np.array([True, True])
    s = sinr(rx, interference_matrix(np.array([0, 1]), on), on, 1e-5)
    np.testing.assert_allclose(s[:, 0], [10.0, 1.0], rtol=1e-12)
    np.testing.assert_allclose(s[:, 2], [P3 / 1e-5] * 2, rtol=1e-12)
    # one channel, B landed: B neither interferes nor serves
    on = np.array([True, False])
    assert interference_matrix(np.array([0, 0]), on).tolist() == [[0.0, 0.0], [1.0, 0.0]]
    s = sinr(rx, interference_matrix(np.array([0, 0]), on), on, 1e-5)
    np.testing.assert_allclose(s[0], [10.0, 1.0, P3 / 1e-5], rtol=1e-12)
    assert s[1].tolist() == [0.0, 0.0, 0.0]


def test_served_rates_share_the_bandwidth_equally() -> None:
    best = np.array([0, 1, 0])
    best_s = np.array([10.0, 10.0, 3.0])
    n_k, rates = served_rates(best, best_s, np.array([True, True, True]), 2, 1e6)
    assert n_k.tolist() == [2, 1]
    # A: 1e6/2 · log2(11) = 1.7297e6 and 1e6/2 · log2(4) = 1e6; B: 1e6 · log2(11) = 3.4594e6
    np.testing.assert_allclose(rates, [1729715.8093186487, 3459431.6186372973, 1e6], rtol=1e-12)
    n_k, rates = served_rates(best, best_s, np.array([True, True, False]), 2, 1e6)
    assert n_k.tolist() == [1, 1] and rates[2] == 0.0


def test_slot_one_channel_min_sinr() -> None:
    # threshold 0 dB: users 1 (5 ≥ 1, A) and 2 (B) covered; user 3 (0.7547 < 1) not
    out = slot_sinr(model(), [ALL, ALL], UAVS, [0, 0], [True, True], USERS, None)
    assert out.cov == [0b001, 0b010]
    assert out.covered.tolist() == [True, True, False]
    # each UAV serves one user: 1e6 · log2(1 + 5) = 2.585e6; user 3 gets nothing
    np.testing.assert_allclose(out.rates, [2584962.500721156] * 2 + [0.0], rtol=1e-12)


def test_slot_two_channels_min_sinr() -> None:
    # reuse 2: user 1 SINR 10, user 3 SINR P/1e-5 = 3.0769 (4.88 dB, from A by the tie): A
    # serves users 1 and 3, each 1e6/2 · log2(1 + SINR)
    out = slot_sinr(model(reuse=2), [ALL, ALL], UAVS, [0, 0], [True, True], USERS, None)
    assert out.cov == [0b101, 0b010]
    np.testing.assert_allclose(
        out.rates, [1729715.8093186487, 3459431.6186372973, 1013740.3682110535], rtol=1e-12
    )


def test_slot_min_rate_one_pass() -> None:
    # reuse 2, min rate 1.5e6 bit/s: every user alone would reach it (1e6·log2(1 + SINR) ≥
    # 2.03e6), so A shares among users 1 and 3: 1.73e6 ≥ 1.5e6 covered, 1.01e6 < 1.5e6 not
    # (still taking its share: one pass); B's user 2 gets the whole 3.46e6
    m = model(reuse=2, min_rate_bps=1.5e6)
    out = slot_sinr(m, [ALL, ALL], UAVS, [0, 0], [True, True], USERS, None)
    assert out.cov == [0b001, 0b010]
    assert out.covered.tolist() == [True, True, False]
    np.testing.assert_allclose(out.rates[2], 1013740.3682110535, rtol=1e-12)
    # min rate 2.1e6: user 3 alone would get only 2.03e6, so it does not share; user 1 alone
    out = slot_sinr(
        model(reuse=2, min_rate_bps=2.1e6), [ALL, ALL], UAVS, [0, 0], [True] * 2, USERS, None
    )
    assert out.cov == [0b001, 0b010]
    np.testing.assert_allclose(out.rates, [3459431.6186372973] * 2 + [0.0], rtol=1e-12)


def test_slot_needs_the_interference_free_disk_of_the_serving_uav() -> None:
    # user 1 outside A's disk (a bitset without bit 0): its best UAV is A, so nobody covers it
    out = slot_sinr(model(), [0b110, ALL], UAVS, [0, 0], [True, True], USERS, None)
    assert out.cov == [0, 0b010]
    # nobody reachable: nothing to compute
    out = slot_sinr(model(), [0, 0], UAVS, [0, 0], [True, True], USERS, None)
    assert out.cov == [0, 0] and out.rates.size == 0


def test_slot_with_a_landed_uav() -> None:
    # B landed (its disk zeroed by the slot, inactive): A alone, SINR = SNR: users 1 (10) and 3
    # (3.08) covered, sharing A's bandwidth
    out = slot_sinr(model(), [ALL, 0], UAVS, [0, 0], [True, False], USERS, None)
    assert out.cov == [0b111, 0]
    assert out.rates[0] == pytest.approx(1e6 / 3 * math.log2(11.0), rel=1e-12)


def test_log_figures() -> None:
    log = SinrLog()
    assert math.isnan(log.figures()["sum_rate_bps"])
    log.add(SlotSinr([1], np.array([4.0, 0.0]), np.array([True, False])))
    log.add(SlotSinr([0], np.zeros(0), np.zeros(0, dtype=bool)))
    f = log.figures()
    assert f["sum_rate_bps"] == 2.0  # (4 + 0) / 2 slots
    assert f["outage"] == 0.5  # 1 of 2 reachable user-slots
    assert f["rate_p5_bps"] == pytest.approx(0.2)  # 5 % of the way from 0 to 4
    empty = SinrLog()
    empty.add(SlotSinr([0], np.zeros(0), np.zeros(0, dtype=bool)))
    assert empty.figures()["sum_rate_bps"] == 0.0 and math.isnan(empty.figures()["outage"])


# ----------------------------------------------------------------------------- in the env


def sinr_sections(reuse: int = 1, count: int = 2, **extra: float) -> dict:
    cov = {
        "model": "sinr",
        "environment": {"a": 9.61, "b": 0.16, "eta_los_db": 0.0, "eta_nlos_db": 0.0},
        "frequency_hz": F_UNIT,
        "tx_power_dbm": 0.0,
        "noise_dbm": -52.0,
        "bandwidth_hz": 1e6,
        "reuse": reuse,
        **(extra or {"min_sinr_db": 0.0}),
    }
    return {"coverage": cov, "uavs": {"altitude": 100, "count": count}}


def test_step_scores_by_sinr_in_the_hand_world() -> None:
    # noise −52 dBm: the interference-free disk is PL ≤ 52 dB, r ≤ 385 m (all three users, both
    # UAVs). User 1: 1e-4 / (10^-5.2 + 1e-5) = 6.13 ≥ 1; user 3: P / (10^-5.2 + P) = 0.83 < 1
    rules = WorldRules.from_scenario(radio_scenario(**sinr_sections()))
    world = hand_world(rules, USERS, [(0, 0), (6, 0)])  # half-cells of 50 m: (0, 0), (300, 0)
    assert world.coverage.nodes(world.nodes, 1) == [ALL, ALL]
    r = rules.step(world, [0, 0])  # both stay
    assert world.last_cov == [0b001, 0b010]
    assert r.tally.covered == 0b011
    f = rules.sinr_figures(world)
    assert f is not None
    assert f["sum_rate_bps"] == pytest.approx(2 * 1e6 * math.log2(1 + 6.131368201531432))
    assert f["outage"] == pytest.approx(1 / 3)
    # two channels: user 3 (P / 10^-5.2 = 4.88) joins A
    rules2 = WorldRules.from_scenario(radio_scenario(**sinr_sections(reuse=2)))
    world2 = hand_world(rules2, USERS, [(0, 0), (6, 0)])
    rules2.step(world2, [0, 0])
    assert world2.last_cov == [0b101, 0b010]


@pytest.mark.parametrize("reuse", [1, 2, 3])
def test_sinr_coverage_is_a_subset_of_the_interference_free_one(reuse: int) -> None:
    scn = radio_scenario(**sinr_sections(reuse=reuse, count=3))
    rules = WorldRules.from_scenario(scn)
    rng = np.random.default_rng(7)
    for seed in range(5):
        world = rules.reset(np.random.default_rng(seed))
        while world.t < world.slots:
            t = world.t + 1
            acts = [int(a) for a in rng.integers(0, 9, size=3)]
            q = [rules.move(p, 0, a)[0] for p, a in zip(world.nodes, acts, strict=True)]
            snr = world.coverage.nodes(q, t)
            rules.step(world, acts)
            seen = 0
            for c, s in zip(world.last_cov, snr, strict=True):
                assert c & ~s == 0  # covered by SINR ⇒ in that UAV's disk
                assert c & seen == 0  # at most one UAV per user
                seen |= c


def test_one_uav_sinr_is_the_a2g_disk() -> None:
    # no interference: SINR = SNR, so the SINR rule covers the a2g disk of the same threshold
    sinr_scn = radio_scenario(**sinr_sections(count=1))
    a2g = radio_scenario(
        coverage={**sinr_sections()["coverage"], "model": "a2g", "max_path_loss_db": 52.0}
        | {k: None for k in ("tx_power_dbm", "noise_dbm", "bandwidth_hz", "min_sinr_db")}
        | {"reuse": 1},
        uavs={"altitude": 100, "count": 1},
    )
    assert sinr_scn.radii == a2g.radii
    r1, r2 = WorldRules.from_scenario(sinr_scn), WorldRules.from_scenario(a2g)
    for seed in range(3):
        w1, w2 = r1.reset(np.random.default_rng(seed)), r2.reset(np.random.default_rng(seed))
        for a in [1, 1, 3, 5, 7, 0, 2, 4]:
            r1.step(w1, [a])
            r2.step(w2, [a])
        assert w1.curve == w2.curve and w1.tally.covered == w2.tally.covered


def test_results_have_rate_fields_only_with_sinr() -> None:
    from uavmulti.analysis.evaluation import evaluate

    res = evaluate(radio_scenario(**sinr_sections()), "greedy", episodes=2)
    pe = res["per_episode"]
    assert len(pe["sum_rate_bps"]) == 2 and all(0.0 <= o <= 1.0 for o in pe["outage"])
    assert res["scenario_model"]["sinr"]["reuse"] == 1
    plain = evaluate(radio_scenario(uavs={"count": 2}), "greedy", episodes=1)
    assert "sum_rate_bps" not in plain["per_episode"]


# ----------------------------------------------------------------------------- the oracle


def test_oracle_policy_bounds_sinr_by_the_disks() -> None:
    """The oracle plans on the interference-free disks (a relaxation) and reports its plan as
    the env scores it by SINR (uavmulti.oracle.relaxed)."""
    env = CoverageParallelEnv(radio_scenario(**sinr_sections()))
    env.reset(seed=0)
    oracle = OraclePolicy()
    oracle.reset(env, 0)
    sol = oracle.solution
    assert sol is not None and sol.method.split("/")[-1].startswith("relaxed: no interference")
    while env.agents:
        env.step(oracle.act(env, {}))  # it replays its plan, whatever it observes
    assert env.world is not None
    assert env.world.distinct_users == sol.distinct_users <= sol.upper_bound


@pytest.mark.slow
def test_oracle_bound_holds_for_every_sinr_scored_plan() -> None:
    # every joint plan of 2 UAVs over 2 slots (81² plans), scored by the env's SINR rule, covers
    # at most the oracle's (interference-free) upper bound: SINR coverage ⊆ SNR coverage
    for seed, reuse in [(0, 1), (1, 1), (2, 2)]:
        scn = radio_scenario(**sinr_sections(reuse=reuse)).replace(slots=2)
        env = CoverageParallelEnv(scn)
        env.reset(seed=seed)
        bound = solve_episode(env).upper_bound
        best = 0
        joint = list(itertools.product(range(9), repeat=2))
        for plan in itertools.product(joint, repeat=2):
            world = copy.deepcopy(env.world)
            for acts in plan:
                env.rules.step(world, list(acts))
            best = max(best, world.distinct_users)
        assert best <= bound
        assert best > 0  # the world covers someone: the check is not vacuous


# ------------------------------------------------------ the slot against the plain rule
# slot_sinr works in place and tests the disks on the bitsets; this is the rule of the module
# docstring written out plainly (one temporary per operation, numpy masks): the same bitsets
# and the same floats (computed here, on this CPU).


def _plain_slot(m, snr_cov, uav_xy, levels, active, user_xy, los_u, los_of):
    k, n = len(snr_cov), user_xy.shape[0]
    disk = np.array([[bool(c >> i & 1) for i in range(n)] for c in snr_cov]).reshape(k, n)
    idx = np.flatnonzero(disk.any(axis=0))
    if idx.size == 0:
        return [0] * k, np.zeros(0), np.zeros(0, dtype=bool)
    ch, users = m.channel, user_xy[idx]
    h = np.array([m.altitudes[lv] for lv in levels])
    r = np.hypot(uav_xy[:, 0:1] - users[:, 0], uav_xy[:, 1:2] - users[:, 1])
    free = 20.0 * np.log10(
        4.0 * math.pi * np.hypot(r, h[:, None]) * ch.frequency_hz / SPEED_OF_LIGHT
    )
    with np.errstate(over="ignore"):
        p = 1.0 / (1.0 + ch.a * np.exp(-ch.b * (np.degrees(np.arctan2(h[:, None], r)) - ch.a)))
    los = None if los_of is None else los_of(uav_xy, h, users)
    if los_u is None and los is None:
        loss = free + p * ch.eta_los_db + (1.0 - p) * ch.eta_nlos_db
    else:
        los = los_u[idx][None, :] < p if los is None else los
        loss = np.where(los, free + ch.eta_los_db, free + ch.eta_nlos_db)
    rx = np.power(10.0, (m.tx_dbm - loss) / 10.0)
    on, chans = np.array(active), np.arange(k) % m.reuse
    mix = (chans[:, None] == chans[None, :]) & ~np.eye(k, dtype=bool) & on[None, :]
    s = rx / (m.noise_mw + mix.astype(np.float64) @ rx)
    s[~on] = 0.0
    best, best_s = np.argmax(s, axis=0), s.max(axis=0)
    sharing = disk[best, idx] & (best_s >= m.gamma0)
    n_k = np.bincount(best[sharing], minlength=k)
    rates = (m.bandwidth_hz / np.maximum(n_k, 1))[best] * np.log2(1.0 + best_s) * sharing
    covered = sharing if m.min_rate_bps is None else sharing & (rates >= m.min_rate_bps)
    out = [0] * k
    for user, uav in zip(idx[covered].tolist(), best[covered].tolist(), strict=True):
        out[uav] |= 1 << user
    return out, rates, covered


@settings(max_examples=150, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    k=st.integers(1, 5),
    n=st.integers(0, 40),
    reuse=st.integers(1, 3),
    noise_dbm=st.floats(-100.0, -60.0),
    rate=st.booleans(),
    los=st.sampled_from(["mean", "draws", "buildings"]),
    p_disk=st.sampled_from([0.3, 0.9, 1.0]),
)
def test_slot_is_the_plain_rule_bit_for_bit(seed, k, n, reuse, noise_dbm, rate, los, p_disk):
    rng = np.random.default_rng(seed)
    m = SinrModel(
        channel=Channel.preset("urban", 2.0e9, 100.0),
        altitudes=(80.0, 150.0),
        tx_dbm=10.0,
        noise_mw=float(dbm_to_mw(noise_dbm)),
        bandwidth_hz=1e6,
        reuse=reuse,
        min_sinr_db=None if rate else float(rng.uniform(-5.0, 15.0)),
        min_rate_bps=float(rng.uniform(1e4, 3e6)) if rate else None,
    )
    users = rng.random((n, 2)) * 1000.0
    uav_xy = np.round(rng.random((k, 2)) * 20.0) * 50.0  # hover points: half-cells of 50 m
    levels = rng.integers(0, 2, k).tolist()
    active = (rng.random(k) < 0.8).tolist()
    # the interference-free disks: any subsets (an inactive UAV's is empty), so that the served
    # test on them matters (a user whose best SINR comes from a UAV not covering it)
    snr_cov = [sum(1 << i for i in range(n) if rng.random() < p_disk) if on else 0 for on in active]
    draws = rng.random(n) if los == "draws" else None

    def los_of(xy, h, pts):  # a line of sight per UAV and user, as buildings give it
        assert xy is uav_xy and h.tolist() == [m.altitudes[lv] for lv in levels]
        return np.floor((3.0 * xy[:, 0:1] + pts[:, 0] + h[:, None]) / 97.0) % 2 == 0

    got = slot_sinr(
        m, snr_cov, uav_xy, levels, active, users, draws, los_of if los == "buildings" else None
    )
    want = _plain_slot(
        m, snr_cov, uav_xy, levels, active, users, draws, los_of if los == "buildings" else None
    )
    assert got.cov == want[0]
    assert got.rates.tobytes() == want[1].tobytes() and got.covered.tolist() == want[2].tolist()
