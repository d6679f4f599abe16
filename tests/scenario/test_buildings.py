"""Buildings in scenario files (``area.buildings``, :mod:`uavmulti.scenario.buildings`): the map
file, where it is looked for, and every refusal in one line naming the file and the field."""

from __future__ import annotations

import copy
import json
import pickle
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest
import yaml
from pydantic import ValidationError

from uavmulti import load_scenario
from uavmulti.scenario import ScenarioError, bundled_scenarios
from uavmulti.scenario.buildings import (
    MAX_BUILDING_VERTICES,
    MAX_BUILDINGS,
    MAX_MAP_BYTES,
    MAX_RAY_TESTS,
    BuildingsMap,
    ray_tests,
)
from uavmulti.scenario.errors import validation_message
from uavmulti.scenario.family import build_family

USERS = {"count": 5, "clusters": [{"weight": 1.0, "mean": [500, 500], "std": 50}]}
A2G = {"model": "a2g", "environment": "urban", "max_path_loss_db": 83}
BLOCK = {"footprint": [[100, 100], [200, 100], [200, 200], [100, 200]], "height": 30}


def write_map(tmp_path: Path, buildings: Any, name: str = "city.yaml") -> Path:
    path = tmp_path / name
    data = {"buildings": json.loads(json.dumps(buildings))}
    path.write_text(yaml.safe_dump(data), encoding="utf-8")
    return path


def scenario_file(
    tmp_path: Path, file: str = "city.yaml", coverage: Any = None, **uavs: Any
) -> Path:
    data = {
        "name": "t/buildings",
        "area": {"side": 1000, "cells_per_side": 10, "buildings": {"file": file}},
        "uavs": {"altitude": 100, **uavs},
        "users": USERS,
        "coverage": A2G if coverage is None else coverage,
    }
    path = tmp_path / "scn.yaml"
    path.write_text(yaml.safe_dump(data), encoding="utf-8")
    return path


def refusal(path: Path) -> str:
    with pytest.raises(ScenarioError) as err:
        load_scenario(path)
    text = str(err.value)
    assert len(text.splitlines()) == 1 and text.startswith(str(path)), text
    return text


def test_a_map_next_to_the_scenario_is_read(tmp_path):
    write_map(tmp_path, [BLOCK, {**BLOCK, "height": 12.5}])
    scn = load_scenario(scenario_file(tmp_path))
    assert scn.los_model == "buildings" and len(scn.buildings) == 2
    assert scn.buildings.heights.tolist() == [30.0, 12.5]
    assert scn.buildings.rings[0] == ((100, 100), (200, 100), (200, 200), (100, 200))
    assert scn.los_radii is not None and scn.los_radii[0][0] > scn.radii[0]
    # a closing vertex equal to the first is dropped; overrides keep the map
    closed = {**BLOCK, "footprint": [*BLOCK["footprint"], [100, 100]]}
    write_map(tmp_path, [closed])
    again = load_scenario(scenario_file(tmp_path)).replace(n_uavs=2)
    assert again.buildings.rings[0] == scn.buildings.rings[0]


def test_a_bundled_map_by_name_and_maps_are_no_scenarios(tmp_path):
    scn = load_scenario(scenario_file(tmp_path, file="maps/downtown_1km"))
    assert len(scn.buildings) == 111 and scn.buildings.tallest <= 70
    assert not [n for n in bundled_scenarios() if n.startswith("maps/")]
    assert load_scenario("radio/buildings_k4_urban").buildings is scn.buildings  # read once


def test_without_buildings_nothing_changes():
    scn = load_scenario("radio/urban_h100")
    assert scn.area.buildings is None and scn.buildings is None and scn.los_model == "mean"
    assert scn.los_radii is None
    assert scn.model_dump()["area"]["buildings"] is None


def long_map(tmp_path: Path) -> Path:
    path = tmp_path / "city.yaml"
    path.write_text("buildings: []\n" + "#" * MAX_MAP_BYTES, encoding="utf-8")
    return path


@pytest.mark.parametrize(
    ("buildings", "needle"),
    [
        ("missing", "area.buildings.file: no such map 'city.yaml'"),
        ("huge", f"more than a buildings map may have ({MAX_MAP_BYTES} bytes)"),
        ("syntax", "area.buildings.file: "),
        ([], "buildings: List should have at least 1 item"),
        ([{**BLOCK, "height": -3}], "buildings[0].height: Input should be greater than 0"),
        ([{**BLOCK, "height": 0}], "buildings[0].height: Input should be greater than 0"),
        ([{**BLOCK, "height": 5000}], "buildings[0].height: Input should be less than or equal"),
        ([{**BLOCK, "height": True}], "buildings[0].height: expected a number"),
        ([{"footprint": [[1, 1], [2, 2]], "height": 3}], "needs at least 3 vertices, got 2"),
        (
            [{"footprint": [[1, 1], [2, 2], [1, 1]], "height": 3}],
            "buildings[0].footprint: a footprint needs at least 3 vertices",
        ),
        (
            [{"footprint": [[100, 100], [200, 200], [200, 100], [100, 200]], "height": 3}],
            "buildings[0].footprint: the polygon crosses or touches itself",
        ),
        (
            [BLOCK, {"footprint": [[900, 900], [1200, 900], [1000, 1000]], "height": 3}],
            "buildings[1].footprint[1]: [1200, 900] lies outside the area [0, 1000]²",
        ),
        (
            [{"footprint": [[1, i] for i in range(MAX_BUILDING_VERTICES + 2)], "height": 3}],
            f"buildings[0].footprint: List should have at most {MAX_BUILDING_VERTICES + 1} items",
        ),
        ([{**BLOCK, "roof": "flat"}], "buildings[0].roof: unknown field"),
        ({"footprint": []}, "buildings: Input should be a valid list"),
    ],
)
def test_each_bad_map_is_refused_in_one_line_naming_file_and_field(tmp_path, buildings, needle):
    if buildings == "huge":
        long_map(tmp_path)
    elif buildings == "syntax":
        (tmp_path / "city.yaml").write_text("buildings: [{footprint: [[1, 2]\n", encoding="utf-8")
    elif buildings != "missing":
        write_map(tmp_path, buildings)
    text = refusal(scenario_file(tmp_path))
    assert needle in text, text
    if buildings != "missing":
        assert f"area.buildings.file: {tmp_path / 'city.yaml'}" in text, text


def test_a_yaml_syntax_error_names_the_line(tmp_path):
    (tmp_path / "city.yaml").write_text("buildings: [{footprint: [[1, 2]\n", encoding="utf-8")
    text = refusal(scenario_file(tmp_path))
    assert "YAML syntax error at line" in text, text
    (tmp_path / "city.yaml").write_text("- 1\n- 2\n", encoding="utf-8")
    assert "expected a mapping with a list `buildings`, got a list" in refusal(
        scenario_file(tmp_path)
    )


def test_too_many_buildings_is_refused():
    with pytest.raises(ValidationError) as err:
        BuildingsMap.model_validate({"buildings": [BLOCK] * (MAX_BUILDINGS + 1)})
    text = validation_message(err.value, "m.yaml", BuildingsMap)
    want = f"m.yaml: buildings: List should have at most {MAX_BUILDINGS} items after validation"
    assert text.startswith(want) and len(text.splitlines()) == 1, text


@pytest.mark.parametrize(
    ("coverage", "uavs", "needle"),
    [
        ({}, {"altitude": None}, "area.buildings: only with coverage.model: a2g or sinr"),
        ({**A2G, "los": "random"}, {}, "coverage.los: random: not with area.buildings"),
        (A2G, {"altitudes": [1.0, 100.0], "altitude": 100.0}, "uavs.altitudes[0]: 1 m with area"),
        (A2G, {"start": "center"}, "uavs.start: center [500, 500] lies inside building 1"),
        (A2G, {"start": [[150, 150]]}, "uavs.start[0]: [150, 150] lies inside building 0"),
        (A2G, {"start": [[200, 200]]}, "uavs.start[0]: [200, 200] lies inside building 0"),
    ],
)
def test_each_bad_use_is_refused(tmp_path, coverage, uavs, needle):
    centre = {"footprint": [[450, 450], [550, 450], [550, 550], [450, 550]], "height": 120}
    write_map(tmp_path, [{**BLOCK, "height": 150}, centre])
    assert needle in refusal(scenario_file(tmp_path, coverage=coverage, **uavs))


def test_a_start_over_a_lower_building_is_allowed(tmp_path):
    write_map(tmp_path, [BLOCK])  # 30 m, the UAVs at 100 m
    scn = load_scenario(scenario_file(tmp_path, start=[[150, 150]]))
    assert scn.buildings is not None


def test_families_draw_no_buildings(tmp_path):
    data = {
        "name": "t/fam",
        "area": {"buildings": {"file": "maps/downtown_1km"}},
        "family": {
            "users": [5, 10],
            "uavs": 1,
            "slots": 5,
            "clusters": {"count": 1, "std": [10, 20]},
        },
    }
    with pytest.raises(ScenarioError, match="area.buildings: a family draws no buildings"):
        build_family(data, source="fam.yaml")
    fam = load_scenario("families/paper_like")
    why = fam.contains(load_scenario("radio/buildings_k4_urban"))
    assert why is not None


@pytest.mark.slow
def test_the_command_line_says_it_in_one_line(tmp_path):
    write_map(tmp_path, [{**BLOCK, "height": -1}])
    path = scenario_file(tmp_path)
    run = subprocess.run(
        [sys.executable, "-m", "uavmulti", "validate", str(path)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert run.returncode == 2 and run.stdout == ""
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("uavmulti: error: "), run.stderr
    assert "buildings[0].height" in lines[0]


def test_too_much_ray_casting_is_refused_with_the_estimate():
    scn = load_scenario("radio/buildings_k4_urban")
    tests, links, near = ray_tests(scn, scn.buildings)
    assert 1e3 < tests < MAX_RAY_TESTS and 4 <= near <= 5  # the bundled world: cheap
    moving = scn.replace(users__mobility={"model": "random_waypoint", "speed": [1.0, 3.0]})
    assert ray_tests(moving, moving.buildings)[0] == pytest.approx(68 * tests)  # T + 1 slots
    with pytest.raises(ScenarioError) as err:
        scn.replace(coverage__max_path_loss_db=100, users__count=800)
    text = str(err.value)
    assert len(text.splitlines()) == 1
    assert "area.buildings, coverage.max_path_loss_db: one episode would ray cast about" in text
    assert f"over the limit of {MAX_RAY_TESTS:.2g}" in text and "R_LoS = 1058 m" in text


def test_a_pickled_or_copied_scenario_keeps_its_buildings_and_equality():
    scn = load_scenario("radio/buildings_k4_urban")
    for other in (pickle.loads(pickle.dumps(scn)), copy.deepcopy(scn)):
        assert other == scn and other.buildings == scn.buildings and len(other.buildings) == 111
    assert scn.replace(n_uavs=2) != scn
