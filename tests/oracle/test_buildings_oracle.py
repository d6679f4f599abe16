"""The oracle among buildings (``area.buildings``): it plans with the episode's own coverage sets
(the ray-cast tables), so its plan is the best of every action sequence (the brute force of
``test_radio_oracle``, which scores sequences with the env's move rule and coverage) and its
bound is never below it."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml
from test_radio_oracle import WAYPOINT, check_the_plan_is_the_best

from uavmulti.envs.coverage import CoverageParallelEnv
from uavmulti.scenario import Scenario
from uavmulti.scenario.schema import build_scenario
from uavmulti.sim.tables import coverage_table

BLOCKS = [
    {"footprint": [[110, 110], [190, 110], [190, 190], [110, 190]], "height": 45},
    {"footprint": [[210, 210], [290, 210], [290, 290], [210, 290]], "height": 100},
    {"footprint": [[210, 110], [290, 110], [250, 190]], "height": 70},
]


def city(tmp_path: Path, mobility: dict | None = None) -> Scenario:
    """The oracle tests' 400 m world (dense urban, 85 dB, levels 30, 60 and 120 m) with three
    buildings around the centre and 9 users."""
    path = tmp_path / "map.yaml"
    path.write_text(yaml.safe_dump({"buildings": json.loads(json.dumps(BLOCKS))}))
    users: dict = {"count": 9, "clusters": [{"weight": 1.0, "mean": [200, 200], "std": 100}]}
    if mobility is not None:
        users["mobility"] = mobility
    data = {
        "name": "test/buildings_oracle",
        "area": {"side": 400, "cells_per_side": 4, "buildings": {"file": str(path)}},
        "coverage": {"model": "a2g", "environment": "dense_urban", "max_path_loss_db": 85},
        "uavs": {"count": 1, "slots": 4, "start": [[0, 0]], "altitudes": [30.0, 60.0, 120.0]},
        "users": users,
    }
    return build_scenario(data, "test/buildings_oracle")


@pytest.mark.slow
@pytest.mark.parametrize("mobility", [None, WAYPOINT])
def test_the_plan_is_the_best_of_every_sequence_and_the_bound_holds(tmp_path, mobility):
    env = CoverageParallelEnv(city(tmp_path, mobility))
    shaded = 0
    for seed in range(3):
        env.reset(seed=seed)
        check_the_plan_is_the_best(env)
        # the buildings matter here: a table differs from the LoS disk without them
        w, lat = env.world, env.lattice
        for lv, cov in enumerate(w.coverages):
            disk = coverage_table(lat, w.users_at(1), env.scenario.los_radii[lv][0])
            shaded += cov.slot_table(1) != disk
    assert shaded
