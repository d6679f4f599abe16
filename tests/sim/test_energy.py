"""UAV energy (:mod:`uavmulti.sim.energy`): the rotary-wing power by hand, the minimum-power
speed, a battery that runs out at a hand-worked slot, landed UAVs (stay only, no coverage), and
nothing changed without ``uavs.energy``."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import uavmulti
from uavmulti import load_scenario
from uavmulti.analysis.evaluation import run_episode
from uavmulti.envs.coverage import CoverageParallelEnv
from uavmulti.policies import make_policy
from uavmulti.scenario import ScenarioError
from uavmulti.sim.energy import (
    ROTARY_WING,
    EnergyModel,
    RotaryWing,
    min_power_speed,
    propulsion_power,
)

P_HOVER = 79.86 + 88.63  # 168.49 W
#: P(10 m/s) term by term: 79.86·(1 + 300/14400) + 88.63·(√(1 + 10⁴/(4·4.03⁴)) − 100/(2·4.03²))^½
#: + ½·0.6·1.225·0.05·0.503·1000 = 81.52375 + 35.26731 + 9.24263
P_10 = 81.52375 + 35.2673118 + 9.242625


def test_the_power_by_hand():
    assert propulsion_power(0.0) == pytest.approx(168.49, abs=1e-9)
    assert propulsion_power(0.0) == pytest.approx(P_HOVER, rel=1e-12)
    assert propulsion_power(10.0) == pytest.approx(P_10, rel=1e-8)
    # v = 20: 79.86·(1 + 1200/14400) = 86.515; the induced term 88.63·(√(1 + 160000/(4·263.767))
    # − 400/(2·16.2409))^½ = 88.63·(12.35512 − 12.31459)^½ = 88.63·0.20133 = 17.844; parasite
    # ½·0.6·1.225·0.05·0.503·8000 = 73.941: in total 178.30 W (fast flight costs more than hover)
    assert propulsion_power(20.0) == pytest.approx(86.515 + 17.8443 + 73.941, rel=1e-5)
    vs = np.array([0.0, 10.0, 20.0])
    assert np.allclose(propulsion_power(vs), [propulsion_power(float(v)) for v in vs], rtol=0)


def test_the_minimum_power_and_maximum_range_speeds():
    """P is least at about 10.2 m/s (126.0 W); the energy per metre P(v)/v is least at about
    18.3 m/s (the maximum-range speed, the paper's ~18 m/s)."""
    v = min_power_speed()
    assert v == pytest.approx(10.2125, abs=1e-3)
    assert propulsion_power(v) == pytest.approx(126.007, abs=1e-3)
    assert propulsion_power(v) < min(propulsion_power(v - 0.01), propulsion_power(v + 0.01))
    grid = np.linspace(5.0, 40.0, 35001)
    v_range = grid[np.argmin(propulsion_power(grid) / grid)]
    assert v_range == pytest.approx(18.30, abs=0.01)
    assert ROTARY_WING.area == 0.503 and ROTARY_WING.u_tip == 120.0


def test_the_minimum_power_speed_of_other_parameters():
    """The search reads the parameters it is given, not the defaults: with three times the
    fuselage drag (d0 = 1.8) fast flight costs more and P is least at about 7.66 m/s, with a
    slower blade tip (u_tip = 80) the blade term grows faster and at about 9.86 m/s; each matches
    a fine grid of that P."""
    grid = np.linspace(0.0, 20.0, 200001)
    for params, expected in [
        (RotaryWing(d0=1.8), 7.664),
        (RotaryWing(u_tip=80.0), 9.863),
    ]:
        v = min_power_speed(params)
        assert v == pytest.approx(expected, abs=1e-3)
        assert v == pytest.approx(grid[np.argmin(propulsion_power(grid, params))], abs=2e-4)
        p = propulsion_power(v, params)
        assert p < min(propulsion_power(v - 0.01, params), propulsion_power(v + 0.01, params))


def battery(wh: float, **extra):
    return {"uavs__energy": {"battery_wh": wh, **extra}}


def test_the_slot_energy_of_each_move():
    """100 m cells at 10 m/s: a slot is 10 s; a stay hovers 10 s, an axial move flies 100 m in
    10 s, a diagonal one 70.7 m in 7.07 s and hovers 2.93 s; a climb costs a stay."""
    cfg = load_scenario("paper/large_var_k4").replace(**battery(60)).uavs.energy
    m = EnergyModel.from_config(cfg, 100.0, 11)
    assert m.slot_s == 10.0 and m.battery_j == 60 * 3600
    assert m.per_action[0] == pytest.approx(10 * P_HOVER)
    assert m.per_action[3] == m.per_action[1] == pytest.approx(10 * P_10, rel=1e-8)
    t = 100 / math.sqrt(2) / 10
    assert m.per_action[2] == pytest.approx(t * P_10 + (10 - t) * P_HOVER, rel=1e-8)
    assert m.per_action[9] == m.per_action[10] == m.per_action[0]
    slow = EnergyModel.from_config(cfg.model_copy(update={"slot_s": 30.0}), 100.0, 9)
    assert slow.per_action[3] == pytest.approx(10 * P_10 + 20 * P_HOVER, rel=1e-8)


def test_a_battery_runs_out_at_the_hand_worked_slot():
    """1.5 Wh = 5400 J. Hovering (1684.9 J a slot): 3715.1, 2030.2, 345.3 left, slot 4 is flown
    on the reserve, landed from slot 5. Moving east (1260.34 J a slot): slots 1..5 flown
    (4139.7, 2879.3, 1619.0, 358.7, then 0), landed from slot 6; its E moves are then refused
    (it stays, penalty P) and both cover nobody."""
    env = uavmulti.parallel_env(
        "paper/large_var_k4", n_uavs=2, slots=8, action_mask=True, **battery(1.5)
    )
    env.reset(seed=0)
    left, masks, pos = [], [], []
    for _ in range(8):
        _, rewards, _, _, info = env.step({"uav_0": 0, "uav_1": 3})
        left.append(list(env.world.energy))
        masks.append([info[a]["action_mask"].tolist() for a in ("uav_0", "uav_1")])
        pos.append(env.world.pos[1])
        if len(left) >= 6:
            assert rewards["uav_1"] == env.rules.coef.out_of_area_penalty  # refused: stays
    assert left[0] == pytest.approx([5400 - 1684.9, 5400 - 10 * P_10])
    assert left[2][0] == pytest.approx(5400 - 3 * 1684.9)
    assert [e[0] > 0 for e in left] == [True, True, True, False, False, False, False, False]
    assert [e[1] > 0 for e in left] == [True, True, True, True, False, False, False, False]
    stay_only = [1] + [0] * 8
    assert [m[0] == stay_only for m in masks] == [False, False, False, True, True, True, True, True]
    assert [m[1] == stay_only for m in masks] == [False] * 4 + [True] * 4
    assert pos == [(12, 10), (14, 10), (16, 10), (18, 10), (20, 10), (20, 10), (20, 10), (20, 10)]
    assert env.rules.energy_used(env.world) == [5400.0, 5400.0]
    assert env.state()[2 * 2 + 1] == 0.0  # the mean battery fraction left


def test_a_landed_uav_covers_nobody_and_greedy_only_stays():
    """1 Wh = 3600 J: whatever it does, two slots leave 230–1079 J (a slot draws 1260–1685 J),
    so the third empties the battery and the UAV has landed from slot 4 on: it stays and covers
    nobody, though users stand right below it."""
    scn = load_scenario("paper/large_var_k4").replace(
        slots=6, users__clusters=[{"weight": 1.0, "mean": [500, 500], "std": 30}], **battery(1.0)
    )
    env = CoverageParallelEnv(scn)
    pol = make_policy("greedy")
    obs, _ = env.reset(seed=0)
    pol.reset(env, 0)
    flying, covers = [], []
    while env.agents:
        flying.append(not env.world.landed()[0])
        obs, *_ = env.step(pol.act(env, obs))
        covers.append(env.world.last_cov[0].bit_count())
    assert flying == [True, True, True, False, False, False]
    assert covers[0] > 0 and covers[3:] == [0, 0, 0]
    assert env.rules.energy_used(env.world) == [3600.0]
    traj = env.world.trajectory
    assert traj[3] == traj[4] == traj[5] == traj[6]


@given(data=st.data())
def test_greedy_and_the_planners_never_take_a_masked_action_with_batteries(data):
    wh = data.draw(st.sampled_from([0.8, 1.2, 2.0]))
    policy = data.draw(st.sampled_from(["greedy", "greedy-seq", "lookahead", "coordinated"]))
    env = uavmulti.parallel_env("multi/k4_two_uavs", slots=8, **battery(wh))
    pol = make_policy(policy)
    obs, _ = env.reset(seed=1)
    pol.reset(env, 1)
    while env.agents:
        acts = pol.act(env, obs)
        for a in env.agents:
            assert env.action_mask(a)[acts[a]] == 1, (policy, a, env.world.t)
        obs, *_ = env.step(acts)
    assert all(e >= 0.0 for e in env.world.energy)


def test_without_energy_nothing_changes():
    env = uavmulti.parallel_env("paper/large_var_k4", slots=5)
    res = run_episode(env, make_policy("greedy"), 0)
    assert env.world.energy is None and env.rules.energy is None
    assert env.world.landed() == [False] and "energy_used_j" not in res.extra
    assert env.rules.energy_used(env.world) is None
    assert env.state()[3] == 0.0  # (T − t)/T at the end
    assert load_scenario("paper/large_var_k4").uavs.energy is None


@pytest.mark.parametrize(
    ("energy", "needle"),
    [
        ({"slot_s": 5}, "uavs.energy.slot_s: 5 s is shorter than the longest move"),
        ({"battery_wh": 0}, "uavs.energy.battery_wh"),
        ({"speed_mps": -1}, "uavs.energy.speed_mps"),
        ({"model": "fixed_wing"}, "uavs.energy.model"),
        ({"battery_wh": "60"}, "uavs.energy.battery_wh: expected a number"),
        ({"capacity_wh": 60}, "uavs.energy.capacity_wh"),
    ],
)
def test_bad_energy_options_are_refused_in_one_line(energy, needle):
    with pytest.raises(ScenarioError) as err:
        load_scenario("paper/large_var_k4").replace(uavs__energy=energy)
    assert needle in str(err.value) and len(str(err.value).splitlines()) == 1


# ---------------------------------------------------------------------- charging points
#: 100 m cells at 10 m/s: an axial move draws 10·P(10) ≈ 1260.34 J, a stay 1684.9 J; 100 W of
#: charging adds 1000 J in a 10 s slot.
AXIAL = 10 * P_10


def charging_env(wh: float, points, charge_w: float = 100.0, slots: int = 8, **extra):
    return uavmulti.parallel_env(
        "paper/large_var_k4",
        slots=slots,
        **battery(wh, charging_points=points, charge_w=charge_w),
        **extra,
    )


def test_hovering_at_a_charging_point_charges_up_to_the_battery():
    """1.5 Wh = 5400 J, a charging point at the centre (the start). E, E, W, W: 5400 − 4·1260.34
    = 358.64 J, back at the centre; then each stay there adds 1000 J (1358.64, 2358.64, ...)
    instead of drawing 1684.9 J, up to the 5400 J battery; moving onto the point charges nothing."""
    env = charging_env(1.5, [[500, 500]])
    env.reset(seed=0)
    left = []
    for a in (3, 3, 7, 7, 0, 0, 0, 0):
        env.step({"uav_0": a})
        left.append(env.world.energy[0])
    assert left[3] == pytest.approx(5400 - 4 * AXIAL)
    assert left[4] == pytest.approx(5400 - 4 * AXIAL + 1000)
    assert left[7] == pytest.approx(5400 - 4 * AXIAL + 4000)
    assert env.world.energy_charged == [pytest.approx(4000.0)]
    # drawn = battery − left + charged = the four moves
    assert env.rules.energy_used(env.world)[0] == pytest.approx(4 * AXIAL)
    full = charging_env(1.5, [[500, 500]], slots=3)
    full.reset(seed=0)
    for _ in range(3):
        full.step({"uav_0": 0})
    assert full.world.energy == [5400.0] and full.world.energy_charged == [0.0]


def test_a_uav_landed_on_a_charging_point_charges_and_flies_again():
    """1 Wh = 3600 J, a charging point one cell east of the start. W, E, E: 2339.66, 1079.32,
    then the third move (onto the point) empties the battery: landed in slot 4, where its E is
    refused (penalty) and it covers nobody but charges 1000 J; from slot 5 it flies again (a
    stay there charges: 2000 J after slot 5)."""
    crowd = [{"weight": 1.0, "mean": [600, 500], "std": 10}]  # users under the point
    env = charging_env(1.0, [[600, 500]], slots=6, users__clusters=crowd)
    env.reset(seed=0)
    left, landed, infos, covers = [], [], [], []
    for a in (7, 3, 3, 3, 0, 3):
        landed.append(env.world.landed()[0])
        *_, info = env.step({"uav_0": a})
        left.append(env.world.energy[0])
        infos.append(info["uav_0"])
        covers.append(env.world.last_cov[0].bit_count())
    assert left[:3] == [pytest.approx(3600 - AXIAL), pytest.approx(3600 - 2 * AXIAL), 0.0]
    assert landed == [False, False, False, True, False, False]
    assert env.world.trajectory[4] == [(12, 10)] and env.world.trajectory[5] == [(12, 10)]
    assert infos[3]["penalty"] == env.rules.coef.out_of_area_penalty  # refused: it stays
    assert covers[2] > 0 and covers[3] == 0 and covers[4] == covers[2]  # landed: nobody
    assert left[3] == 1000.0 and left[4] == 2000.0
    assert left[5] == pytest.approx(2000.0 - AXIAL)  # slot 6 moves east: flying again
    assert env.world.first_landed == [4] and env.world.landed_slots == [1]
    # drawn: two moves, the 1079.32 J the third found, the sixth slot's move
    assert env.rules.energy_used(env.world) == [pytest.approx(3600 + AXIAL)]


def test_the_slots_a_battery_leaves_at_a_destination():
    """Hover 1684.9 J a slot, the dearest move a diagonal 1384.7 J (7.07 s at 126.03 W, 2.93 s
    at 168.49 W). 5400 J: 4 slots where it is (⌈3.205⌉); 1 slot away: arrives with 4015.3 J,
    1 + 3 = 4; 2 away: 2630.6 J, 1 + 2 = 3; 3 away: 1245.9 J, 1 + 1 = 2; 4 away: flies the arrival slot on the reserve, 1;
    5 away: lands on the way, 0."""
    cfg = load_scenario("paper/large_var_k4").replace(**battery(1.5)).uavs.energy
    m = EnergyModel.from_config(cfg, 100.0, 9)
    diag = max(m.per_action[1:])
    t = 100 / math.sqrt(2) / 10
    assert diag == m.per_action[2] == pytest.approx(t * P_10 + (10 - t) * P_HOVER)
    got = m.slots_at(5400.0, np.arange(6))
    assert got.tolist() == [4, 4, 3, 2, 1, 0]
    assert m.slots_at(np.array([[0.0], [5400.0]]), np.array([[0, 1]])).tolist() == [[0, 0], [4, 4]]


@given(left=st.floats(1.0, 20000.0), d=st.integers(0, 20))
def test_slots_at_matches_flying_it_slot_by_slot(left, d):
    """Brute force: draw d dearest moves, then hovers, counting the slots flown at the end."""
    cfg = load_scenario("paper/large_var_k4").replace(**battery(1.5)).uavs.energy
    m = EnergyModel.from_config(cfg, 100.0, 9)
    e, move, hover = left, max(m.per_action[1:]), m.per_action[0]
    for _ in range(max(d - 1, 0)):
        e = max(0.0, e - move) if e > 0 else e
    count = 0
    if e > 0 and d > 0:
        e, count = max(0.0, e - move), 1  # the arrival slot
    while e > 0 and count < 10_000:
        e, count = max(0.0, e - hover), count + 1
    assert int(m.slots_at(left, d)) == count


def test_empties_only_where_a_stay_keeps_the_uav_flying():
    """At 20 m/s a slot is 5 s: a stay draws 5·168.49 = 842.45 J, an axial move 5·178.30 =
    891.5 J, a diagonal one 3.54 s at 178.30 W + 1.46 s hovering = 877.1 J. With 850 J a stay
    keeps flying and every move empties; with 880 J only the axial ones; with 800 J everything
    empties (so nothing counts); at a charging point a stay always keeps it flying."""
    cfg = load_scenario("paper/large_var_k4").replace(**battery(1.0, speed_mps=20)).uavs.energy
    m = EnergyModel.from_config(cfg, 100.0, 9)
    assert m.per_action[0] == pytest.approx(842.45) and m.per_action[3] > m.per_action[2]
    assert [m.empties(850.0, 0, a) for a in range(9)] == [False] + [True] * 8
    assert [m.empties(880.0, 0, a) for a in range(9)] == [False] + [True, False] * 4
    assert not any(m.empties(800.0, 0, a) for a in range(9))
    assert not m.empties(850.0, 0, 3, refused=True)  # a refused move is a stay
    assert not any(m.empties(0.0, 0, a) for a in range(9))  # landed already
    cfg_c = cfg.model_copy(update={"charging_points": [[0, 0]], "charge_w": 50.0})
    mc = EnergyModel.from_config(cfg_c, 100.0, 9, charging=(7,))
    assert mc.charge_j == 250.0
    assert [mc.empties(800.0, 7, a) for a in range(9)] == [False] + [True] * 8
    assert [mc.empties(800.0, 8, a) for a in range(9)] == [False] * 9


@given(data=st.data())
def test_greedy_and_the_planners_never_fly_a_battery_empty_when_a_stay_would_not(data):
    """At 20 m/s (moves dearer than a hover), whatever the battery: no policy takes an action
    that lands its UAV while a stay would keep it flying, except in the last slot."""
    wh = data.draw(st.floats(0.5, 3.0))
    policy = data.draw(st.sampled_from(["greedy", "greedy-seq", "lookahead", "coordinated"]))
    env = uavmulti.parallel_env("multi/k4_two_uavs", slots=14, **battery(wh, speed_mps=20))
    pol = make_policy(policy)
    obs, _ = env.reset(seed=2)
    pol.reset(env, 2)
    while env.agents:
        acts = pol.act(env, obs)
        for i, a in enumerate(env.agents):
            bad = env.rules.emptying(env.world, i)
            assert bad is None or not bad[acts[a]], (policy, wh, a, env.world.t)
        obs, *_ = env.step(acts)


def _first_assignment(scn):
    """The coordinated planner's destinations and rates for the first slot of ``scn``."""
    env = CoverageParallelEnv(scn)
    env.reset(seed=0)
    pol = make_policy("coordinated")
    pol.reset(env, 0)
    planner = pol._episode(env)
    v = planner.view
    free = ~np.zeros(v.words, dtype=np.uint64)
    counts = planner._counts(free, 1)
    dest, _ = planner._destinations(counts)
    return planner._assign(np.array(v.states()), dest, counts, free, 0)


def test_the_coordinated_planner_values_destinations_by_the_battery_left():
    """Users 500 m from the start: without batteries the UAV is assigned them; with 1000 J
    (slots_at: one slot one move away, nothing beyond) no destination is worth anything."""
    scn = load_scenario("paper/large_var_k4").replace(
        slots=20, users__clusters=[{"weight": 1.0, "mean": [900, 900], "std": 20}]
    )
    targets, rates = _first_assignment(scn)
    assert targets[0] is not None and rates[0] > 0
    targets, rates = _first_assignment(scn.replace(**battery(1000 / 3600)))
    assert targets == [None] and rates.tolist() == [0.0]
    # a battery for 20 slots of hovering changes nothing here (the 20 slots bind first)
    assert (
        _first_assignment(scn.replace(**battery(20 * 1684.9 / 3600)))[0]
        == (_first_assignment(scn)[0])
    )


@pytest.mark.parametrize(
    ("energy", "needle"),
    [
        ({"charge_w": 50}, "uavs.energy.charge_w: given without charging points"),
        ({"charging_points": [[500, 500]]}, "uavs.energy.charge_w: required with"),
        ({"charging_points": [], "charge_w": 5}, "uavs.energy.charging_points: an empty list"),
        ({"charging_points": []}, "uavs.energy.charging_points: an empty list"),
        ({"charging_points": [[500, 500]], "charge_w": 5, "watts": 5}, "uavs.energy.watts"),
        ({"charging_points": [[True, 500]], "charge_w": 5}, "uavs.energy.charging_points"),
        (
            {"charging_points": [[510, 500]], "charge_w": 5},
            "charging_points[0]: [510, 500] is not a hover point",
        ),
        (
            {"charging_points": [[500, 500], [1100, 0]], "charge_w": 5},
            "charging_points[1]: [1100, 0] is not a hover point",
        ),
        (
            {"charging_points": [[500, 500], [500, 500]], "charge_w": 5},
            "charging_points[1]: repeats point 0",
        ),
        ({"charging_points": [[500, 500]], "charge_w": 0}, "uavs.energy.charge_w"),
        (
            {"charging_points": [[500, 500]], "charge_w": "5"},
            "uavs.energy.charge_w: expected a number",
        ),
        ({"charging_points": [500, 500], "charge_w": 5}, "uavs.energy.charging_points"),
        ({"charging_points": [[500, 500]] * 10_001, "charge_w": 5}, "uavs.energy.charging_points"),
    ],
)
def test_bad_charging_options_are_refused_in_one_line(energy, needle):
    with pytest.raises(ScenarioError) as err:
        load_scenario("paper/large_var_k4").replace(uavs__energy=energy)
    assert needle in str(err.value) and len(str(err.value).splitlines()) == 1


def test_a_charging_point_in_a_no_fly_zone_is_refused():
    zone = [[[300, 300], [700, 300], [700, 700], [300, 700]]]
    with pytest.raises(ScenarioError) as err:
        load_scenario("paper/large_var_k4").replace(
            area__no_fly=zone,
            uavs__start=[[0, 0]],
            uavs__energy={"charging_points": [[0, 0], [600, 600]], "charge_w": 5},
        )
    msg = str(err.value)
    assert "charging_points[1]: [600, 600] lies in a no-fly zone" in msg and "\n" not in msg
