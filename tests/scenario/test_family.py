"""Scenario families: loading, strict validation, seeded draws in range, membership, overrides."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from uavmulti.scenario import (
    Scenario,
    ScenarioError,
    ScenarioFamily,
    bundled_families,
    bundled_scenarios,
    family_rng,
    load_scenario,
)

MIXED = "families/mixed"


def _family(name: str = MIXED) -> ScenarioFamily:
    fam = load_scenario(name)
    assert isinstance(fam, ScenarioFamily)
    return fam


def _write(tmp_path: Path, data: dict[str, Any]) -> Path:
    path = tmp_path / "fam.yaml"
    path.write_text(yaml.safe_dump(data), encoding="utf-8")
    return path


def _base() -> dict[str, Any]:
    return {
        "name": "test/fam",
        "family": {
            "clusters": {"count": [1, 8], "std": {"log_uniform": [3, 120]}},
            "mobility": {"p_moving": 0.3, "speed": [0, 2]},
            "users": [50, 150],
            "uavs": [1, 4],
            "slots": [20, 67],
            "start": {"center": 0.5, "corners": 0.2, "random": 0.3},
        },
        "observation": {"mode": "demand"},
    }


def test_bundled_families_load_and_are_not_listed_as_scenarios() -> None:
    names = bundled_families()
    assert {MIXED, "families/paper_like", "families/wide", "families/teams"} <= set(names)
    assert not set(names) & set(bundled_scenarios())
    for name in names:
        fam = _family(name)
        lattice = (60, 6000) if name == "families/city" else (10, 1000)  # city: the largest
        assert fam.name == name and (fam.area.cells_per_side, fam.area.side) == lattice
        line = fam.summary()
        assert "\n" not in line and line.startswith(f"{name}: a scenario family:")


def test_mixed_covers_what_the_generalist_needs() -> None:
    f = _family().family
    assert (f.clusters.count.low, f.clusters.count.high) == (1, 8)
    assert f.clusters.weights == "dirichlet" and f.clusters.concentration == 1.0
    std = f.clusters.std
    # both readings of the paper's widths, and an exactly-literal zero width
    for sigma in (0.0, math.sqrt(10), 10.0, 100.0, 120.0):
        assert std.why_not(sigma) is None, sigma
    assert std.why_not(121.0) is not None
    assert (
        f.mobility.p_moving > 0 and f.mobility.speed.high == 2 and f.mobility.direction == "uniform"
    )
    assert (f.users.low, f.users.high, f.uavs.low, f.uavs.high) == (50, 150, 1, 4)
    assert (f.slots.low, f.slots.high) == (20, 67)
    assert all(p > 0 for p in f.start.probabilities)


def test_every_bundled_scenario_lies_inside_mixed() -> None:
    fam = _family()
    for name in bundled_scenarios():
        scn = load_scenario(name)
        if name.startswith("radio/") or name in ("city/a2g_3km_k12", "city/buildings_3km_k12"):
            # the channel, capacity or mobility models: no family's
            why = fam.contains(scn)
            assert why is not None and why.startswith(("coverage.", "uavs.", "users.mobility"))
            continue
        if name.startswith("city/"):  # kilometres of 100 m cells (families/city holds them)
            assert fam.contains(scn).startswith("area."), name  # type: ignore[union-attr]
            continue
        assert fam.contains(scn) is None, name


def test_same_seed_same_scenario_other_seed_other_scenario() -> None:
    fam = _family()
    a, b = fam.draw(7), fam.draw(7)
    assert a == b and a.name == f"{MIXED}#7"
    others = [fam.draw(s).model_dump(exclude={"name"}) for s in range(8, 16)]
    assert all(o != a.model_dump(exclude={"name"}) for o in others)
    # the documented generator: SeedSequence([seed, FAMILY_STREAM]), not the users' default_rng(seed)
    assert fam.draw(family_rng(7), name=a.name) == a
    assert fam.draw(np.random.default_rng(7), name=a.name) != a


def test_a_draw_is_an_ordinary_validated_scenario() -> None:
    fam = _family()
    scn = fam.draw(3)
    assert isinstance(scn, Scenario)
    again = Scenario.model_validate(scn.model_dump())
    assert again == scn and fam.contains(scn) is None


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), name=st.sampled_from(sorted(bundled_families())))
def test_every_draw_lies_in_the_family_ranges(seed: int, name: str) -> None:
    fam = _family(name)
    f = fam.family
    scn = fam.draw(seed)
    assert fam.contains(scn) is None
    k = len(scn.users.clusters)
    assert f.clusters.count.low <= k <= f.clusters.count.high
    assert f.users.low <= scn.users.count <= f.users.high
    assert f.uavs.low <= scn.uavs.count <= f.uavs.high
    assert f.slots.low <= scn.uavs.slots <= f.slots.high
    assert math.isclose(math.fsum(c.weight for c in scn.users.clusters), 1.0, abs_tol=1e-9)
    (x0, x1), (y0, y1) = fam.mean_box_in(scn.area.side)
    for c in scn.users.clusters:
        assert c.weight >= 0
        assert x0 <= c.mean[0] <= x1 and y0 <= c.mean[1] <= y1
        sx, sy = c.sigma
        assert sx == sy and f.clusters.std.low <= sx <= f.clusters.std.high
        if c.velocity is not None:
            assert math.hypot(*c.velocity) <= f.mobility.speed.high * (1 + 1e-12)
    cells = f.cells_per_side  # a drawn lattice keeps the family's cell side
    assert cells is None or cells.low <= scn.area.cells_per_side <= cells.high
    assert scn.area == fam.area_of(scn.area.cells_per_side) and scn.reward == fam.reward
    assert scn.area.cell == fam.area.cell
    assert scn.observation == fam.observation
    if isinstance(scn.uavs.start, list):  # corners: UAV i at corner (c + i) mod 4
        L = scn.area.side
        corners = [(0.0, 0.0), (L, 0.0), (L, L), (0.0, L)]
        c0 = corners.index(tuple(scn.uavs.start[0]))
        assert [tuple(p) for p in scn.uavs.start] == [
            corners[(c0 + i) % 4] for i in range(scn.uavs.count)
        ]


def test_draws_cover_the_ranges() -> None:
    """Over many seeds every kind of draw happens (so the range test above means something)."""
    fam = _family()
    scns = [fam.draw(s) for s in range(400)]
    assert {len(s.users.clusters) for s in scns} == set(range(1, 9))
    assert {s.uavs.count for s in scns} == {1, 2, 3, 4}
    starts = {s.uavs.start if isinstance(s.uavs.start, str) else "corners" for s in scns}
    assert starts == {"center", "corners", "random"}
    clusters = [c for s in scns for c in s.users.clusters]
    moving = [c for c in clusters if c.velocity is not None]
    assert 0.2 < len(moving) / len(clusters) < 0.4
    assert any(c.std == 0 for c in clusters) and max(c.std for c in clusters) > 100
    assert min(s.users.count for s in scns) < 60 and max(s.users.count for s in scns) > 140
    assert any(
        max(c.weight for c in s.users.clusters) > 0.6 for s in scns if len(s.users.clusters) > 3
    )


@pytest.mark.parametrize(
    ("edit", "field"),
    [
        (lambda d: d["family"].update(users=[150, 50]), "family.users"),
        (lambda d: d["family"]["clusters"].update(std=[-3, 10]), "family.clusters.std: σ"),
        (
            lambda d: d["family"]["clusters"].update(std={"log_uniform": [0, 10]}),
            "family.clusters.std",
        ),
        (lambda d: d["family"]["clusters"].update(count=0), "family.clusters.count"),
        (lambda d: d["family"]["clusters"].update(count=[1, 5000]), "family.clusters.count"),
        (lambda d: d["family"].update(colour="red"), "family.colour"),
        (lambda d: d["family"]["clusters"].update(sigma=3), "family.clusters.sigma"),
        (
            lambda d: d["family"]["mobility"].update(speed=[0, float("inf")]),
            "family.mobility.speed",
        ),
        (lambda d: d["family"]["mobility"].update(p_moving=1.5), "family.mobility.p_moving"),
        (lambda d: d["family"]["mobility"].update(speed=[-1, 2]), "family.mobility.speed"),
        (lambda d: d["family"].update(start={"center": 0.5}), "family.start"),
        (lambda d: d["family"].update(slots=True), "family.slots: expected a number"),
        (
            lambda d: d["family"]["clusters"].update(mean=[[0, 1200], [0, 1000]]),
            "family.clusters.mean",
        ),
        (
            lambda d: d["family"]["clusters"].update(mean=[[500, 100], [0, 1000]]),
            "family.clusters.mean",
        ),
        (lambda d: d["family"].update(users=[50, 10**9]), "family.users"),
        (lambda d: d.update(observation={"mode": "team"}), "observation.mode"),
        (
            lambda d: d.update(observation={"mode": "map", "hotspot_prior": True}),
            "observation.hotspot_prior",
        ),
        (lambda d: d["family"].update(uavs={"choice": []}), "family.uavs.choice"),
    ],
)
def test_bad_families_get_one_line_errors_naming_the_field(
    tmp_path: Path, edit: Any, field: str
) -> None:
    data = _base()
    edit(data)
    path = _write(tmp_path, data)
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    msg = str(info.value)
    assert "\n" not in msg and msg.startswith(f"{path}: {field}"), msg


def test_memory_is_checked_on_the_largest_draw(tmp_path: Path) -> None:
    data = _base()
    data["family"]["users"] = [50, 10**9]
    with pytest.raises(ScenarioError, match=r"family\.users.*largest draw: 1000000000 users"):
        load_scenario(_write(tmp_path, data))
    data["family"]["users"] = [50, 150]
    data["family"]["uavs"] = 3
    data["observation"] = {"mode": "team"}  # a fixed team: the team observation is fine
    fam = load_scenario(_write(tmp_path, data))
    assert isinstance(fam, ScenarioFamily) and fam.max_uavs == 3


def test_a_family_with_no_mass_inside_the_area_is_refused(tmp_path: Path) -> None:
    data = _base()
    data["area"] = {"side": 100, "cells_per_side": 2}
    data["family"]["clusters"]["mean"] = [[0, 100], [0, 100]]
    data["family"]["clusters"]["std"] = [1, 10**6]
    with pytest.raises(ScenarioError, match=r"family\.clusters.*mass inside"):
        load_scenario(_write(tmp_path, data))


def test_shorthands_and_the_dump_round_trip(tmp_path: Path) -> None:
    data = _base()
    data["family"]["users"] = {"choice": [60, 90]}
    data["family"]["start"] = "corners"
    data["family"]["mobility"]["direction"] = [0, 1]
    fam = load_scenario(_write(tmp_path, data))
    assert isinstance(fam, ScenarioFamily)
    again = ScenarioFamily.model_validate(fam.model_dump(mode="json"))
    assert again == fam
    assert {fam.draw(s).users.count for s in range(40)} == {60, 90}
    assert all(isinstance(fam.draw(s).uavs.start, list) for s in range(5))


def test_membership_names_what_is_outside() -> None:
    fam = _family("families/paper_like")
    base = load_scenario("paper/large_var_k4")
    assert fam.contains(base) is None
    assert fam.contains(load_scenario("paper/small_var_k8")) is None  # σ = √10 m
    assert fam.contains(load_scenario("paper/mobile_k4")) is None
    cases = {
        "area.cells_per_side": base.replace(area__cells_per_side=12),
        "uavs.count": base.replace(n_uavs=2),
        "uavs.slots": base.replace(slots=20),
        "users.count": base.replace(n_users=50),
        "users.clusters[0] (σ)": load_scenario("paper_wide/large_var_k4"),
        "uavs.coverage_radius": base.replace(coverage_radius=80.0),
        "uavs.start": base.replace(start="random"),
        "users.clusters[0].weight": base.replace(
            users__clusters=[
                {"weight": 0.7, "mean": [100, 100], "std": 5},
                *[{"weight": 0.1, "mean": [500, 500], "std": 5}] * 3,
            ]
        ),
        "users.clusters:": base.replace(
            users__clusters=[{"weight": 1 / 9, "mean": [500, 500], "std": 5}] * 9
        ),
    }
    for field, scn in cases.items():
        why = fam.contains(scn)
        assert why is not None and why.startswith(field) and "\n" not in why, (field, why)
    assert "9 is outside 4–8" in (fam.contains(cases["users.clusters:"]) or "")


def test_membership_of_motion_and_starts() -> None:
    base = load_scenario("paper/mobile_k4")
    wide = _family("families/wide")  # stationary clusters only
    moving = base.replace(users__clusters=[{"weight": 1.0, "mean": [500, 500], "std": 80}])
    assert (wide.contains(moving) or "").startswith("users.clusters[0]: moves at 1 m/slot")
    mixed = _family()
    assert (
        mixed.contains(base.replace(users__mobility={"speed": 3.0, "direction": 0.0})) is not None
    )
    jitter = base.replace(users__mobility={"speed": 1.0, "direction": 0.0, "jitter_std": 0.5})
    assert (mixed.contains(jitter) or "").startswith("users.mobility.jitter_std")
    teams = _family("families/teams").replace(start={"center": 0.5, "corners": 0.5})
    team = load_scenario("multi/k8_four_uavs")  # quadrant centres
    assert (teams.contains(team) or "").startswith("uavs.start:")
    corners = team.replace(start=[(1000, 1000), (0, 1000), (0, 0), (1000, 0)])
    assert teams.contains(corners) is None
    assert mixed.contains(team) is None  # random starts can give any start


def test_overrides_apply_to_the_family() -> None:
    fam = _family()
    one = fam.replace(n_uavs=2, slots=[20, 30], obs="paper", reward_mode="team")
    assert (one.family.uavs.low, one.family.uavs.high) == (2, 2)
    assert (one.family.slots.low, one.family.slots.high) == (20, 30)
    assert one.observation.mode == "paper" and one.reward.mode == "team"
    assert fam.replace(family__clusters__count=3).family.clusters.count.high == 3
    with pytest.raises(
        ScenarioError, match=r"mixed\.yaml with overrides colour=1: override 'colour'"
    ):
        fam.replace(colour=1)
    with pytest.raises(ScenarioError, match=r"with overrides n_users=\[9, 1\]: family\.users"):
        fam.replace(n_users=[9, 1])
    with pytest.raises(ScenarioError, match="observation.mode: 'team'"):
        fam.replace(obs="team")
    assert fam.replace(obs="team", n_uavs=2).observation.mode == "team"


def test_largest_draw_bounds_the_env_spaces() -> None:
    fam = _family()
    big = fam.largest()
    assert big.name == MIXED and big.uavs.count == 4 and big.users.count == 150
    assert big.uavs.slots == 67 and big.users.moving
