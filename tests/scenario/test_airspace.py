"""No-fly zones in scenario files (``area.no_fly``, :mod:`uavmulti.scenario.airspace`): the
one-line refusals, the boundary rule, point-in-polygon against brute force, families, and the
scenario without zones unchanged."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from hypothesis import given
from hypothesis import strategies as st

from uavmulti import load_scenario
from uavmulti.lattice import Lattice, node_id
from uavmulti.scenario import ScenarioError
from uavmulti.scenario.airspace import MAX_VERTICES, MAX_ZONES, inside_zones, rings
from uavmulti.scenario.family import build_family

USERS = {"count": 5, "clusters": [{"weight": 1.0, "mean": [500, 500], "std": 50}]}


def scenario_file(tmp_path: Path, no_fly: Any, **uavs: Any) -> Path:
    no_fly = json.loads(json.dumps(no_fly))  # no shared lists (YAML aliases are refused)
    data = {
        "name": "t/zones",
        "area": {"side": 1000, "cells_per_side": 10, "no_fly": no_fly},
        "uavs": {"start": [[100, 100]], **uavs},
        "users": USERS,
    }
    path = tmp_path / "zones.yaml"
    path.write_text(yaml.safe_dump(data), encoding="utf-8")
    return path


def refusal(tmp_path: Path, no_fly: Any, **uavs: Any) -> str:
    path = scenario_file(tmp_path, no_fly, **uavs)
    with pytest.raises(ScenarioError) as err:
        load_scenario(path)
    text = str(err.value)
    assert len(text.splitlines()) == 1 and text.startswith(str(path)), text
    return text


SQUARE = [[400, 400], [600, 400], [600, 600], [400, 600]]


@pytest.mark.parametrize(
    ("no_fly", "uavs", "needle"),
    [
        ([[[400, 400], [600, 600]]], {}, "area.no_fly[0]: a zone needs at least 3 vertices, got 2"),
        ([SQUARE, [[1, 1], [2, 2], [1, 1]]], {}, "area.no_fly[1]: a zone needs at least 3"),
        (
            [[[400, 400], [1200, 400], [600, 600]]],
            {},
            "area.no_fly[0][1]: [1200, 400] lies outside",
        ),
        ([[[-1, 400], [600, 400], [600, 600]]], {}, "area.no_fly[0][0]: [-1, 400] lies outside"),
        ([[[400, 400], [600, "nan"], [600, 600]]], {}, "area.no_fly[0][1][1]: expected a finite"),
        ([[[400, 400], [600, "1e400"], [600, 600]]], {}, "area.no_fly[0][1][1]"),
        ([[[400, 400], [600, True], [600, 600]]], {}, "area.no_fly[0][1][1]: expected a number"),
        ([[[400, 400], [600, 600], [600, 400], [400, 600]]], {}, "crosses or touches itself"),
        ([[[400, 400], [400, 400], [600, 400], [600, 600]]], {}, "area.no_fly[0][1]: repeats"),
        ([[[400, 400], [500, 400], [600, 400]]], {}, "area.no_fly[0]: the polygon crosses"),
        # a vertex on a non-adjacent edge: touching itself is refused too
        ([[[400, 400], [800, 400], [800, 800], [600, 400], [400, 800]]], {}, "touches itself"),
        ([[[50, 50], [150, 50], [150, 150], [50, 150]]], {}, "uavs.start[0]: [100, 100] lies"),
        ([[[0, 0], [1000, 0], [1000, 1000], [0, 1000]]], {"start": "random"}, "cover all 221"),
        ([SQUARE], {"start": "center"}, "uavs.start: center [500, 500] lies inside the no-fly"),
        ("downtown", {}, "area.no_fly: Input should be a valid list"),
        ([[[400, 400, 1], [600, 400], [600, 600]]], {}, "area.no_fly[0][0]"),
        ([SQUARE] * (MAX_ZONES + 1), {}, f"at most {MAX_ZONES} items"),
        ([[[1, i] for i in range(MAX_VERTICES + 2)]], {}, f"at most {MAX_VERTICES + 1} items"),
    ],
)
def test_each_bad_zone_is_refused_in_one_line_naming_the_field(tmp_path, no_fly, uavs, needle):
    if isinstance(no_fly, list):  # YAML's special floats and huge numbers, written as such
        no_fly = [[[float(v) if isinstance(v, str) else v for v in p] for p in z] for z in no_fly]
    assert needle in refusal(tmp_path, no_fly, **uavs)


def test_a_closed_ring_and_either_orientation_give_the_same_zone(tmp_path):
    nodes = load_scenario(scenario_file(tmp_path, [SQUARE])).no_fly_nodes
    closed = load_scenario(scenario_file(tmp_path, [[*SQUARE, SQUARE[0]]])).no_fly_nodes
    clockwise = load_scenario(scenario_file(tmp_path, [SQUARE[::-1]])).no_fly_nodes
    assert nodes == closed == clockwise
    # 400..600 m is half cells 8..12 on both axes, the boundary included: 5 × 5 grid nodes
    assert nodes == tuple(node_id(x, y, 20) for x in range(8, 13) for y in range(8, 13))


def test_a_concave_zone_is_accepted_and_its_notch_stays_free(tmp_path):
    # an L shape: the square 400..600 without its north-east quarter 500..600
    ell = [[400, 400], [600, 400], [600, 500], [500, 500], [500, 600], [400, 600]]
    nodes = set(load_scenario(scenario_file(tmp_path, [ell])).no_fly_nodes)
    assert node_id(11, 11, 20) not in nodes  # (550, 550): in the notch
    assert node_id(10, 10, 20) in nodes  # (500, 500): the inner corner, on the boundary
    assert node_id(12, 10, 20) in nodes and node_id(10, 12, 20) in nodes  # edges
    assert node_id(12, 12, 20) not in nodes  # (600, 600): the missing corner


def test_the_boundary_counts_as_inside():
    tri = rings([[[0, 0], [100, 0], [0, 100]]])
    pts = np.array([[0, 0], [50, 0], [50, 50], [25, 25], [50.001, 50], [100, 0], [101, 0]])
    assert inside_zones(pts, tri, 1000.0).tolist() == [True, True, True, True, False, True, False]


@given(
    x0=st.integers(0, 900),
    y0=st.integers(0, 900),
    w=st.integers(1, 100),
    h=st.integers(1, 100),
    rotate=st.integers(0, 3),
)
def test_a_rectangle_forbids_exactly_the_nodes_within_its_bounds(x0, y0, w, h, rotate):
    """Brute force: a grid node lies in an axis-parallel rectangle (vertices listed from any
    corner) iff both coordinates are within its bounds, the bounds included."""
    corners = [[x0, y0], [x0 + w, y0], [x0 + w, y0 + h], [x0, y0 + h]]
    ring = rings([corners[rotate:] + corners[:rotate]])
    lat = Lattice(1000.0, 10)
    xy = lat.grid_h() * lat.half
    want = (xy[:, 0] >= x0) & (xy[:, 0] <= x0 + w) & (xy[:, 1] >= y0) & (xy[:, 1] <= y0 + h)
    assert inside_zones(xy, ring, 1000.0).tolist() == want.tolist()


def test_without_zones_the_scenario_is_the_one_it_always_was():
    scn = load_scenario("paper/large_var_k4")
    assert scn.area.no_fly is None and scn.no_fly_nodes == ()
    assert scn.replace(area__no_fly=[]).no_fly_nodes == ()


def test_the_bundled_city_has_two_zones_and_a_free_centre():
    scn = load_scenario("city/no_fly_5km_k8")
    assert len(scn.area.no_fly or ()) == 2 and scn.uavs.start == "center"
    lat = Lattice(scn.area.side, scn.area.cells_per_side)
    centre = node_id(lat.n // 2, lat.n // 2, lat.n)
    assert scn.no_fly_nodes and centre not in scn.no_fly_nodes


def test_families_refuse_zones_and_never_contain_a_zoned_scenario():
    fam_data = {
        "name": "t/fam",
        "area": {"side": 1000, "cells_per_side": 10, "no_fly": [SQUARE]},
        "family": {
            "users": [5, 10],
            "uavs": 1,
            "slots": 5,
            "clusters": {"count": 1, "std": [10, 20]},
        },
    }
    with pytest.raises(ScenarioError, match=r"area.no_fly: a family draws no no-fly zones"):
        build_family(fam_data, "fam.yaml")
    fam = load_scenario("families/paper_like")
    scn = load_scenario("paper/large_var_k4").replace(
        area__no_fly=[[[100, 100], [200, 100], [200, 200]]]
    )
    assert fam.contains(scn) == "area.no_fly: the scenario has no-fly zones, a family draws none"
