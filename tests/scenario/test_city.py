"""The city worlds (``city/``) and ``families/city``, a family that draws its lattice."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from uavmulti import bundled_scenarios, load_scenario
from uavmulti.analysis.evaluation import run_episode
from uavmulti.envs.coverage import CoverageParallelEnv
from uavmulti.lattice import Lattice
from uavmulti.policies import make_policy
from uavmulti.scenario import ScenarioError
from uavmulti.scenario.family import build_family

CITY = [n for n in bundled_scenarios() if n.startswith("city/")]


def test_the_city_worlds_span_the_sizes() -> None:
    scns = [load_scenario(n) for n in CITY]
    assert len(scns) >= 4
    for s in scns:
        assert 3000 <= s.area.side <= 6000 and s.area.cell == 100, s.name
        assert 800 <= s.users.count <= 3000 and 8 <= s.uavs.count <= 32, s.name
        assert 40 <= s.uavs.slots <= 120, s.name
    starts = {s.name: s.uavs.start for s in scns}
    assert "center" in starts.values() and "random" in starts.values()
    corners = starts["city/corners_4km_k8"]
    assert isinstance(corners, list) and sorted({tuple(p) for p in corners}) == [
        (0, 0),
        (0, 4000),
        (4000, 0),
        (4000, 4000),
    ]
    assert all(corners.count(p) == 2 for p in corners)  # two per corner
    assert any(any(c.velocity for c in s.users.clusters) for s in scns)  # moving clusters
    a2g = [s.name for s in scns if s.coverage.model == "a2g"]
    assert a2g == ["city/a2g_3km_k12", "city/buildings_3km_k12"]
    assert [s.name for s in scns if s.buildings is not None] == ["city/buildings_3km_k12"]


def test_families_city_ranges() -> None:
    fam = load_scenario("families/city")
    f = fam.family
    assert f.cells_per_side is not None
    assert (f.cells_per_side.low, f.cells_per_side.high, fam.area.cell) == (20, 60, 100)
    assert (f.users.low, f.users.high, f.uavs.low, f.uavs.high) == (300, 3000, 4, 32)
    assert (f.slots.low, f.slots.high, f.clusters.count.low, f.clusters.count.high) == (
        40,
        150,
        4,
        40,
    )
    assert f.mobility.p_moving == 0.3 and f.start.probabilities == (0.4, 0.3, 0.3)
    assert "20–60 cells a side of 100 m (2000–6000 m)" in fam.summary()


def test_draws_vary_the_area_and_keep_the_cell() -> None:
    fam = load_scenario("families/city")
    sides = set()
    for seed in range(12):
        scn = fam.draw(seed)
        assert scn.area.cell == 100 and 2000 <= scn.area.side <= 6000
        assert fam.contains(scn) is None
        for c in scn.users.clusters:
            assert 0 <= min(c.mean) and max(c.mean) <= scn.area.side
        if isinstance(scn.uavs.start, list):  # corners of the drawn area
            assert all(p[0] in (0, scn.area.side) for p in scn.uavs.start)
        sides.add(scn.area.side)
    assert len(sides) > 3


def test_city_worlds_lie_inside_the_family_the_a2g_one_does_not() -> None:
    fam = load_scenario("families/city")
    for name in CITY:
        why = fam.contains(load_scenario(name))
        if name in ("city/a2g_3km_k12", "city/buildings_3km_k12"):
            assert why is not None and why.startswith("coverage.model")
        elif name == "city/no_fly_5km_k8":  # a family draws no zones
            assert why is not None and why.startswith("area.no_fly")
        else:
            assert why is None, (name, why)
    paper = fam.contains(load_scenario("paper/large_var_k4"))
    assert paper == "area.cells_per_side: 10 is outside 20–60 (family.cells_per_side)"


def _family(**changes: Any) -> Any:
    data: dict[str, Any] = {
        "name": "test/small_city",
        "area": {"side": 2000, "cells_per_side": 20},
        "family": {
            "cells_per_side": [8, 20],
            "clusters": {"count": [2, 5], "std": [20, 80]},
            "mobility": {"p_moving": 0.5, "speed": [1, 3]},
            "users": [50, 150],
            "uavs": [2, 4],
            "slots": [10, 20],
            "start": {"center": 0.3, "corners": 0.4, "random": 0.3},
        },
    }
    for key, value in changes.items():
        section, field = key.split("__")
        data.setdefault(section, {})[field] = value
    return build_family(data, "test.yaml")


@pytest.mark.parametrize(
    "changes, msg",
    [
        (
            {"family__cells_per_side": [8, 30]},
            "family.cells_per_side: at most area.cells_per_side (20, the largest area)",
        ),
        ({"observation__mode": "demand"}, "observation.mode: 'demand' has a shape that depends"),
        ({"observation__mode": "map"}, "observation.mode: 'map' has a shape that depends"),
        ({"family__cells_per_side": [0, 20]}, "family.cells_per_side"),
    ],
)
def test_bad_lattice_draws_are_refused_in_one_line(changes: dict[str, Any], msg: str) -> None:
    with pytest.raises(ScenarioError) as exc:
        _family(**changes)
    text = str(exc.value)
    assert text.startswith("test.yaml") and msg in text and "\n" not in text


def test_a_family_episode_is_the_episode_of_its_draw_on_the_drawn_lattice() -> None:
    fam = _family()
    env = CoverageParallelEnv(fam)
    state_shape, obs_space = env.state_space.shape, env.observation_space("uav_0")
    cells = set()
    for seed in range(5):
        got = run_episode(env, make_policy("coordinated"), seed)
        alone = CoverageParallelEnv(fam.draw(seed))
        want = run_episode(alone, make_policy("coordinated"), seed)
        assert (
            env.lattice == alone.lattice and env.lattice.cells == fam.draw(seed).area.cells_per_side
        )
        assert got.trajectory == want.trajectory and got.coverage_curve == want.coverage_curve
        state = env.state()
        assert state.shape == state_shape and env.state_space.contains(state)
        obs, _ = env.reset(seed=seed)
        assert all(obs_space.contains(o) for o in obs.values())
        env.step(dict.fromkeys(env.agents, 0))
        # the visited flags sit at the same hover points of the largest lattice
        k = len(env.possible_agents)
        flags = np.flatnonzero(env.state()[2 * k + 2 :])
        points = [tuple(p) for p in Lattice(2000, 20).points().tolist()]
        want = sorted({points.index(tuple(p)) for p in env.world.pos})  # type: ignore[union-attr]
        assert flags.tolist() == want
        cells.add(env.lattice.cells)
    assert len(cells) > 1


def test_families_without_a_drawn_lattice_draw_as_before() -> None:
    mixed = load_scenario("families/mixed")
    assert mixed.family.cells_per_side is None
    assert mixed.area_of(mixed.area.cells_per_side) is mixed.area
    assert mixed.draw(5).area == mixed.area
