"""The oracle on SINR coverage, batteries and no-fly zones (uavmulti.oracle.relaxed).

On tiny worlds the true optimum is found by exhaustive search over every joint trajectory,
played by the env's own rules; the oracle's bound must be at least that optimum, its plan's
users exactly the env's replay of its actions (so at most the optimum), and ``optimal`` only
where the plan reaches the optimum.
"""

from __future__ import annotations

import copy
import json
import math
from typing import Any

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from uavmulti.cli.app import main
from uavmulti.envs.coverage import CoverageParallelEnv
from uavmulti.lattice import N_ACTIONS
from uavmulti.oracle import build_instance, solve_episode
from uavmulti.oracle.relaxed import closed_moves, flying_slots, relaxations, replay
from uavmulti.scenario import Scenario

#: a user alone on its UAV reaches 2^(r/B) − 1 = 1 (0 dB) with r = B
SINR = {
    "model": "sinr",
    "environment": "urban",
    "frequency_hz": 2.0e9,
    "tx_power_dbm": 0,
    "noise_dbm": -90,
    "bandwidth_hz": 1.0e6,
}


def world(**kw: Any) -> Scenario:
    """The scenario of :func:`world_data`."""
    return Scenario.model_validate(world_data(**kw))


def world_data(
    n_users: int = 6,
    n_uavs: int = 2,
    slots: int = 2,
    sinr: dict[str, Any] | None = None,
    battery_wh: float | None = None,
    zones: list[list[list[float]]] | None = None,
    seed_users: list[list[float]] | None = None,
    charging: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """2×2 cells of 100 m (13 hover points), UAVs from the corner (0, 0) and the centre."""
    data: dict[str, Any] = {
        "name": "tiny-relaxed",
        "area": {"side": 200, "cells_per_side": 2},
        "uavs": {
            "count": n_uavs,
            "slots": slots,
            "start": [[0, 0], [100, 100]][:n_uavs] if n_uavs <= 2 else "center",
        },
        "users": {
            "count": n_users,
            "clusters": [
                {"weight": 0.5, "mean": m, "std": 30}
                for m in (seed_users or [[40, 170], [170, 40]])
            ],
        },
    }
    if sinr is not None:
        data["coverage"] = {**SINR, **sinr}
        data["uavs"]["altitude"] = 60
    else:
        data["uavs"]["coverage_radius"] = 60
    if battery_wh is not None:
        data["uavs"]["energy"] = {"model": "rotary_wing", "battery_wh": battery_wh, "speed_mps": 10}
        data["uavs"]["energy"].update(charging or {})
    if zones:
        data["area"]["no_fly"] = zones
    return data


def reset(scn: Scenario, seed: int = 0) -> CoverageParallelEnv:
    env = CoverageParallelEnv(scn)
    env.reset(seed=seed)
    return env


def true_optimum(env: CoverageParallelEnv) -> int:
    """The most distinct users of any joint trajectory, every 9^K joint action of every slot
    played by the env's rules (a copy of the episode; identical worlds merged per slot)."""
    assert env.world is not None
    k = env.n_uavs
    joint = [list(np.unravel_index(i, (N_ACTIONS,) * k)) for i in range(N_ACTIONS**k)]
    layer = [env.world]
    for _ in range(env.slots):
        nxt, seen = [], set()
        for w in layer:
            for acts in joint:
                w2 = copy.deepcopy(w)
                env.rules.step(w2, [int(a) for a in acts])
                key = (tuple(w2.nodes), w2.tally.covered, tuple(w2.energy or ()))
                if key not in seen:
                    seen.add(key)
                    nxt.append(w2)
        layer = nxt
    return max(w.distinct_users for w in layer)


def check(env: CoverageParallelEnv) -> tuple[int, Any]:
    """The oracle's solution against the exhaustive optimum; returns (optimum, solution)."""
    sol = solve_episode(env)
    best = true_optimum(env)
    assert sol.upper_bound >= best  # the relaxation bounds the true problem
    assert replay(env, sol.actions)[0] == sol.distinct_users  # the env's own count
    assert sol.distinct_users <= best  # a true plan: never above the optimum
    assert sol.optimal == (sol.distinct_users == sol.upper_bound)
    if sol.optimal:
        assert sol.distinct_users == best
    assert sol.method.split("/")[-1].startswith("relaxed: ")
    assert not sol.delay_optimal
    return best, sol


def legal_throughout(env: CoverageParallelEnv, plan: list[list[int]]) -> bool:
    """Every action of ``plan`` is legal (the env's action masks) when it is played."""
    world = copy.deepcopy(env.world)
    assert world is not None
    for acts in plan:
        masks = env.rules.action_masks(world)
        if not all(masks[i][a] for i, a in enumerate(acts)):
            return False
        env.rules.step(world, acts)
    return True


# ----------------------------------------------------------------------------- hand-made cases


def test_relaxations_name_what_is_relaxed() -> None:
    assert relaxations(reset(world())) == ()
    assert relaxations(reset(world(sinr={"min_sinr_db": 0}))) == ("no interference",)
    scn = world(
        sinr={"min_sinr_db": 0}, battery_wh=0.5, zones=[[[150, 150], [200, 150], [200, 200]]]
    )
    env = reset(scn)
    what = relaxations(env)
    assert what == ("no interference", f"no landing after slot {flying_slots(env)}", "zones open")


def test_a_plain_world_is_not_relaxed() -> None:
    """Without the three options the oracle runs as before: no relaxation in its method."""
    sol = solve_episode(reset(world()))
    assert "relaxed" not in sol.method


def test_flying_slots_by_hand() -> None:
    """0.5 Wh = 1800 J; the cheapest slot (an axial move, 100 m at 10 m/s in a 10 s slot) draws
    1260.3 J: a UAV can fly slot 2 (1800 − 1260.3 > 0 left) but never slot 3."""
    env = reset(world(battery_wh=0.5, slots=5))
    assert min(env.rules.energy.per_action) == pytest.approx(1260.3, abs=0.1)
    assert flying_slots(env) == 2
    assert flying_slots(reset(world(battery_wh=50, slots=5))) == 5  # capped at T
    assert flying_slots(reset(world(slots=4))) == 4  # no batteries


@settings(max_examples=60, deadline=None)
@given(battery_wh=st.floats(0.05, 3.0), action=st.integers(0, N_ACTIONS - 1))
def test_no_uav_flies_past_flying_slots(battery_wh: float, action: int) -> None:
    """Brute force over one action repeated (the cheapest one flies longest): a UAV covers
    nobody after slot flying_slots, and the cheapest action reaches it."""
    env = reset(world(battery_wh=battery_wh, slots=20, n_uavs=1))
    model = env.rules.energy
    assert model is not None
    s = flying_slots(env)

    def flown(a: int) -> int:
        left, n = [model.battery_j], 0
        while left[0] > 0.0 and n < 20:
            left = model.draw(left, [a], [False])
            n += 1
        return n

    assert flown(action) <= s
    cheapest = int(np.argmin(model.per_action))
    assert flown(cheapest) == s


def test_closed_moves_are_the_envs_refusals() -> None:
    """Every state and action: the zones' instance moves exactly as the env does."""
    zones = [[[110, 100], [200, 100], [200, 200], [110, 200]]]
    env = reset(world(zones=zones))
    inst = build_instance(env)
    succ = closed_moves(env, inst)
    lat = env.lattice
    node_of = [lat.node(int(x), int(y)) for x, y in inst.points]
    state_of = {n: s for s, n in enumerate(node_of)}
    blocked = set(env.rules.no_fly)
    assert blocked  # the zone closes some hover points
    for s, node in enumerate(node_of):
        if node in blocked:
            continue  # a UAV is never there
        for a in range(N_ACTIONS):
            q, _, _ = env.rules.move(node, 0, a)
            assert succ[s, a] == state_of[q]


#: two UAVs over two groups of users 100 m apart, one slot, a 70 m interference-free disk
CLOSE = {"slots": 1, "n_users": 8, "seed_users": [[50, 100], [150, 100]]}


def test_interference_by_brute_force() -> None:
    """With one shared channel the neighbour's interference costs users (the true optimum is
    below the disks' bound); with a channel each the SINR is the SNR and the relaxed plan is
    proved optimal."""
    shared = reset(world(sinr={"min_sinr_db": 0, "reuse": 1, "noise_dbm": -80}, **CLOSE))
    best1, sol1 = check(shared)
    own = reset(world(sinr={"min_sinr_db": 0, "reuse": 2, "noise_dbm": -80}, **CLOSE))
    best2, sol2 = check(own)
    assert best1 < best2 == sol2.upper_bound == sol2.distinct_users
    assert sol2.optimal and not sol1.optimal
    assert sol1.method.endswith("relaxed: no interference (trivial)")


def test_rate_threshold_by_brute_force() -> None:
    """A 1 Mbit/s threshold on 1 MHz: users sharing a UAV rarely reach it; the bound (the
    disks) stays above the true optimum."""
    for reuse in (1, 2):
        env = reset(world(sinr={"min_rate_bps": 1.0e6, "reuse": reuse, "noise_dbm": -80}, **CLOSE))
        best, sol = check(env)
        assert best < sol.upper_bound


def test_energy_by_brute_force() -> None:
    """Batteries that land both UAVs after slot 2 of 3."""
    env = reset(world(battery_wh=0.5, slots=3, n_uavs=1))
    best, sol = check(env)
    assert "no landing after slot 2" in sol.method
    assert sol.optimal  # the cut episode's optimum is reached by a plan that flies it
    flying = reset(world(slots=3, n_uavs=1))
    assert best < true_optimum(flying)  # the landing costs users


def test_charging_points_are_not_cut_and_the_bound_holds() -> None:
    """A charging point at the start: a UAV may fly past the slot one battery lasts, so the
    relaxation keeps all T slots, and its bound still holds against brute force."""
    charging = {"charging_points": [[0, 0]], "charge_w": 200}
    env = reset(world(battery_wh=0.5, slots=4, n_uavs=1, charging=charging))
    assert flying_slots(reset(world(battery_wh=0.5, slots=4, n_uavs=1))) == 2
    assert flying_slots(env) == 4
    best, sol = check(env)
    assert "no landing after slot 4" in sol.method


def test_zones_by_brute_force_and_the_plan_never_tries_a_zone() -> None:
    zones = [[[60, 120], [200, 120], [200, 200], [60, 200]]]
    env = reset(world(zones=zones, slots=2, seed_users=[[150, 170], [170, 40]]))
    best, sol = check(env)
    assert legal_throughout(env, sol.actions)


def test_the_oracle_policy_and_gap_run_on_a_relaxed_world(tmp_path) -> None:
    """``evaluate --gap`` on an SINR world with zones and batteries: one line of results per
    episode, the bound labelled by its relaxation, the oracle's users those of its plan."""
    data = world_data(
        sinr={"min_sinr_db": 0},
        battery_wh=0.5,
        slots=3,
        zones=[[[150, 150], [200, 150], [200, 200], [150, 200]]],
    )
    path = tmp_path / "w.yaml"
    path.write_text(yaml.safe_dump(data), encoding="utf-8")
    out = tmp_path / "r.json"
    rc = main(
        ["evaluate", str(path), "--policy", "greedy", "--episodes", "2", "--gap", "--out", str(out)]
    )
    assert rc in (0, None)
    res = json.loads(out.read_text())
    pe = res["per_episode"]
    assert all(m.startswith("relaxed: no interference") for m in pe["bound_method"])
    assert all(
        b >= o for b, o in zip(pe["oracle_upper_bound"], pe["oracle_distinct_users"], strict=True)
    )
    assert all(o >= 0 for o in pe["oracle_distinct_users"])


# ----------------------------------------------------------------------------- random tiny worlds

#: 90 m squares off both starts, (0, 0) and (100, 100): north-east, south-east, north-west
ZONES = [
    [[110, 110], [200, 110], [200, 200], [110, 200]],
    [[110, 0], [200, 0], [200, 90], [110, 90]],
    [[0, 110], [90, 110], [90, 200], [0, 200]],
]
option = st.sampled_from(["sinr", "rate", "energy", "zones", "sinr+energy", "rate+zones"])


@pytest.mark.slow
@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    what=option,
    n_uavs=st.integers(1, 2),
    seed=st.integers(0, 10_000),
    noise=st.sampled_from([-90, -85, -80]),
    reuse=st.integers(1, 2),
    battery=st.floats(0.3, 1.2),
    zone=st.integers(0, len(ZONES) - 1),
    users=st.lists(st.tuples(st.integers(0, 200), st.integers(0, 200)), min_size=2, max_size=2),
)
def test_bound_and_plan_on_random_tiny_worlds(
    what: str,
    n_uavs: int,
    seed: int,
    noise: int,
    reuse: int,
    battery: float,
    zone: int,
    users: list[tuple[int, int]],
) -> None:
    slots = 1 if n_uavs == 2 else 3
    sinr = None
    if "sinr" in what or "rate" in what:
        crit = {"min_sinr_db": 0} if "sinr" in what else {"min_rate_bps": 5.0e5}
        sinr = {**crit, "noise_dbm": noise, "reuse": min(reuse, n_uavs)}
    zones = [ZONES[zone]] if "zones" in what else None
    scn = world(
        n_users=6,
        n_uavs=n_uavs,
        slots=slots,
        sinr=sinr,
        battery_wh=battery if "energy" in what else None,
        zones=zones,
        seed_users=[list(map(float, u)) for u in users],
    )
    env = reset(scn, seed)
    best, sol = check(env)
    assert legal_throughout(env, sol.actions)
    assert math.isnan(sol.avg_delay) == (sol.distinct_users == 0)
